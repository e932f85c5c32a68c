#include "mapping/mapper.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/config_node.hpp"
#include "core/error.hpp"

namespace rmgs::mapping {
namespace {

constexpr int kW = 64, kH = 48;  // the rig camera's full size
constexpr double kC0 = 0.28209479177387814;
constexpr int kRows = 21;        // wall points per column: y = -1, -0.9, ..., 1
constexpr double kWallZ = 3.0;   // the wall is the plane z = 3 (camera looks along +z)
constexpr double kColumn = 0.1;  // column spacing = the camera's step per frame
constexpr core::TimeNs kFrameNs = 100'000'000;

MapperCamera camera() {
  MapperCamera c;
  c.width = kW;
  c.height = kH;
  c.intrinsics = {50.0, 50.0, 31.5, 23.5};
  c.T_imu_camera = core::SE3(core::SO3(), Eigen::Vector3d(0, 0.05, 0));
  return c;
}

MapperConfig config() {
  MapperConfig c;
  c.keyframes.keyframe_gap = 1;                // every frame with an image
  c.keyframes.loopframe_translation_m = 0.25;  // a loopframe every third frame (0.3 m)
  c.sky.enabled = false;                       // only LiDAR Gaussians unless a test wants sky
  c.train_scale = 0.5;
  c.insertion.radius_m = 0.05;  // below the 0.1 m wall spacing: neighbours stay distinct
  return c;
}

std::array<std::uint8_t, 3> colour(int column, int row) {
  return {std::uint8_t(20 * column + 3), std::uint8_t(10 * row), std::uint8_t(200 - 5 * row)};
}

Eigen::Vector3d wall_point(int column, int row) {
  return {kColumn * column, -1.0 + 0.1 * row, kWallZ};
}

std::uint8_t pixel(int x, int y, int c, int column) {
  return std::uint8_t(c == 0 ? 4 * x : c == 1 ? 5 * y : 100 + column);
}

struct FrameSpec {
  std::uint64_t id = 0;
  int column = 0;  // camera above wall column `column`; its points are that column
  bool held_out = false;
  bool colored = true;
  bool image = true;
  bool jitter = false;      // points moved by ~1.7 cm (a revisit's noise)
  int first_depth_row = 0;  // depth returns from this row on (full resolution)
};

MapperFrame frame(const FrameSpec& s) {
  MapperFrame f;
  f.frame_id = s.id;
  f.stamp = core::TimeNs(s.id) * kFrameNs;
  f.T_world_imu = core::SE3(core::SO3(), Eigen::Vector3d(kColumn * s.column, 0, 0));
  for (int r = 0; r < kRows; ++r) {
    map::WorldPoint p;
    p.p = wall_point(s.column, r);
    if (s.jitter) p.p += Eigen::Vector3d(0.01, -0.008, 0.012);
    p.cov = 1e-4 * Eigen::Matrix3d::Identity();
    p.rgb = colour(s.column, r);
    p.colored = s.colored;
    f.points.push_back(p);
  }
  f.held_out = s.held_out;
  if (!s.image) return f;
  f.width = kW;
  f.height = kH;
  f.rgb.resize(std::size_t(kW) * kH * 3);
  f.depth.assign(std::size_t(kW) * kH, 0.f);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const std::size_t i = std::size_t(y) * kW + x;
      for (int c = 0; c < 3; ++c)
        f.rgb[3 * i + c] = pixel(x, y, c, s.column);
      if (y >= s.first_depth_row) f.depth[i] = float(kWallZ);
    }
  return f;
}

struct SinkCall {
  map::Gaussians gaussians;
  std::uint32_t segment = 0;
  std::vector<map::Keyframe> keyframes;
  CameraIntrinsics intrinsics;
};

struct Recorder {
  std::vector<SinkCall> calls;
  Mapper::SegmentSink sink() {
    return [this](map::Gaussians g, std::uint32_t id, std::vector<map::Keyframe> k,
                  const CameraIntrinsics& in) {
      calls.push_back({std::move(g), id, std::move(k), in});
    };
  }
};

// Gaussians of `g` whose mean lies within `r` of p.
std::size_t near_count(const map::Gaussians& g, const Eigen::Vector3d& p, double r) {
  std::size_t n = 0;
  for (const auto& m : g.means)
    if ((m.cast<double>() - p).norm() < r) ++n;
  return n;
}

// Index of the Gaussian whose mean is p (within 1e-5), or npos.
std::size_t find_at(const map::Gaussians& g, const Eigen::Vector3d& p) {
  for (std::size_t i = 0; i < g.size(); ++i)
    if ((g.means[i].cast<double>() - p).norm() < 1e-5) return i;
  return std::numeric_limits<std::size_t>::max();
}

// The first pass: frames 0..11 over columns 0..11; frame 4 is held out, frame 7's points
// were seen by no camera.
std::vector<FrameSpec> first_pass() {
  std::vector<FrameSpec> fs;
  for (int i = 0; i < 12; ++i) {
    FrameSpec s;
    s.id = std::uint64_t(i);
    s.column = i;
    s.held_out = i == 4;
    s.colored = i != 7;
    fs.push_back(s);
  }
  return fs;
}

std::set<std::uint64_t> frame_ids(const std::vector<map::Keyframe>& ks) {
  std::set<std::uint64_t> out;
  for (const auto& k : ks)
    out.insert(k.frame_id);
  return out;
}

TEST(Mapper, LoopframesCloseSegmentsAndTheSinkGetsTheirKeyframesAndGaussians) {
  Recorder rec;
  Mapper m(config(), camera(), nullptr, rec.sink());
  const std::vector<std::size_t> calls_after = {0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3};
  const auto specs = first_pass();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    m.add(frame(specs[i]));
    EXPECT_EQ(rec.calls.size(), calls_after[i]) << "after frame " << i;
  }
  m.finish();
  ASSERT_EQ(rec.calls.size(), 4u);
  EXPECT_TRUE(m.finished());

