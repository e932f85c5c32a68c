#include "service/worker_pool.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>

namespace rmgs::service {

namespace {

int join_every_worker() {
  const int n = tbb::this_task_arena::max_concurrency();
  std::atomic<int> arrived{0};
  std::mutex m;
  std::set<std::thread::id> threads;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  // One iteration per thread, each waiting for the others: no thread can take two, so TBB
  // has to wake (and, the first time, create) every worker.
  tbb::parallel_for(
      0, n,
      [&](int) {
        {
          std::lock_guard<std::mutex> lock(m);
          threads.insert(std::this_thread::get_id());
        }
        ++arrived;
        while (arrived.load() < n && std::chrono::steady_clock::now() < deadline)
          std::this_thread::yield();
      },
      tbb::simple_partitioner());
  return static_cast<int>(threads.size());
}

}  // namespace

int start_worker_pool() {
  // Once per process: workers persist, and a later session must not wait for busy ones.
  static const int started = join_every_worker();
  return started;
}

}  // namespace rmgs::service
