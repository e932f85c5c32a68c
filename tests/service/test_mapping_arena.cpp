// Mapping threads run their parallel loops in an arena of their own (service/mapping_arena):
// with one thread, a mapping loop never lands on a TBB worker (which keeps tracking's
// priority); with 0, it may use every core as before.
#include "service/mapping_arena.hpp"

#include <gtest/gtest.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "service/worker_pool.hpp"

namespace {

// The threads that ran a parallel loop started on this thread (slow items: room for workers).
std::set<std::thread::id> threads_of_a_parallel_loop() {
  std::set<std::thread::id> seen;
  std::mutex m;
  tbb::parallel_for(0, 400, [&](int) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    std::lock_guard<std::mutex> lock(m);
    seen.insert(std::this_thread::get_id());
  });
  return seen;
}

}  // namespace

TEST(MappingArena, OneThreadKeepsAMappingLoopOnItsOwnThread) {
  rmgs::service::start_worker_pool();  // workers exist and are idle: they would join
  int runs = 0, concurrency = 0;
  std::set<std::thread::id> seen;
  std::thread::id self;
  std::thread mapping([&] {
    self = std::this_thread::get_id();
    rmgs::service::mapping_arena_entry(1)([&] {
      ++runs;
      concurrency = tbb::this_task_arena::max_concurrency();
      seen = threads_of_a_parallel_loop();
    });
  });
  mapping.join();
  EXPECT_EQ(runs, 1);
  EXPECT_EQ(concurrency, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(*seen.begin(), self);
}

TEST(MappingArena, ZeroThreadsUsesEveryCore) {
  if (tbb::info::default_concurrency() < 2) GTEST_SKIP() << "one core: nothing to share";
  int concurrency = 0;
  std::set<std::thread::id> seen;
  std::thread mapping([&] {
    rmgs::service::mapping_arena_entry(0)([&] {
      concurrency = tbb::this_task_arena::max_concurrency();
      // A few loops: on a loaded machine a worker may not wake within one.
      for (int round = 0; round < 10 && seen.size() < 2; ++round)
        seen = threads_of_a_parallel_loop();
    });
  });
  mapping.join();
  EXPECT_EQ(concurrency, tbb::info::default_concurrency());
  EXPECT_GE(seen.size(), 2u) << "no worker joined a loop allowed every core";
}

TEST(MappingArena, ANegativeCountIsRefusedAndTheThreadEntryRunsTheLoopOnce) {
  EXPECT_THROW(rmgs::service::mapping_arena_entry(-1), std::invalid_argument);
  int runs = 0;
  std::thread mapping([&] { rmgs::service::mapping_thread_entry("test", 0, 1)([&] { ++runs; }); });
  mapping.join();
  EXPECT_EQ(runs, 1);
}
