// The trajectory and status frames (viewer/frames), their fixture for the JS decoder, and
// the viewer's config section.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "viewer/frames.hpp"
#include "viewer/viewer_config.hpp"

namespace {

using namespace rmgs::viewer;
using rmgs::core::SE3;
using rmgs::core::SO3;
using rmgs::core::Vec3;
using ::testing::HasSubstr;

Trajectory sample_trajectory() {
  Trajectory t;
  t.keyframe_poses.push_back(SE3(SO3(), Vec3(1, 2, 3)));
  t.keyframe_poses.push_back(
      SE3(SO3(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()))),
          Vec3(-4, 5.5, 0.25)));
  t.current_pose = SE3(SO3(Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5)), Vec3(7, 8, 9));
  t.camera = CameraModel{640, 480, 525.5, 526.25};
  return t;
}

TEST(Frames, TrajectoryRoundTrip) {
  const Trajectory t = sample_trajectory();
  const auto b = encode_trajectory(t);
  EXPECT_EQ(b.size(), 8u + 2 * 28 + 28 + 16);
  EXPECT_EQ(b[0], 0x02);
  EXPECT_EQ(b[1], 0x03);
  const Trajectory d = decode_trajectory(b.data(), b.size());
  ASSERT_EQ(d.keyframe_poses.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT((d.keyframe_poses[i].translation() - t.keyframe_poses[i].translation()).norm(), 1e-6);
    EXPECT_LT(d.keyframe_poses[i].rotation().quaternion().angularDistance(
                  t.keyframe_poses[i].rotation().quaternion()),
              1e-6);
  }
  ASSERT_TRUE(d.current_pose && d.camera);
  EXPECT_EQ(d.camera->width, 640);
  EXPECT_FLOAT_EQ(float(d.camera->fy), 526.25f);
  // Without the optional parts.
  const auto e = encode_trajectory({});
  EXPECT_EQ(e.size(), 8u);
  EXPECT_TRUE(decode_trajectory(e.data(), e.size()).keyframe_poses.empty());
}

TEST(Frames, MalformedTrajectoriesAreRejected) {
  const auto good = encode_trajectory(sample_trajectory());
  auto expect = [](std::vector<std::uint8_t> b, const std::string& what) {
    try {
      decode_trajectory(b.data(), b.size());
      ADD_FAILURE() << "accepted: " << what;
    } catch (const rmgs::core::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(what));
    }
  };
  expect({0x02, 0, 0}, "shorter than its 8-byte header");
  auto b = good;
  b[0] = 0x01;
  expect(b, "opcode 1");
  b = good;
  b[1] = 0x07;
  expect(b, "unknown flag bits");
  b = good;
  b.pop_back();
  expect(b, "expected 108");
  b = good;
  const float nan = NAN;
  std::memcpy(b.data() + 8, &nan, 4);
  expect(b, "non-finite");
}

TEST(Frames, StatusIsJsonAfterTheOpcode) {
  const nlohmann::json s = {{"state", "tracking"}, {"frames", 12}};
  const auto b = encode_status(s);
  EXPECT_EQ(b[0], 0x03);
  EXPECT_EQ(decode_status(b.data(), b.size()), s);
  std::vector<std::uint8_t> bad = {0x03, '{', 'x'};
  EXPECT_THROW(decode_status(bad.data(), bad.size()), rmgs::core::InputError);
}

// Beside the tile fixture (tests/storage/test_tile_fixture.cpp, web/test/FIXTURE.md):
// trajectory.bin (the sample above) and trajectory.json with its decoded values.
TEST(Frames, WritesTheTrajectoryFixture) {
  namespace fs = std::filesystem;
  const char* env = std::getenv("RMGS_VIEWER_FIXTURE_DIR");
  const fs::path dir = env ? fs::path(env) : fs::path(RMGS_BINARY_DIR) / "tests" / "viewer_fixture";
  fs::create_directories(dir);
  const Trajectory t = sample_trajectory();
  const auto b = encode_trajectory(t);
  std::ofstream(dir / "trajectory.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
  auto pose = [](const SE3& T) {
    const auto& q = T.rotation().quaternion();
    return nlohmann::json{
        T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w()};
  };
  nlohmann::json j = {{"file", "trajectory.bin"},
                      {"bytes", b.size()},
                      {"layout", "tx ty tz qx qy qz qw"},
                      {"keyframe_poses", nlohmann::json::array()},
                      {"current_pose", pose(*t.current_pose)},
                      {"camera", {t.camera->width, t.camera->height, t.camera->fx, t.camera->fy}},
                      {"tolerance", 1e-6}};
  for (const SE3& T : t.keyframe_poses)
    j["keyframe_poses"].push_back(pose(T));
  std::ofstream(dir / "trajectory.json") << j.dump(1) << "\n";
  EXPECT_EQ(fs::file_size(dir / "trajectory.bin"), b.size());
}

TEST(ViewerConfig, ReadsAndValidatesTheSection) {
  const auto root = rmgs::core::ConfigNode::from_string(
      "viewer: {tile_size_m: 4, publish_period_s: 0.25, send_buffer_bytes: 1048576, sh1: false,"
      " web_root: /srv/web}",
      "test.yaml");
  const ViewerConfig c = parse_viewer_config(root.child("viewer"));
  EXPECT_EQ(c.tile_size_m, 4.0);
  EXPECT_EQ(c.publish_period_s, 0.25);
  EXPECT_EQ(c.send_buffer_bytes, 1048576u);
  EXPECT_FALSE(c.sh1);
  EXPECT_EQ(c.web_root, "/srv/web");
  auto fails = [](const std::string& yaml, const std::string& what) {
    const auto r = rmgs::core::ConfigNode::from_string(yaml, "bad.yaml");
    try {
      parse_viewer_config(r.child("viewer"));
      ADD_FAILURE() << "accepted " << yaml;
    } catch (const rmgs::core::ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr(what));
    }
  };
  fails("viewer: {tile_size_m: 0}", "viewer.tile_size_m");
  fails("viewer: {publish_period_s: -1}", "viewer.publish_period_s");
  fails("viewer: {send_buffer_bytes: 10}", "viewer.send_buffer_bytes");
  fails("viewer: {tile_sise_m: 8}", "viewer.tile_sise_m");
}

}  // namespace
