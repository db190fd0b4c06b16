#pragma once
/// @file ipopt_clock.hpp
/// @brief Ipopt 3.11's timers on the monotonic wall clock instead of the process's CPU time.

namespace vgc::detail {

/// @brief Points the loaded Ipopt library's `getrusage` at a reading of the monotonic clock (once
/// per process; later calls only report). Ipopt 3.11 reads the process's CPU time through
/// `getrusage` dozens of times per interior-point iteration, a system call that sums over every
/// thread of the process: 16-17% of a TrajOpt solve (benchmarks/README.md). Its `max_cpu_time`
/// then limits wall-clock time, which is what a solve's budget means (the CPU time of the process
/// runs faster than the wall clock while several threads solve). True when it took effect; where
/// the relocation cannot be found (another platform or build of Ipopt) nothing changes.
bool useWallClockForIpopt();

}  // namespace vgc::detail
