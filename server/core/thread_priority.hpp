// Per-thread CPU priority (Linux niceness). Tracking must never wait for mapping on the
// same machine (issue 19): the pipeline raises the niceness of its mapping, optimizer and
// loop-closure threads rather than lowering the front-end's, because an unprivileged
// process may only raise a niceness, never lower it again.
#pragma once

#include <functional>
#include <string>

namespace rmgs::core {

// Raises the calling thread's niceness by `increment` (1..19; the result is capped at 19,
// the lowest priority). Threads the caller creates afterwards inherit it. Returns "" on
// success, otherwise why it could not be applied (the thread keeps its priority). An
// increment of 0 changes nothing and succeeds. std::invalid_argument outside [0, 19].
std::string raise_thread_niceness(int increment);

// The calling thread's niceness (-20..19).
int thread_niceness();

// How a long-running thread is entered: called on the new thread with the thread's loop,
// which it must call exactly once (e.g. after lowering the thread's priority, inside a task
// arena of its own). Empty: the loop runs as it is.
using ThreadEntry = std::function<void(const std::function<void()>& loop)>;

// Runs `loop` through `entry` (directly when entry is empty).
inline void enter_thread(const ThreadEntry& entry, const std::function<void()>& loop) {
  entry ? entry(loop) : loop();
}

}  // namespace rmgs::core
