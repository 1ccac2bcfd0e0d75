// parallel.cpp — fixed-chunk TBB loops (see parallel.h for why the chunking is fixed).
#include "parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace capscatter {

void parallel_chunks(int64_t count, int64_t chunk_size, int threads,
                     const std::function<void(int64_t, int64_t, int64_t)>& body) {
  const int64_t chunks = chunk_count(count, chunk_size);
  if (chunks == 0) return;
  auto run_chunk = [&](int64_t c) { body(c, c * chunk_size, std::min(count, (c + 1) * chunk_size)); };
  if (threads == 1 || chunks == 1) {
    for (int64_t c = 0; c < chunks; ++c) run_chunk(c);
    return;
  }
  auto loop = [&] {
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<int64_t>& r) {
                        for (int64_t c = r.begin(); c != r.end(); ++c) run_chunk(c);
                      },
                      tbb::simple_partitioner());
  };
  if (threads <= 0) {
    loop();
  } else {
    tbb::task_arena arena(threads);
    arena.execute(loop);
  }
}

}  // namespace capscatter
