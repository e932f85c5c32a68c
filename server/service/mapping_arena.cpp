#include "service/mapping_arena.hpp"

#include <spdlog/spdlog.h>
#include <tbb/task_arena.h>

#include <stdexcept>
#include <string>

namespace rmgs::service {

core::ThreadEntry mapping_arena_entry(int threads) {
  if (threads < 0)
    throw std::invalid_argument("mapping_arena_entry: threads must not be negative, got " +
                                std::to_string(threads));
  return [threads](const std::function<void()>& loop) {
    // One slot kept for this thread: its loops never wait for a worker to join.
    tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : threads, 1,
                          tbb::task_arena::priority::low);
    arena.execute(loop);
  };
}

core::ThreadEntry mapping_thread_entry(const char* thread_name, int nice, int threads) {
  core::ThreadEntry in_arena = mapping_arena_entry(threads);
  return [thread_name, nice, in_arena](const std::function<void()>& loop) {
    const std::string why = core::raise_thread_niceness(nice);
    if (!why.empty())
      spdlog::warn(
          "tracking: niceness {} for the {} thread not applied, it keeps tracking's "
          "priority ({})",
          nice, thread_name, why);
    in_arena(loop);
  };
}

}  // namespace rmgs::service