  const std::vector<std::set<std::uint64_t>> want_frames = {
      {0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {9, 10, 11}};
  // Columns that become Gaussians per segment (4: held out, 7: uncoloured).
  const std::vector<std::vector<int>> want_columns = {{0, 1, 2}, {3, 5}, {6, 8}, {9, 10, 11}};
  for (std::size_t s = 0; s < 4; ++s) {
    const SinkCall& c = rec.calls[s];
    EXPECT_EQ(c.segment, s);
    EXPECT_EQ(frame_ids(c.keyframes), want_frames[s]) << "segment " << s;
    // Training resolution: 32 × 24, intrinsics halved with pixel centres at integers.
    EXPECT_DOUBLE_EQ(c.intrinsics.fx, 25.0);
    EXPECT_DOUBLE_EQ(c.intrinsics.fy, 25.0);
    EXPECT_DOUBLE_EQ(c.intrinsics.cx, 15.5);
    EXPECT_DOUBLE_EQ(c.intrinsics.cy, 11.5);
    for (const map::Keyframe& k : c.keyframes) {
      EXPECT_EQ(k.width, 32);
      EXPECT_EQ(k.height, 24);
      ASSERT_EQ(k.rgb.size(), 32u * 24u * 3u);
      ASSERT_EQ(k.depth.size(), 32u * 24u);
      EXPECT_EQ(k.segment_id, s);
      EXPECT_EQ(k.held_out, k.frame_id == 4);
      EXPECT_EQ(k.is_loopframe, k.frame_id % 3 == 0);
      EXPECT_EQ(k.stamp, core::TimeNs(k.frame_id) * kFrameNs);
      const Eigen::Vector3d want_cam(kColumn * double(k.frame_id), 0.05, 0);
      EXPECT_LT((k.T_world_camera.translation() - want_cam).norm(), 1e-12);
      EXPECT_LT((k.T_world_imu.translation() - want_cam + Eigen::Vector3d(0, 0.05, 0)).norm(),
                1e-12);
      // Area filter: training pixel (x, y) is the mean of the 2 × 2 source block.
      for (const auto& [x, y] : {std::pair{0, 0}, std::pair{7, 5}, std::pair{31, 23}})
        for (int ch = 0; ch < 3; ++ch) {
          double sum = 0;
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx)
              sum += pixel(2 * x + dx, 2 * y + dy, ch, int(k.frame_id));
          EXPECT_LE(std::abs(k.rgb[(std::size_t(y) * 32 + x) * 3 + ch] - sum / 4), 0.5);
        }
      for (const float d : k.depth)
        EXPECT_EQ(d, float(kWallZ));
    }

    // One Gaussian per coloured training point, at the point, coloured by it.
    ASSERT_EQ(c.gaussians.size(), want_columns[s].size() * kRows) << "segment " << s;
    for (const int col : want_columns[s])
      for (int r = 0; r < kRows; ++r) {
        const std::size_t i = find_at(c.gaussians, wall_point(col, r));
        ASSERT_NE(i, std::numeric_limits<std::size_t>::max()) << col << "," << r;
        for (int ch = 0; ch < 3; ++ch)
          EXPECT_NEAR(c.gaussians.sh[3 * i + ch], (colour(col, r)[ch] / 255.0 - 0.5) / kC0, 1e-4);
      }
  }
  // The held-out column and the uncoloured one never became Gaussians.
  for (const SinkCall& c : rec.calls)
    for (int r = 0; r < kRows; ++r) {
      EXPECT_EQ(near_count(c.gaussians, wall_point(4, r), 0.04), 0u);
      EXPECT_EQ(near_count(c.gaussians, wall_point(7, r), 0.04), 0u);
    }

