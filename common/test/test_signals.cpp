#include <gtest/gtest.h>

#include <csignal>

#include "dmu/common/signals.hpp"

namespace {

// The one flag of the process: set by the first signal, never cleared, so this file raises
// SIGTERM only after it has looked at the flag unset.
TEST(Signals, SigtermSetsTheStopFlagAndTheProcessGoesOn) {
  const std::atomic<bool>& stop = dmu::common::stop_on_signals();
  EXPECT_FALSE(stop.load());
  ASSERT_EQ(std::raise(SIGTERM), 0);  // the handler runs before raise returns
  EXPECT_TRUE(stop.load());
  EXPECT_EQ(&dmu::common::stop_on_signals(), &stop);
  ASSERT_EQ(std::raise(SIGINT), 0);  // installed again, still caught: the process is alive
  EXPECT_TRUE(stop.load());
}

TEST(Signals, BrokenPipesAreIgnored) {
  dmu::common::ignore_broken_pipes();
  ASSERT_EQ(std::raise(SIGPIPE), 0);  // the default would end the test process
  struct sigaction now {};
  sigaction(SIGPIPE, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_IGN);
}

}  // namespace
