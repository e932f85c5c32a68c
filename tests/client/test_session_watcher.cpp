// SessionWatcher against the in-process fake: updates reach the callback in order, stop()
// cancels, a finished stream ends the watch, errors surface from wait().
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "fake_slam.hpp"
#include "lib/rpc_error.hpp"
#include "lib/session_watcher.hpp"
#include "lib/slam_client.hpp"

namespace rmgs::client {
namespace {

using test::FakeServer;
using test::FakeSlam;

ClientOptions options_for(const FakeServer& server, const std::string& token = "") {
  ClientOptions o;
  o.target = server.target();
  o.token = token;
  return o;
}

std::vector<v1::SessionUpdate> updates(int n) {
  std::vector<v1::SessionUpdate> out(n);
  for (int i = 0; i < n; ++i) {
    out[i].mutable_status()->set_frames(i + 1);
    out[i].mutable_status()->set_state(i + 1 == n ? v1::SESSION_STATE_FINISHED
                                                  : v1::SESSION_STATE_TRACKING);
  }
  return out;
}

template <typename Pred>
bool wait_for(Pred pred, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

struct Collected {
  std::mutex mu;
  std::vector<std::uint64_t> frames;
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mu);
    return frames.size();
  }
};

TEST(SessionWatcher, DeliversUpdatesAndStopsOnCancel) {
  FakeSlam fake;
  fake.token = "tok";
  fake.watch_updates = updates(5);
  fake.hold_watch_open = true;
  FakeServer server(&fake);
  const SlamClient client(options_for(server, "tok"));
  Collected got;
  SessionWatcher watcher(client, "s-1", [&](const v1::SessionUpdate& u) {
    std::lock_guard<std::mutex> lock(got.mu);
    got.frames.push_back(u.status().frames());
  });
  ASSERT_TRUE(wait_for([&] { return got.size() == 5; }));
  EXPECT_FALSE(watcher.finished());
  watcher.stop();
  EXPECT_TRUE(watcher.finished());
  EXPECT_NO_THROW(watcher.wait());  // a cancel by stop() is not an error
  EXPECT_EQ(got.frames, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(watcher.updates(), 5u);
  EXPECT_TRUE(wait_for([&] { return fake.watch_cancelled.load(); }));
  EXPECT_EQ(fake.authorizations().at(0), "Bearer tok");
  watcher.stop();  // idempotent
}

TEST(SessionWatcher, EndsWhenTheServerClosesTheStream) {
  FakeSlam fake;
  fake.watch_updates = updates(3);
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  std::vector<v1::SessionState> states;
  SessionWatcher watcher(client, "s-1",
                         [&](const v1::SessionUpdate& u) { states.push_back(u.status().state()); });
  watcher.wait();
  EXPECT_TRUE(watcher.finished());
  ASSERT_EQ(states.size(), 3u);
  EXPECT_EQ(states.back(), v1::SESSION_STATE_FINISHED);
}

TEST(SessionWatcher, ServerErrorSurfacesFromWait) {
  FakeSlam fake;
  fake.watch_status = grpc::Status(grpc::StatusCode::NOT_FOUND, "no session s-x");
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  SessionWatcher watcher(client, "s-x", [](const v1::SessionUpdate&) {});
  try {
    watcher.wait();
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_STREQ(e.what(), "WatchSession: NOT_FOUND: no session s-x");
  }
}

TEST(SessionWatcher, MissingTokenIsUnauthenticated) {
  FakeSlam fake;
  fake.token = "tok";
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  SessionWatcher watcher(client, "s", [](const v1::SessionUpdate&) {});
  try {
    watcher.wait();
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::UNAUTHENTICATED);
  }
}

TEST(SessionWatcher, CallbackExceptionEndsTheWatchAndIsRethrown) {
  FakeSlam fake;
  fake.watch_updates = updates(10);
  fake.hold_watch_open = true;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  int calls = 0;
  SessionWatcher watcher(client, "s", [&](const v1::SessionUpdate&) {
    if (++calls == 2) throw std::runtime_error("display broke");
  });
  EXPECT_THROW(watcher.wait(), std::runtime_error);
  EXPECT_EQ(calls, 2);
}

TEST(SessionWatcher, StopFromTheCallback) {
  FakeSlam fake;
  fake.watch_updates = updates(10);
  fake.hold_watch_open = true;
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  int calls = 0;
  std::atomic<SessionWatcher*> self{nullptr};
  SessionWatcher watcher(client, "s", [&](const v1::SessionUpdate&) {
    if (++calls < 3) return;
    while (self.load() == nullptr)
      std::this_thread::yield();
    self.load()->stop();
  });
  self = &watcher;
  ASSERT_TRUE(wait_for([&] { return watcher.finished(); }));
  EXPECT_NO_THROW(watcher.wait());
  EXPECT_EQ(calls, 3);
}

}  // namespace
}  // namespace rmgs::client