  const MapperStats& st = m.stats();
  EXPECT_EQ(st.frames, 12u);
  EXPECT_EQ(st.keyframes, 12u);
  EXPECT_EQ(st.held_out_keyframes, 1u);
  EXPECT_EQ(st.loopframes, 4u);
  EXPECT_EQ(st.segments, 4u);
  EXPECT_EQ(st.points, 12u * kRows);
  EXPECT_EQ(st.uncolored_dropped, 2u * kRows);
  EXPECT_EQ(st.candidates, 10u * kRows);
  EXPECT_EQ(st.inserted, 10u * kRows);
  EXPECT_EQ(st.duplicates, 0u);
  EXPECT_EQ(st.sky, 0u);
  EXPECT_EQ(st.model, 0u) << "no model configured";
  EXPECT_EQ(st.model + st.pca + st.heuristic, st.candidates);

  ASSERT_EQ(m.segment_reports().size(), 4u);
  for (std::size_t s = 0; s < 4; ++s) {
    const SegmentReport& r = m.segment_reports()[s];
    EXPECT_EQ(r.segment_id, s);
    EXPECT_EQ(r.opened_at, core::TimeNs(3 * s) * kFrameNs);
    EXPECT_LT((r.position - Eigen::Vector3d(0.3 * double(s), 0, 0)).norm(), 1e-12);
    EXPECT_EQ(r.keyframes, s == 1 ? 2u : 3u);
    EXPECT_EQ(r.held_out, s == 1 ? 1u : 0u);
    EXPECT_EQ(r.points, want_columns[s].size() * kRows);
    EXPECT_EQ(r.candidates, r.points);
    EXPECT_EQ(r.inserted, rec.calls[s].gaussians.size());
    EXPECT_EQ(r.model + r.pca + r.heuristic, r.candidates);
    EXPECT_GE(r.beta, config().init.beta_min);
    EXPECT_LE(r.beta, config().init.beta_max);
  }

  ASSERT_EQ(m.held_out_keyframes().size(), 1u);
  const map::Keyframe& h = m.held_out_keyframes()[0];
  EXPECT_EQ(h.frame_id, 4u);
  EXPECT_TRUE(h.held_out);
  EXPECT_EQ(h.width, 32);
  EXPECT_EQ(h.height, 24);
  EXPECT_EQ(m.training_camera().width, 32);
  EXPECT_EQ(m.training_camera().height, 24);
}

