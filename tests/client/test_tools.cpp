// The client tools as built (build/bin): usage errors exit 2 with the usage text, and
// rmgs-maps, rmgs-watch and rmgs-upload work end to end against the in-process fake.
// Skips when the tools are not built.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bag/bag_writer.hpp"
#include "bag/dataset_config.hpp"
#include "fake_slam.hpp"

namespace rmgs::client {
namespace {

namespace fs = std::filesystem;
using test::FakeServer;
using test::FakeSlam;

struct Result {
  int code = -1;
  std::string out, err;
  double seconds = 0;
};

fs::path tool(const std::string& name) {
  return fs::path(RMGS_BINARY_DIR) / "bin" / name;
}

fs::path scratch() {
  static const fs::path d = [] {
    const fs::path p =
        fs::temp_directory_path() / ("rmgs_client_tools_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs `name args` through the shell with stdout and stderr captured.
Result run(const std::string& name, const std::string& args) {
  const fs::path out = scratch() / "stdout", err = scratch() / "stderr";
  const std::string cmd =
      tool(name).string() + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  Result r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  if (std::getenv("RMGS_SHOW_TOOL_OUTPUT"))  // for a look at what the tools print
    std::fprintf(stderr, "$ %s %s\n%s%s[exit %d]\n", name.c_str(), args.c_str(), r.out.c_str(),
                 r.err.c_str(), r.code);
  return r;
}

std::string last_line(const std::string& text) {
  std::string s = text;
  while (!s.empty() && s.back() == '\n')
    s.pop_back();
  const auto nl = s.find_last_of('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

class ClientTools : public ::testing::Test {
 protected:
  static void TearDownTestSuite() { fs::remove_all(scratch()); }
  void SetUp() override {
    for (const char* t : {"rmgs-upload", "rmgs-maps", "rmgs-watch"})
      if (!fs::exists(tool(t))) GTEST_SKIP() << tool(t) << " is not built";
  }
};

void expect_usage_error(const Result& r, const std::string& message) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  EXPECT_TRUE(r.err.find("usage:") != std::string::npos ||
              r.err.find("--help") != std::string::npos)
      << r.err;
}

TEST_F(ClientTools, UsageErrorsExitTwo) {
  expect_usage_error(run("rmgs-upload", ""), "no BAG given");
  expect_usage_error(run("rmgs-upload", "a.bag --dataset d.yaml --sensors s.yaml"),
                     "--server is required");
  expect_usage_error(run("rmgs-upload", "a.bag --server h:1 --sensors s.yaml"),
                     "--dataset is required");
  expect_usage_error(run("rmgs-upload", "a.bag --server h:1 --dataset d --sensors s --rate fast"),
                     "--rate must be");
  expect_usage_error(run("rmgs-upload", "a.bag b.bag"), "unexpected argument 'b.bag'");
  expect_usage_error(run("rmgs-upload", "a.bag --bogus"), "unknown option '--bogus'");
  expect_usage_error(run("rmgs-upload", "a.bag --server"), "option --server needs a value");
  expect_usage_error(run("rmgs-maps", "--server h:1"), "no command given");
  expect_usage_error(run("rmgs-maps", "list"), "--server is required");
  expect_usage_error(run("rmgs-maps", "--server h:1 remove m"), "unknown command 'remove'");
  expect_usage_error(run("rmgs-maps", "--server h:1 export m --format obj --out f"),
                     "--format must be ply or tum");
  expect_usage_error(run("rmgs-maps", "--server h:1 export m --format ply"),
                     "export needs --out FILE");
  expect_usage_error(run("rmgs-maps", "--server h:1 export --format ply --out f"),
                     "export needs MAP");
  expect_usage_error(run("rmgs-watch", "--server h:1"), "no SESSION given");
  expect_usage_error(run("rmgs-watch", "s-1"), "--server is required");
  expect_usage_error(run("rmgs-watch", "--server h:1 --rate -3 s"), "--rate must be");
  for (const char* t : {"rmgs-upload", "rmgs-maps", "rmgs-watch"}) {
    const Result r = run(t, "--help");
    EXPECT_EQ(r.code, 0) << t;
    EXPECT_EQ(r.out.rfind("usage: ", 0), 0u) << t << ": " << r.out;
  }
}

TEST_F(ClientTools, TokenFileProblemsAreClearErrors) {
  Result r = run("rmgs-maps", "--server 127.0.0.1:1 --token-file /nonexistent/token list");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("token file /nonexistent/token: cannot be read"), std::string::npos)
      << r.err;
  const fs::path empty = scratch() / "empty_token";
  std::ofstream(empty).close();
  r = run("rmgs-watch", "--server 127.0.0.1:1 --token-file " + empty.string() + " s");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the first line is empty"), std::string::npos) << r.err;
}

TEST_F(ClientTools, MapsListAndExportAgainstTheFake) {
  FakeSlam fake;
  fake.token = "abc";
  v1::MapInfo m;
  m.set_map_id("map-0001");
  m.set_name("campus");
  m.set_session_count(2);
  m.set_gaussian_count(123456);
  fake.maps = {m};
  const std::string data(10'000, 'x');
  for (int i = 0; i < 10; ++i) {
    v1::ExportChunk c;
    c.set_data(data.substr(i * 1000, 1000));
    c.set_offset(i * 1000);
    c.set_total_bytes(data.size());
    c.set_last(i == 9);
    fake.export_chunks.push_back(c);
  }
  FakeServer server(&fake);
  ASSERT_TRUE(server.ok());
  const fs::path token = scratch() / "token";
  std::ofstream(token) << "abc\n";

  Result r = run("rmgs-maps", "--server " + server.target() + " list");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("ListMaps: UNAUTHENTICATED: missing bearer token"), std::string::npos)
      << r.err;

  r = run("rmgs-maps", "--server " + server.target() + " --token-file " + token.string() + " list");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("map-0001"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("campus"), std::string::npos) << r.out;

  const fs::path out = scratch() / "exported.tum";
  r = run("rmgs-maps", "--server " + server.target() + " --token-file " + token.string() +
                           " export map-0001 --format tum --out " + out.string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(out), data);
  EXPECT_EQ(fake.last_export().format(), v1::EXPORT_FORMAT_TUM);
  EXPECT_EQ(fake.last_export().map_id(), "map-0001");
}

TEST_F(ClientTools, WatchPrintsUpdatesUntilTheSessionFinishes) {
  FakeSlam fake;
  for (int i = 1; i <= 3; ++i) {
    v1::SessionUpdate u;
    u.mutable_status()->set_session_id("s-7");
    u.mutable_status()->set_map_id("m-7");
    u.mutable_status()->set_frames(10 * i);
    u.mutable_status()->set_state(i == 3 ? v1::SESSION_STATE_FINISHED : v1::SESSION_STATE_TRACKING);
    fake.watch_updates.push_back(u);
  }
  FakeServer server(&fake);
  const Result r = run("rmgs-watch", "--server " + server.target() + " s-7");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("tracking frames 20"), std::string::npos) << r.out;
  EXPECT_EQ(last_line(r.out), "session=s-7 map=m-7 frames=30 rejected=0 state=finished");

  fake.watch_updates.clear();
  fake.watch_status = grpc::Status(grpc::StatusCode::NOT_FOUND, "no session s-8");
  const Result bad = run("rmgs-watch", "--server " + server.target() + " s-8");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("WatchSession: NOT_FOUND: no session s-8"), std::string::npos) << bad.err;
}

// A 0.6 s IMU + LiDAR bag with the simulator's topics (no camera) and its configs.
struct SmallBag {
  fs::path bag, dataset, sensors;
  std::size_t packets = 0;
};

SmallBag write_small_bag() {
  SmallBag b;
  const fs::path dir = scratch() / "bag";
  fs::create_directories(dir);
  bag::DatasetConfig d =
      bag::load_dataset_config(std::string(RMGS_SOURCE_DIR) + "/config/datasets/sim.yaml");
  d.camera_topic.clear();
  d.camera_type = "auto";
  b.dataset = dir / "dataset.yaml";
  std::ofstream(b.dataset) << bag::dataset_config_to_yaml(d);
  b.sensors = fs::path(RMGS_SOURCE_DIR) / "config/sensors/avia_livo2.yaml";
  b.bag = dir / "up.bag";
  bag::BagWriter w(b.bag.string(), d);
  const core::TimeNs t0 = 1'700'000'000'000'000'000;
  for (int i = 0; i <= 120; ++i) {  // 200 Hz for 0.6 s
    sensors::ImuSample s;
    s.stamp = t0 + i * 5'000'000;
    s.accel = {0, 0, 1};
    s.unit = sensors::AccelUnit::kG;
    w.write(s);
    ++b.packets;
    if (i % 20 == 0) {  // 10 Hz
      sensors::LidarScan scan;
      scan.stamp = s.stamp;
      scan.points.resize(50);
      for (std::size_t k = 0; k < scan.points.size(); ++k) {
        scan.points[k].x = 2.0f + static_cast<float>(k) * 0.01f;
        scan.points[k].offset_ns = static_cast<std::uint32_t>(k * 1000);
      }
      w.write(scan);
      ++b.packets;
    }
  }
  w.close();
  return b;
}

std::uint64_t packets_received(const FakeSlam& fake) {
  std::uint64_t n = 0;
  for (const auto& m : fake.stream_messages())
    for (const auto& p : m.packets())
      n += p.has_imu() ? static_cast<std::uint64_t>(p.imu().samples_size()) : 1;
  return n;
}

TEST_F(ClientTools, UploadStreamsABagAndPrintsTheSummaryLast) {
  const SmallBag b = write_small_bag();
  FakeSlam fake;
  fake.token = "tok";
  fake.create_response.set_session_id("s-up");
  fake.create_response.set_map_id("m-up");
  v1::SessionUpdate u;
  u.mutable_status()->set_state(v1::SESSION_STATE_TRACKING);
  u.mutable_status()->set_frames(3);
  fake.watch_updates = {u};
  fake.hold_watch_open = true;
  auto* st = fake.report.mutable_status();
  st->set_state(v1::SESSION_STATE_FINISHED);
  st->set_frames(6);
  st->set_packets_accepted(b.packets - 2);
  st->set_packets_rejected(2);
  fake.report.set_duration_s(0.6);
  FakeServer server(&fake);
  const fs::path token = scratch() / "upload_token";
  std::ofstream(token) << "tok\n";
  const std::string common = b.bag.string() + " --server " + server.target() + " --dataset " +
                             b.dataset.string() + " --sensors " + b.sensors.string() +
                             " --token-file " + token.string();

  const Result r = run("rmgs-upload", common + " --rate max --refine-iters 100");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(last_line(r.out), "session=s-up map=m-up frames=6 rejected=2") << r.out;
  EXPECT_EQ(packets_received(fake), b.packets);
  EXPECT_EQ(fake.stream_messages().at(0).session_id(), "s-up");
  EXPECT_EQ(fake.last_create().name(), "up.bag");
  EXPECT_EQ(fake.last_create().sensors().name(), "fast_livo2_avia") << "the rig from --sensors";
  EXPECT_EQ(fake.last_finish().session_id(), "s-up");
  EXPECT_EQ(fake.last_finish().refinement_iterations(), 100u);
  for (const auto& a : fake.authorizations())
    EXPECT_EQ(a, "Bearer tok");

  // Paced: the 0.6 s bag at twice the recorded pace takes at least 0.3 s.
  const Result paced = run("rmgs-upload", common + " --rate 2 --mode lio");
  ASSERT_EQ(paced.code, 0) << paced.err;
  EXPECT_GE(paced.seconds, 0.3);
  EXPECT_EQ(fake.last_create().mode(), v1::TRACKING_MODE_LIO);

  // Bad inputs exit 1 with the reason.
  const Result missing =
      run("rmgs-upload", "/nonexistent.bag --server " + server.target() + " --dataset " +
                             b.dataset.string() + " --sensors " + b.sensors.string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_FALSE(missing.err.empty());
  const Result unauth =
      run("rmgs-upload", b.bag.string() + " --server " + server.target() + " --dataset " +
                             b.dataset.string() + " --sensors " + b.sensors.string());
  EXPECT_EQ(unauth.code, 1);
  EXPECT_NE(unauth.err.find("CreateSession: UNAUTHENTICATED: missing bearer token"),
            std::string::npos)
      << unauth.err;
}

}  // namespace
}  // namespace rmgs::client
