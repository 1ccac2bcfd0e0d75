// parallel.cpp — fixed-chunk TBB loops (see parallel.h for why the chunking is fixed).
#include "base/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <mutex>
#include <vector>

namespace capscatter {

void with_threads(int threads, const std::function<void()>& f) {
  if (threads <= 0) {
    f();
  } else {
    tbb::task_arena arena(threads);
    arena.execute(f);
  }
}

void parallel_chunks(int64_t count, int64_t chunk_size, int threads,
                     const std::function<void(int64_t, int64_t, int64_t)>& body) {
  const int64_t chunks = chunk_count(count, chunk_size);
  if (chunks == 0) return;
  auto run_chunk = [&](int64_t c) { body(c, c * chunk_size, std::min(count, (c + 1) * chunk_size)); };
  if (threads == 1 || chunks == 1) {
    for (int64_t c = 0; c < chunks; ++c) run_chunk(c);
    return;
  }
  with_threads(threads, [&] {
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<int64_t>& r) {
                        for (int64_t c = r.begin(); c != r.end(); ++c) run_chunk(c);
                      },
                      tbb::simple_partitioner());
  });
}

int ordered_slots(int threads) {
  const int t = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
  return 4 * (t > 0 ? t : 1);
}

void parallel_chunks_ordered(int64_t count, int64_t chunk_size, int threads, int slots,
                             const std::function<void(int64_t, int64_t, int64_t, int)>& produce,
                             const std::function<void(int64_t, int)>& consume) {
  const int64_t chunks = chunk_count(count, chunk_size);
  if (chunks == 0) return;
  auto begin_of = [&](int64_t c) { return c * chunk_size; };
  auto end_of = [&](int64_t c) { return std::min(count, (c + 1) * chunk_size); };
  if (threads == 1 || chunks == 1 || slots < 2) {
    for (int64_t c = 0; c < chunks; ++c) {
      produce(c, begin_of(c), end_of(c), 0);
      consume(c, 0);
    }
    return;
  }
  struct Token {
    int64_t chunk;
    int slot;
  };
  // Free slots: taken by the first (serial) stage, given back by the last one. A live token
  // holds one slot and there are at most `slots` tokens, so the first stage always finds one.
  std::mutex mutex;
  std::vector<int> free_slots;
  for (int s = slots - 1; s >= 0; --s) free_slots.push_back(s);
  int64_t next = 0;
  with_threads(threads, [&] {
    tbb::parallel_pipeline(
        static_cast<size_t>(slots),
        tbb::make_filter<void, Token>(tbb::filter_mode::serial_in_order,
                                      [&](tbb::flow_control& fc) {
                                        if (next >= chunks) {
                                          fc.stop();
                                          return Token{0, 0};
                                        }
                                        std::lock_guard<std::mutex> lock(mutex);
                                        const int slot = free_slots.back();
                                        free_slots.pop_back();
                                        return Token{next++, slot};
                                      }) &
            tbb::make_filter<Token, Token>(tbb::filter_mode::parallel,
                                           [&](Token t) {
                                             produce(t.chunk, begin_of(t.chunk), end_of(t.chunk), t.slot);
                                             return t;
                                           }) &
            tbb::make_filter<Token, void>(tbb::filter_mode::serial_in_order, [&](Token t) {
              consume(t.chunk, t.slot);
              std::lock_guard<std::mutex> lock(mutex);
              free_slots.push_back(t.slot);
            }));
  });
}

}  // namespace capscatter