TEST(Mapper, ARevisitInsertsOnlyWhatTheFirstPassLacked) {
  Recorder rec;
  Mapper m(config(), camera(), nullptr, rec.sink());
  for (const FrameSpec& s : first_pass())
    m.add(frame(s));
  const std::size_t segments_first = rec.calls.size();
  // Back over the same wall, columns 11 → 0, every frame trained on, points ~1.7 cm off.
  for (int j = 0; j < 12; ++j) {
    FrameSpec s;
    s.id = 12 + std::uint64_t(j);
    s.column = 11 - j;
    s.jitter = true;
    m.add(frame(s));
  }
  m.finish();
  ASSERT_GT(rec.calls.size(), segments_first);

  map::Gaussians all(0);
  for (const SinkCall& c : rec.calls)
    all.append(c.gaussians);
  // Every column once: columns 4 and 7 only came (coloured) with the revisit.
  ASSERT_EQ(all.size(), 12u * kRows);
  for (int col = 0; col < 12; ++col)
    for (int r = 0; r < kRows; ++r)
      EXPECT_EQ(near_count(all, wall_point(col, r), 0.04), 1u) << col << "," << r;

  const MapperStats& st = m.stats();
  EXPECT_EQ(st.candidates, 10u * kRows + 12u * kRows);
  EXPECT_EQ(st.inserted, 12u * kRows);
  EXPECT_EQ(st.duplicates, 10u * kRows);
  EXPECT_EQ(st.candidates, st.inserted + st.duplicates);
  EXPECT_EQ(st.model + st.pca + st.heuristic, st.candidates);
  std::size_t sum_candidates = 0, sum_inserted = 0;
  for (const SegmentReport& r : m.segment_reports()) {
    sum_candidates += r.candidates;
    sum_inserted += r.inserted;
  }
  EXPECT_EQ(sum_candidates, st.candidates);
  EXPECT_EQ(sum_inserted, st.inserted);
  EXPECT_EQ(st.segments, rec.calls.size());
  EXPECT_EQ(st.loopframes, rec.calls.size());
  // The segments wholly inside the revisit only add the two columns the first pass missed.
  std::size_t revisit_inserted = 0;
  for (std::size_t s = segments_first + 1; s < rec.calls.size(); ++s)
    revisit_inserted += rec.calls[s].gaussians.size();
  EXPECT_LE(revisit_inserted, 2u * kRows);
}

TEST(Mapper, WithoutDropUncoloredHeldOutPointsKeepGeometryButLoseColour) {
  MapperConfig c = config();
  c.drop_uncolored = false;
  Recorder rec;
  Mapper m(c, camera(), nullptr, rec.sink());
  for (const FrameSpec& s : first_pass())
    m.add(frame(s));
  m.finish();
  map::Gaussians all(0);
  for (const SinkCall& k : rec.calls)
    all.append(k.gaussians);
  ASSERT_EQ(all.size(), 12u * kRows);
  EXPECT_EQ(m.stats().uncolored_dropped, 0u);
  for (int col = 0; col < 12; ++col)
    for (int r = 0; r < kRows; ++r) {
      const std::size_t i = find_at(all, wall_point(col, r));
      ASSERT_NE(i, std::numeric_limits<std::size_t>::max());
      for (int ch = 0; ch < 3; ++ch) {
        const double want = (col == 4 || col == 7) ? 0.0 : (colour(col, r)[ch] / 255.0 - 0.5) / kC0;
        EXPECT_NEAR(all.sh[3 * i + ch], want, 1e-4) << "column " << col;
      }
    }
}

