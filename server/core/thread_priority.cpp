#include "core/thread_priority.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace rmgs::core {

namespace {

// On Linux, PRIO_PROCESS with a thread id addresses that one thread (setpriority(2), NOTES).
id_t this_thread_id() {
  return id_t(::syscall(SYS_gettid));
}

}  // namespace

int thread_niceness() {
  errno = 0;
  return ::getpriority(PRIO_PROCESS, this_thread_id());
}

std::string raise_thread_niceness(int increment) {
  if (increment < 0 || increment > 19)
    throw std::invalid_argument("raise_thread_niceness: increment must be in [0, 19], got " +
                                std::to_string(increment));
  if (increment == 0) return "";
  const int now = thread_niceness();
  if (errno != 0) return std::string("getpriority: ") + std::strerror(errno);
  const int target = std::min(19, now + increment);
  if (::setpriority(PRIO_PROCESS, this_thread_id(), target) != 0)
    return std::string("setpriority(") + std::to_string(target) + "): " + std::strerror(errno);
  return "";
}

}  // namespace rmgs::core
