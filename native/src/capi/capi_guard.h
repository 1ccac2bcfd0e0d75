// capi_guard.h — the one place where C++ failures become C ABI status codes.
//
// Every exported function body runs inside guarded(): capscatter::Error keeps its status and
// message, std::bad_alloc becomes OUT_OF_MEMORY, anything else INTERNAL. The message is stored
// per thread (capscatter_last_error) so concurrent callers never see each other's errors.
#pragma once

#include <cstring>
#include <new>
#include <string>

#include "base/error.h"
#include "capscatter.h"

namespace capscatter {

void set_last_error(const std::string& message);

template <class Body>
int guarded(Body&& body) noexcept {
  try {
    set_last_error("");
    body();
    return CAPSCATTER_OK;
  } catch (const Error& e) {
    set_last_error(e.what());
    return e.status();
  } catch (const std::bad_alloc&) {
    set_last_error("out of memory");
    return CAPSCATTER_ERROR_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    set_last_error(std::string("internal error: ") + e.what());
    return CAPSCATTER_ERROR_INTERNAL;
  } catch (...) {
    set_last_error("internal error: unknown exception");
    return CAPSCATTER_ERROR_INTERNAL;
  }
}

// Copy an options struct of the caller's (possibly older, smaller) size over our defaults.
template <class Options>
Options read_options(const Options* given, void (*defaults)(Options*)) {
  Options out;
  defaults(&out);
  if (given) {
    if (given->struct_size < sizeof(uint32_t) || given->struct_size > sizeof(Options))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "options.struct_size is " + std::to_string(given->struct_size) +
               "; set it with the _defaults() function");
    std::memcpy(&out, given, given->struct_size);
    out.struct_size = sizeof(Options);
  }
  return out;
}

}  // namespace capscatter