TEST(Mapper, PointsAndHeldOutViewsBeforeTheFirstKeyframeGoToSegmentZero) {
  Recorder rec;
  Mapper m(config(), camera(), nullptr, rec.sink());
  FrameSpec a;  // no image: not a keyframe
  a.id = 0;
  a.column = 0;
  a.image = false;
  FrameSpec b;  // held out, before any training keyframe
  b.id = 1;
  b.column = 1;
  b.held_out = true;
  FrameSpec c;  // the first training keyframe, a loopframe
  c.id = 2;
  c.column = 2;
  m.add(frame(a));
  m.add(frame(b));
  m.add(frame(c));
  EXPECT_TRUE(rec.calls.empty());
  m.finish();
  m.finish();  // no-op
  ASSERT_EQ(rec.calls.size(), 1u);
  EXPECT_EQ(rec.calls[0].segment, 0u);
  EXPECT_EQ(frame_ids(rec.calls[0].keyframes), (std::set<std::uint64_t>{1, 2}));
  EXPECT_EQ(rec.calls[0].gaussians.size(), 2u * kRows);
  for (int r = 0; r < kRows; ++r) {
    EXPECT_EQ(near_count(rec.calls[0].gaussians, wall_point(0, r), 1e-4), 1u);
    EXPECT_EQ(near_count(rec.calls[0].gaussians, wall_point(1, r), 0.04), 0u);
    EXPECT_EQ(near_count(rec.calls[0].gaussians, wall_point(2, r), 1e-4), 1u);
  }
  EXPECT_EQ(m.stats().keyframes, 2u);
  EXPECT_EQ(m.stats().held_out_keyframes, 1u);
  EXPECT_EQ(m.segment_reports()[0].held_out, 1u);
  EXPECT_EQ(m.segment_reports()[0].keyframes, 1u);
}

TEST(Mapper, TrainingKeyframesAddTheSkyShellOnce) {
  MapperConfig c = config();
  c.sky.enabled = true;
  c.sky.radius_m = 500;
  c.sky.stride_px = 4;
  c.sky.clear_radius_px = 2;
  Recorder rec;
  Mapper m(c, camera(), nullptr, rec.sink());
  std::vector<FrameSpec> specs = first_pass();
  specs.resize(6);
  specs[0].held_out = true;  // a held-out view adds no sky, even with sky in its image
  for (FrameSpec& s : specs)
    s.first_depth_row = 24;  // returns in the lower half only
  for (const FrameSpec& s : specs)
    m.add(frame(s));
  m.finish();
  // Training 32 × 24: returns from row 12, cleared to row 10: sky samples at rows 2 and 6,
  // x = 2, 6, ..., 30: 16 Gaussians from frame 1 (the first training keyframe). The camera
  // moves 0.1 m per frame, nothing at 500 m: later keyframes add none.
  EXPECT_EQ(m.stats().sky, 16u);
  ASSERT_GE(rec.calls.size(), 1u);
  const SinkCall& s0 = rec.calls[0];
  const SegmentReport& r0 = m.segment_reports()[0];
  EXPECT_EQ(r0.sky, 16u);
  ASSERT_EQ(s0.gaussians.size(), r0.inserted + r0.sky);
  const Eigen::Vector3d centre(kColumn * 1, 0.05, 0);  // frame 1's camera
  for (std::size_t i = r0.inserted; i < s0.gaussians.size(); ++i) {
    const Eigen::Vector3d p = s0.gaussians.means[i].cast<double>() - centre;
    EXPECT_NEAR(p.norm(), 500.0, 1e-2);
    EXPECT_LT(p.y(), 0) << "sky above the horizon (image up = -y)";
    const double v = 25.0 * p.y() / p.z() + 11.5;
    EXPECT_TRUE(std::abs(v - 2) < 1e-3 || std::abs(v - 6) < 1e-3) << v;
  }
  EXPECT_EQ(m.stats().inserted, 4u * kRows) << "frames 0 and 4 are held out";
}

