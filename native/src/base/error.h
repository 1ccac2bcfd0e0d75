// error.h — the library's internal error type.
//
// Inside the library, failures are C++ exceptions of type capscatter::Error carrying the C ABI
// status code; the C ABI layer is the only place that catches them (guarded() in
// capi/capi_guard.h) and turns them into a status + thread-local message. Keep messages one
// line, starting with what was wrong.
#pragma once

#include <stdexcept>
#include <string>

#include "capscatter.h"

namespace capscatter {

class Error : public std::runtime_error {
 public:
  Error(int status, const std::string& message) : std::runtime_error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

[[noreturn]] inline void fail(int status, const std::string& message) { throw Error(status, message); }

}  // namespace capscatter
