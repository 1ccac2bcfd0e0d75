// buffer.cpp — tbbmalloc settings for the per-evaluation buffers (see buffer.h).
#include "base/buffer.h"

#include <mutex>

namespace capscatter {

void keep_large_buffers_cached() {
  static std::once_flag once;
  std::call_once(once, [] { scalable_allocation_mode(TBBMALLOC_SET_HUGE_SIZE_THRESHOLD, 1 << 20); });
}

void release_cached_buffers() { scalable_allocation_command(TBBMALLOC_CLEAN_ALL_BUFFERS, nullptr); }

}  // namespace capscatter
