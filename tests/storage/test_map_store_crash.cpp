// Crash safety of the map store (DESIGN.md §6): a child process checkpoints, then is killed
// with SIGKILL in the middle of a large checkpoint transaction (after part of it has reached
// the WAL file); the parent reopens the store and finds exactly the committed checkpoints,
// loadable and exportable. A second test kills a child that checkpoints in a loop at an
// arbitrary moment and checks the store is at a checkpoint boundary.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "map_store_test_util.hpp"
#include "storage/gaussian_ply.hpp"
#include "storage/tum_trajectory.hpp"

using namespace rmgs_store_test;
using namespace rmgs::storage;

namespace {

using MapStoreCrash = TempDirTest;

void write_all(int fd, const void* p, std::size_t n) {
  const char* c = static_cast<const char*>(p);
  while (n) {
    const ssize_t w = ::write(fd, c, n);
    if (w <= 0) ::_exit(10);
    c += w;
    n -= static_cast<std::size_t>(w);
  }
}

// Reads n bytes, waiting at most 60 s for each part (false on timeout or EOF).
bool read_all(int fd, void* p, std::size_t n) {
  char* c = static_cast<char*>(p);
  while (n) {
    pollfd pfd{fd, POLLIN, 0};
    if (::poll(&pfd, 1, 60000) <= 0) return false;
    const ssize_t r = ::read(fd, c, n);
    if (r <= 0) return false;
    c += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

std::uint64_t file_size_or_zero(const std::string& p) {
  std::error_code ec;
  const auto s = fs::file_size(p, ec);
  return ec ? 0 : s;
}

// The first two checkpoints of the child (rebuilt identically in the parent to compare).
CheckpointData first_checkpoint() {
  CheckpointData d;
  d.segments = {make_segment(0, 3, 500, 1), make_segment(1, 3, 300, 2)};
  d.keyframes = {make_keyframe(0, 0), make_keyframe(1, 0), make_keyframe(4, 1)};
  d.edges = {make_edge(0, 1, EdgeKind::kOdometry)};
  d.report_json = R"({"checkpoint": 1})";
  return d;
}
CheckpointData second_checkpoint() {
  CheckpointData d;
  d.segments = {make_segment(1, 3, 250, 22), make_segment(2, 3, 400, 3)};  // 1 re-written
  d.keyframes = {make_keyframe(8, 2), make_keyframe(9, 2)};
  d.edges = {make_edge(1, 2, EdgeKind::kOdometry), make_edge(2, 0, EdgeKind::kLoop)};
  d.report_json = R"({"checkpoint": 2})";
  return d;
}

TEST_F(MapStoreCrash, KillDuringACheckpointKeepsTheCommittedOnes) {
  std::string map_id, ses;
  {
    MapStore s(db_path());
    map_id = s.create_map("crash");
    ses = s.create_session(map_id);
  }  // closed before fork: the child opens its own connection
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {  // child: no gtest macros, leave with _exit only
    ::close(fds[0]);
    try {
      bool third = false;
      MapStoreOptions o;
      o.on_checkpoint_row = [&](std::size_t rows) {
        if (!third || rows != 12) return;
        // 12 segments of the third checkpoint are written (several MB, beyond SQLite's page
        // cache, so uncommitted pages are in the WAL): tell the parent, then wait to die.
        const std::uint64_t wal = file_size_or_zero(db_path() + "-wal");
        write_all(fds[1], &wal, sizeof(wal));
        for (;;)
          ::pause();
      };
      MapStore s(db_path(), o);
      s.checkpoint(ses, first_checkpoint());
      s.checkpoint(ses, second_checkpoint());
      const std::uint64_t wal = file_size_or_zero(db_path() + "-wal");
      write_all(fds[1], &wal, sizeof(wal));
      third = true;
      CheckpointData big;
      for (std::uint64_t i = 0; i < 30; ++i)
        big.segments.push_back(make_segment(3 + i, 3, 4000, 100u + static_cast<unsigned>(i)));
      big.segments.push_back(make_segment(1, 3, 10, 99));  // would replace segment 1 again
      big.report_json = R"({"checkpoint": 3})";
      s.checkpoint(ses, big);
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(3);  // not killed in time
  }
  ::close(fds[1]);
  std::uint64_t wal_after_two = 0, wal_at_kill = 0;
  const bool got_two = read_all(fds[0], &wal_after_two, sizeof(wal_after_two));
  const bool got_kill = got_two && read_all(fds[0], &wal_at_kill, sizeof(wal_at_kill));
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ::close(fds[0]);
  ASSERT_TRUE(got_two && got_kill) << "child exited early, status " << status;
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status;
  std::printf("[ crash    ] WAL %llu bytes after two checkpoints, %llu when killed\n",
              static_cast<unsigned long long>(wal_after_two),
              static_cast<unsigned long long>(wal_at_kill));
  EXPECT_GT(wal_at_kill, wal_after_two) << "the killed transaction had reached the WAL";

  MapStore s(db_path());
  const StoredMap m = s.load_map(map_id);
  const CheckpointData a = first_checkpoint(), b = second_checkpoint();
  Gaussians expect(3);
  expect.append(a.segments[0].gaussians);
  expect.append(b.segments[0].gaussians);
  expect.append(b.segments[1].gaussians);
  EXPECT_TRUE(same_gaussians(expect, m.gaussians));
  ASSERT_EQ(m.segments.size(), 3u);
  EXPECT_EQ(m.info.gaussians, 1150u);
  EXPECT_EQ(m.keyframes.size(), 5u);
  EXPECT_EQ(m.edges.size(), 3u);
  EXPECT_EQ(m.next_segment_id, 3u);
  const SessionInfo si = s.session_info(ses);
  EXPECT_EQ(si.checkpoints, 2u);
  EXPECT_EQ(si.report_json, R"({"checkpoint": 2})");
  EXPECT_FALSE(si.finished);  // the process died: the session stays open
  EXPECT_EQ(s.export_ply(map_id, path("map.ply")), 1150u);
  EXPECT_EQ(read_gaussian_ply(path("map.ply")).size(), 1150u);
  EXPECT_EQ(s.export_tum(map_id, path("traj.tum")), 5u);
  EXPECT_EQ(read_tum_trajectory(path("traj.tum")).size(), 5u);
  // And the map can be extended by a new session.
  const std::string next = s.create_session(map_id);
  CheckpointData c;
  c.segments = {make_segment(m.next_segment_id, 3, 10, 5)};
  s.checkpoint(next, c);
  EXPECT_EQ(s.map_info(map_id).gaussians, 1160u);
}

// Checkpoint k (1, 2, ...) writes segment k - 1 with k Gaussians and the report {"k": k}:
// whenever the child dies, the store must hold checkpoints 1..K for one K, nothing torn.
TEST_F(MapStoreCrash, KillAtAnArbitraryMomentLeavesACheckpointBoundary) {
  for (int round = 0; round < 3; ++round) {
    const std::string file = path("loop" + std::to_string(round) + ".db");
    std::string map_id, ses;
    {
      MapStore s(file);
      map_id = s.create_map("loop");
      ses = s.create_session(map_id);
    }
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      try {
        MapStore s(file);
        for (std::uint64_t k = 1;; ++k) {
          CheckpointData d;
          d.segments = {make_segment(k - 1, 1, 2000 + k, static_cast<unsigned>(k))};
          d.keyframes = {make_keyframe(k - 1, k - 1, 160, 120)};
          d.report_json = "{\"k\": " + std::to_string(k) + "}";
          s.checkpoint(ses, d);
          if (k == 3) write_all(fds[1], "3", 1);
        }
      } catch (...) {
        ::_exit(2);
      }
    }
    ::close(fds[1]);
    char c = 0;
    const bool started = read_all(fds[0], &c, 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(37 * round + 11));
    ::kill(pid, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ::close(fds[0]);
    ASSERT_TRUE(started) << "child status " << status;

    MapStore s(file);
    const StoredMap m = s.load_map(map_id);
    const SessionInfo si = s.session_info(ses);
    const std::uint64_t k = si.checkpoints;
    EXPECT_GE(k, 3u);
    EXPECT_EQ(si.report_json, "{\"k\": " + std::to_string(k) + "}");
    ASSERT_EQ(m.segments.size(), k);
    EXPECT_EQ(m.keyframes.size(), k);
    EXPECT_EQ(m.segments.back().gaussian_count, 2000 + k);
    std::printf("[ crash    ] round %d: killed after %llu checkpoints\n", round,
                static_cast<unsigned long long>(k));
  }
}

}  // namespace
