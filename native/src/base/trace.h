// trace.h — opt-in phase timing on stderr (CAPSCATTER_TRACE=1), for profiling without a profiler.
#pragma once

#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace capscatter {

inline bool trace_enabled() {
  static const bool on = [] {
    const char* v = std::getenv("CAPSCATTER_TRACE");
    return v && *v && *v != '0';
  }();
  return on;
}

// Prints "[capscatter] <label>: <ms> ms" since construction or the previous lap().
class TraceTimer {
 public:
  TraceTimer() : last_(std::chrono::steady_clock::now()) {}
  void lap(const char* label) {
    if (!trace_enabled()) return;
    const auto now = std::chrono::steady_clock::now();
    std::fprintf(stderr, "[capscatter] %s: %.2f ms\n", label,
                 std::chrono::duration<double, std::milli>(now - last_).count());
    last_ = now;
  }

 private:
  std::chrono::steady_clock::time_point last_;
};

}  // namespace capscatter
