#include "core/thread_priority.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <thread>

namespace rmgs::core {
namespace {

// Niceness is per thread on Linux: raising a worker's leaves its creator's as it was, and
// threads the worker starts inherit the worker's.
TEST(ThreadPriority, RaisesOnlyTheCallingThreadsNiceness) {
  const int main_before = thread_niceness();
  int before = 0, after = 0, child = 0;
  std::string why = "not run";
  std::thread t([&] {
    before = thread_niceness();
    why = raise_thread_niceness(3);
    after = thread_niceness();
    std::thread([&] { child = thread_niceness(); }).join();
  });
  t.join();
  EXPECT_EQ(why, "");
  EXPECT_EQ(after, std::min(19, before + 3));
  EXPECT_EQ(child, after);
  EXPECT_EQ(thread_niceness(), main_before);
}

TEST(ThreadPriority, ZeroChangesNothingAndOutOfRangeIsRefused) {
  std::thread t([] {
    const int before = thread_niceness();
    EXPECT_EQ(raise_thread_niceness(0), "");
    EXPECT_EQ(thread_niceness(), before);
    EXPECT_EQ(raise_thread_niceness(19), "");
    EXPECT_EQ(thread_niceness(), 19) << "capped at the lowest priority";
    EXPECT_EQ(raise_thread_niceness(5), "");
    EXPECT_EQ(thread_niceness(), 19);
  });
  t.join();
  EXPECT_THROW(raise_thread_niceness(-1), std::invalid_argument);
  EXPECT_THROW(raise_thread_niceness(20), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::core