TEST(Mapper, RejectsBadInputAndAddAfterFinish) {
  Recorder rec;
  EXPECT_THROW((void)Mapper(config(), camera(), nullptr, nullptr), std::invalid_argument);
  MapperCamera bad = camera();
  bad.intrinsics.fx = 0;
  EXPECT_THROW((void)Mapper(config(), bad, nullptr, rec.sink()), std::invalid_argument);
  bad = camera();
  bad.width = 0;
  EXPECT_THROW((void)Mapper(config(), bad, nullptr, rec.sink()), std::invalid_argument);
  MapperConfig bad_config = config();
  bad_config.train_scale = 0.05;
  EXPECT_THROW((void)Mapper(bad_config, camera(), nullptr, rec.sink()), std::invalid_argument);
  bad_config.train_scale = 1.5;
  EXPECT_THROW((void)Mapper(bad_config, camera(), nullptr, rec.sink()), std::invalid_argument);

  Mapper m(config(), camera(), nullptr, rec.sink());
  MapperFrame small = frame({});
  small.width = 32;
  small.height = 24;
  small.rgb.resize(32u * 24u * 3u);
  small.depth.resize(32u * 24u);
  try {
    m.add(small);
    ADD_FAILURE() << "a 32x24 image was accepted for a 64x48 camera";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("32x24"), std::string::npos) << e.what();
  }
  MapperFrame short_rgb = frame({});
  short_rgb.rgb.pop_back();
  EXPECT_THROW(m.add(short_rgb), std::invalid_argument);
  EXPECT_EQ(m.stats().frames, 0u) << "rejected frames are not counted";

  m.add(frame({}));
  EXPECT_THROW(m.add(frame({})), std::invalid_argument) << "frame id repeated";
  FrameSpec next;
  next.id = 1;
  m.finish();
  EXPECT_EQ(rec.calls.size(), 1u);
  EXPECT_THROW(m.add(frame(next)), std::logic_error);
}

TEST(Mapper, SinkExceptionsPropagate) {
  Mapper m(config(), camera(), nullptr,
           [](map::Gaussians, std::uint32_t, std::vector<map::Keyframe>, const CameraIntrinsics&) {
             throw std::runtime_error("sink full");
           });
  for (int i = 0; i < 3; ++i) {
    FrameSpec s;
    s.id = std::uint64_t(i);
    s.column = i;
    m.add(frame(s));
  }
  FrameSpec s;
  s.id = 3;
  s.column = 3;
  EXPECT_THROW(m.add(frame(s)), std::runtime_error);
}

TEST(ScaledCamera, ScalesIntrinsicsWithPixelCentresAtIntegers) {
  MapperCamera full = camera();
  full.intrinsics = {50.0, 40.0, 31.5, 23.5};
  const MapperCamera half = scaled_camera(full, 0.5);
  EXPECT_EQ(half.width, 32);
  EXPECT_EQ(half.height, 24);
  EXPECT_DOUBLE_EQ(half.intrinsics.fx, 25.0);
  EXPECT_DOUBLE_EQ(half.intrinsics.fy, 20.0);
  EXPECT_DOUBLE_EQ(half.intrinsics.cx, 15.5);
  EXPECT_DOUBLE_EQ(half.intrinsics.cy, 11.5);
  EXPECT_LT((half.T_imu_camera.translation() - full.T_imu_camera.translation()).norm(), 1e-15);

  // Odd sizes: 65 × 49 at 0.5 → 33 × 25 (rounded), per-axis factors 33/65 and 25/49; a point
  // projects where the full-size projection lands after mapping u' = (u + 0.5) s - 0.5.
  full.width = 65;
  full.height = 49;
  full.intrinsics = {50.0, 40.0, 30.2, 25.7};
  const MapperCamera odd = scaled_camera(full, 0.5);
  EXPECT_EQ(odd.width, 33);
  EXPECT_EQ(odd.height, 25);
  const double sx = 33.0 / 65.0, sy = 25.0 / 49.0;
  EXPECT_NEAR(odd.intrinsics.fx, 50.0 * sx, 1e-12);
  EXPECT_NEAR(odd.intrinsics.fy, 40.0 * sy, 1e-12);
  const Eigen::Vector3d X(0.3, -0.7, 2.5);
  const double u = 50.0 * X.x() / X.z() + 30.2, v = 40.0 * X.y() / X.z() + 25.7;
  const double u2 = odd.intrinsics.fx * X.x() / X.z() + odd.intrinsics.cx;
  const double v2 = odd.intrinsics.fy * X.y() / X.z() + odd.intrinsics.cy;
  EXPECT_NEAR(u2, (u + 0.5) * sx - 0.5, 1e-12);
  EXPECT_NEAR(v2, (v + 0.5) * sy - 0.5, 1e-12);

  const MapperCamera same = scaled_camera(full, 1.0);
  EXPECT_EQ(same.width, 65);
  EXPECT_EQ(same.height, 49);
  EXPECT_DOUBLE_EQ(same.intrinsics.cx, 30.2);
  EXPECT_DOUBLE_EQ(same.intrinsics.fy, 40.0);

  full.width = 3;
  full.height = 2;
  const MapperCamera tiny = scaled_camera(full, 0.1);
  EXPECT_EQ(tiny.width, 1);
  EXPECT_EQ(tiny.height, 1);
}

