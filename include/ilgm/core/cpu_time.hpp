// ilgm/core/cpu_time.hpp — the calling thread's CPU time.
#pragma once

namespace ilgm {

/// CPU time consumed so far by the calling thread, in seconds (its CPU clock; 0 if the clock
/// cannot be read). What SweepReport's CPU times are measured with.
double thread_cpu_seconds();

}  // namespace ilgm
