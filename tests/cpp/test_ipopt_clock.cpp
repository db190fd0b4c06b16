#include <gtest/gtest.h>

#include <IpUtils.hpp>
#include <chrono>
#include <thread>

#include "../../cpp/src/ipopt_clock.hpp"

TEST(IpoptClock, IpoptsCpuTimeFollowsTheWallClockWhileAThreadSleeps) {
  ASSERT_TRUE(vgc::detail::useWallClockForIpopt());  // Debian's shared libipopt on x86_64
  EXPECT_TRUE(vgc::detail::useWallClockForIpopt());  // once is enough, and a repeat reports it
  // A sleeping thread spends (next to) no CPU time: only the wall clock moves 100 ms on.
  const double before = Ipopt::CpuTime();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const double slept = Ipopt::CpuTime() - before;
  EXPECT_GE(slept, 0.099);
  EXPECT_LT(slept, 10.0);
  EXPECT_EQ(Ipopt::SysTime(), 0.0);  // the system time Ipopt reports beside it
}
