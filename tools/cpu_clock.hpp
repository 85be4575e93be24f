// The benchmarks' clock: CPU time of the calling thread. The machines that run
// them are shared and busy; wall time there measures the neighbours, while a
// single-threaded step's CPU time stays what the step costs.
#pragma once

#include <ctime>

namespace ppd::bench {

// Milliseconds of CPU time this thread has used.
inline double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

}  // namespace ppd::bench
