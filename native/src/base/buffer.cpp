// buffer.cpp — tbbmalloc settings for the per-evaluation buffers (see buffer.h).
#include "base/buffer.h"

#include <atomic>
#include <mutex>

namespace capscatter {

namespace {
// Whether an evaluation has set tbbmalloc up. Its clean-up command crashes (oneTBB 2021.8) in a
// process that has not used tbbmalloc yet, e.g. a mesh created and freed with no evaluation.
std::atomic<bool> buffers_in_use{false};
}  // namespace

void keep_large_buffers_cached() {
  static std::once_flag once;
  std::call_once(once, [] {
    scalable_allocation_mode(TBBMALLOC_SET_HUGE_SIZE_THRESHOLD, 1 << 20);
    buffers_in_use = true;
  });
}

void release_cached_buffers() {
  if (buffers_in_use) scalable_allocation_command(TBBMALLOC_CLEAN_ALL_BUFFERS, nullptr);
}

}  // namespace capscatter
