#pragma once
// A parallel region that a one-thread run does not open. libgomp ends every region, one of a single thread
// too, with a futex wake-up: a system call, a microsecond or more on a virtual machine (bench/README.md),
// which a step's handful of regions would pay for nothing. On one thread f() runs on the calling thread,
// where the OpenMP calls inside it (omp for, barrier, single, omp_get_thread_num/num_threads) behave as in
// a team of one. Inside an active region (nested) the region is opened as before.
#include <omp.h>

namespace ks {

template <class F>
void parallel_region(F&& f) {
  if (omp_get_max_threads() == 1 && !omp_in_parallel()) {
    f();
    return;
  }
#pragma omp parallel
  f();
}

}  // namespace ks