TEST(MapperConfig, ParsesTheSectionAndNamesBadKeys) {
  const auto root = core::ConfigNode::from_string(
      "mapping:\n"
      "  train_scale: 0.25\n"
      "  drop_uncolored: false\n"
      "  init_variant: no_pca\n"
      "  keyframes: {keyframe_gap: 3, loopframe_translation_m: 2.0}\n"
      "  insertion: {radius_m: 0.1}\n"
      "  init: {initial_opacity: 0.3}\n"
      "  voxel_pca: {voxel_size_m: 1.0}\n"
      "  sky: {enabled: false, radius_m: 100}\n",
      "m.yaml");
  const core::ConfigNode s = root.child("mapping");
  const MapperConfig c = parse_mapper_config(s);
  EXPECT_NO_THROW(s.check_no_unknown_keys());
  EXPECT_DOUBLE_EQ(c.train_scale, 0.25);
  EXPECT_FALSE(c.drop_uncolored);
  EXPECT_EQ(c.variant, InitVariant::kNoPca);
  EXPECT_EQ(c.keyframes.keyframe_gap, 3);
  EXPECT_DOUBLE_EQ(c.keyframes.loopframe_translation_m, 2.0);
  EXPECT_DOUBLE_EQ(c.insertion.radius_m, 0.1);
  EXPECT_DOUBLE_EQ(c.init.initial_opacity, 0.3);
  EXPECT_DOUBLE_EQ(c.pca.voxel_size_m, 1.0);
  EXPECT_FALSE(c.sky.enabled);
  EXPECT_DOUBLE_EQ(c.sky.radius_m, 100);

  const MapperConfig d = parse_mapper_config(core::ConfigNode::from_string("{}", "e.yaml"));
  EXPECT_DOUBLE_EQ(d.train_scale, 0.5);
  EXPECT_TRUE(d.drop_uncolored);
  EXPECT_EQ(d.variant, InitVariant::kFull);
  EXPECT_TRUE(d.sky.enabled);

  const auto rejects = [](const std::string& body, const std::string& key) {
    const auto r = core::ConfigNode::from_string("mapping:\n" + body, "m.yaml");
    try {
      parse_mapper_config(r.child("mapping"));
      ADD_FAILURE() << body << " was accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("m.yaml"), std::string::npos) << e.what();
    }
  };
  rejects("  train_scale: 0.05\n", "mapping.train_scale");
  rejects("  train_scale: 0\n", "mapping.train_scale");
  rejects("  train_scale: 1.5\n", "mapping.train_scale");
  rejects("  init_variant: bogus\n", "mapping.init_variant");
  rejects("  sky: {radius_m: 0}\n", "mapping.sky.radius_m");
  rejects("  sky: {colour: 3}\n", "mapping.sky.colour");
  rejects("  keyframes: {keyframe_gap: 0}\n", "mapping.keyframes.keyframe_gap");
  rejects("  insertion: {radius_m: 100}\n", "mapping.insertion.radius_m");
  // The section's own unknown keys are left to the caller (actor, ffm live beside them).
  const auto r = core::ConfigNode::from_string("mapping:\n  actor: {}\n  bogus: 1\n", "m.yaml");
  EXPECT_NO_THROW(parse_mapper_config(r.child("mapping")));
}

}  // namespace
}  // namespace rmgs::mapping
