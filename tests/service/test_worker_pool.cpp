// The shared TBB workers are made at tracking's priority, whatever thread runs a parallel
// loop later (a niced mapping thread must not create niced workers).
#include "service/worker_pool.hpp"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <mutex>
#include <set>
#include <thread>

#include "core/thread_priority.hpp"

TEST(WorkerPool, WorkersKeepTheStartersPriorityWhenANicedThreadUsesThem) {
  const int base = rmgs::core::thread_niceness();
  EXPECT_EQ(rmgs::service::start_worker_pool(), tbb::this_task_arena::max_concurrency());
  std::set<int> worker_nice;
  std::string why;
  std::thread mapping([&] {
    why = rmgs::core::raise_thread_niceness(5);
    const std::thread::id self = std::this_thread::get_id();
    std::mutex m;
    tbb::parallel_for(0, 2000, [&](int) {
      std::this_thread::sleep_for(std::chrono::microseconds(100));  // room for the workers
      if (std::this_thread::get_id() == self) return;
      std::lock_guard<std::mutex> lock(m);
      worker_nice.insert(rmgs::core::thread_niceness());
    });
  });
  mapping.join();
  ASSERT_EQ(why, "");
  ASSERT_FALSE(worker_nice.empty()) << "no worker took part: nothing was checked";
  for (int n : worker_nice)
    EXPECT_EQ(n, base) << "a TBB worker runs at the niced thread's priority";
}
