// parallel.h — deterministic parallel loops.
//
// Results must be bit-identical whatever the thread count, so work is cut into chunks whose
// boundaries depend only on the problem size (never on the number of threads), each chunk writes
// its own output, and reductions combine chunk outputs in chunk order on one thread.
#pragma once

#include <cstdint>
#include <functional>

namespace capscatter {

// Run f with TBB limited to `threads` threads (0 = all cores: the caller's arena).
void with_threads(int threads, const std::function<void()>& f);

// Run body(chunk_index, begin, end) for the fixed chunks of [0, count) of size chunk_size,
// on `threads` threads (0 = all cores) with TBB. body must only write chunk-private data.
void parallel_chunks(int64_t count, int64_t chunk_size, int threads,
                     const std::function<void(int64_t chunk, int64_t begin, int64_t end)>& body);

// The same fixed chunks with an in-order consumer: produce(chunk, begin, end, slot) runs in
// parallel and writes only to scratch slot `slot` (in [0, slots)); consume(chunk, slot) then runs
// for every chunk in chunk order, one at a time, after which the slot is reused. At most `slots`
// chunk outputs are alive at once, so a reduction in chunk order (deterministic) overlaps the
// work and its memory stays small and in cache.
void parallel_chunks_ordered(int64_t count, int64_t chunk_size, int threads, int slots,
                             const std::function<void(int64_t chunk, int64_t begin, int64_t end, int slot)>& produce,
                             const std::function<void(int64_t chunk, int slot)>& consume);

// Slots worth giving parallel_chunks_ordered for `threads` (0 = all cores).
int ordered_slots(int threads);

inline int64_t chunk_count(int64_t count, int64_t chunk_size) {
  return count <= 0 ? 0 : (count + chunk_size - 1) / chunk_size;
}

}  // namespace capscatter
