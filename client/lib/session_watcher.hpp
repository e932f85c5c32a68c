// A WatchSession call read on its own thread: every SessionUpdate goes to a callback.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "lib/slam_client.hpp"
#include "rmgs/v1/slam.grpc.pb.h"

namespace rmgs::client {

// The call starts in the constructor. on_update runs on the watcher's thread, once per
// update in arrival order, never concurrently and never after stop() has returned; keep it
// short (it holds up reading). The stream ends when the server closes it (the session
// finished) or on stop(). The SlamClient must outlive the watcher.
class SessionWatcher {
 public:
  using UpdateFn = std::function<void(const v1::SessionUpdate&)>;

  // max_rate_hz: updates per second at most (0: the server's default).
  SessionWatcher(const SlamClient& client, std::string session_id, UpdateFn on_update,
                 double max_rate_hz = 0);
  ~SessionWatcher();  // stop()
  SessionWatcher(const SessionWatcher&) = delete;
  SessionWatcher& operator=(const SessionWatcher&) = delete;

  // Cancels the call and joins the thread; idempotent. Called from inside on_update it only
  // cancels (the thread ends after the callback returns).
  void stop();
  // Blocks until the stream has ended. Throws RpcError if it ended with a non-OK status
  // that stop() did not cause (e.g. NOT_FOUND, UNAUTHENTICATED, UNAVAILABLE), or rethrows
  // what on_update threw (which also ends the watch).
  void wait();
  // True once the stream has ended (wait() then returns at once).
  bool finished() const { return finished_.load(); }
  std::uint64_t updates() const { return updates_.load(); }

 private:
  void run(const v1::WatchSessionRequest& request);
  void join();

  const SlamClient& client_;
  UpdateFn on_update_;
  struct Call;
  std::unique_ptr<Call> call_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> finished_{false};
  std::atomic<std::uint64_t> updates_{0};
  std::atomic<std::thread::id> thread_id_{};  // the reader thread's, set as it starts
  std::exception_ptr error_;                  // written by the thread before finished_
  std::mutex join_mutex_;
  std::thread thread_;
};

}  // namespace rmgs::client
