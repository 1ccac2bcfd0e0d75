// buffer.h — std::vector on TBB's scalable allocator, for the arrays of one RPD evaluation.
//
// Why: an evaluation allocates and frees tens of MB of short-lived arrays (triangulation cells,
// clipping records, per-slot results), and the sampler runs dozens of evaluations. glibc's
// malloc hands freed heap memory back to the kernel (heap trimming) and the next evaluation
// page-faults it in again; on a virtual machine those faults can cost as much as the clipping
// itself (bench/README.md, "Design measurements").
// tbbmalloc keeps freed blocks in per-thread caches and hands them out again, whatever the host
// process's malloc is (glibc for Python and the CLI, jemalloc in Blender).
#pragma once

#include <tbb/scalable_allocator.h>

#include <vector>

namespace capscatter {

template <class T>
using Buffer = std::vector<T, tbb::scalable_allocator<T>>;

// tbbmalloc returns blocks above its "huge" threshold (about 8 MB) to the kernel at once, so at
// 100K sites most arrays of an evaluation would be page-faulted in afresh every time. Called
// before every evaluation: lowers the threshold so that
// such blocks stay cached for the next evaluation (once per process). release_cached_buffers()
// hands the cached memory back at the end of a run.
void keep_large_buffers_cached();
void release_cached_buffers();

}  // namespace capscatter
