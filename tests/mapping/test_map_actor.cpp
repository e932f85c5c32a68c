#include "mapping/map_actor.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <random>
#include <thread>
#include <utility>

#include "core/error.hpp"

namespace rmgs::mapping {
namespace {

constexpr int kW = 64, kH = 48;
constexpr double kC0 = 0.28209479177387814;  // SH DC basis: colour = C0 sh + 0.5

CameraIntrinsics intrinsics() {
  return {60.0, 60.0, 0.5 * (kW - 1), 0.5 * (kH - 1)};
}

// nx × ny Gaussians on the plane z = 2 over x in [x0, x1], y in [-1.2, 1.2]: overlapping
// enough that the rendered opacity covers the images (the backend's support mask).
map::Gaussians plane(int nx, int ny, float x0, float x1, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.1f, 0.9f);
  map::Gaussians g(0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const float x = x0 + (x1 - x0) * float(i) / float(std::max(nx - 1, 1));
      const float y = -1.2f + 2.4f * float(j) / float(std::max(ny - 1, 1));
      std::vector<float> sh(3);
      for (float& c : sh)
        c = float((u(rng) - 0.5) / kC0);
      g.push_back({x, y, 2.f}, Eigen::Vector3f::Constant(std::log(0.15f)), {1, 0, 0, 0}, 2.f, sh);
    }
  return g;
}

// The same Gaussians with every colour moved, the start of training.
map::Gaussians perturbed(map::Gaussians g, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (float& s : g.sh)
    s += float(u(rng) / kC0);
  return g;
}

render::BackendConfig cpu_config(float lr_sh_dc = 0.05f) {
  render::BackendConfig c;
  c.kind = "cpu";
  c.deterministic = true;
  auto& a = c.training.adam;
  a.lr_means = a.lr_log_scales = a.lr_rotations = a.lr_opacity = 0.f;  // colours only
  a.lr_sh_dc = lr_sh_dc;
  return c;
}

// Keyframe `id` at x offset `dx`, its images rendered from `truth`.
map::Keyframe keyframe(std::uint64_t id, double dx, const map::Gaussians& truth,
                       bool held_out = false) {
  map::Keyframe k;
  k.id = k.frame_id = id;
  k.T_world_camera = core::SE3(core::SO3(), Eigen::Vector3d(dx, 0, 0));
  k.T_world_imu = k.T_world_camera;
  k.width = kW;
  k.height = kH;
  k.held_out = held_out;
  auto be = render::make_backend(cpu_config());
  be->add(truth, 0);
  render::Camera cam;
  cam.width = kW;
  cam.height = kH;
  const CameraIntrinsics in = intrinsics();
  cam.fx = in.fx, cam.fy = in.fy, cam.cx = in.cx, cam.cy = in.cy;
  cam.T_camera_world = k.T_world_camera.inverse();
  const render::RenderImages im = be->render(cam);
  k.rgb.resize(im.rgb.size());
  for (std::size_t i = 0; i < im.rgb.size(); ++i)
    k.rgb[i] = std::uint8_t(std::lround(255.0 * std::clamp(double(im.rgb[i]), 0.0, 1.0)));
  k.depth.assign(im.depth.begin(), im.depth.end());
  return k;
}

MapActorConfig actor_config() {
  MapActorConfig c;
  c.prune_every = 1000000;  // off unless a test wants it
  c.views.recent_segments = 8;
  c.views.recent_views = 3;
  c.views.history_views = 0;
  return c;
}

std::unique_ptr<MapActor> make_actor(const MapActorConfig& c, float lr_sh_dc = 0.05f) {
  return std::make_unique<MapActor>(render::make_backend(cpu_config(lr_sh_dc)), c);
}

// Whether Gaussians [begin, end) of a and b differ in any parameter.
bool differs(const map::Gaussians& a, const map::Gaussians& b, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    if (a.means[i] != b.means[i] || a.opacity_logits[i] != b.opacity_logits[i]) return true;
    for (int c = 0; c < 3; ++c)
      if (a.sh[3 * i + c] != b.sh[3 * i + c]) return true;
  }
  return false;
}

template <class Pred>
bool wait_for(Pred p, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!p()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(MapActorConfig, ParsesAndRejects) {
  const auto root = core::ConfigNode::from_string(
      "trainable_segments: 3\nprune_every: 50\nprune_opacity: 0.01\nmax_prune_ratio: 0.2\n"
      "views: {recent_views: 4, history_views: 2}\n",
      "t.yaml");
  const MapActorConfig c = parse_map_actor_config(root);
  EXPECT_EQ(c.trainable_segments, 3);
  EXPECT_EQ(c.prune_every, 50);
  EXPECT_DOUBLE_EQ(c.prune_opacity, 0.01);
  EXPECT_DOUBLE_EQ(c.max_prune_ratio, 0.2);
  EXPECT_EQ(c.views.recent_views, 4);
  EXPECT_EQ(c.views.history_views, 2);
  EXPECT_THROW(parse_map_actor_config(core::ConfigNode::from_string("prune_everyy: 5\n", "t")),
               core::ConfigError);
  EXPECT_THROW(parse_map_actor_config(core::ConfigNode::from_string("max_prune_ratio: 2\n", "t")),
               core::ConfigError);
}

TEST(MapActor, LiveTrainingLowersLossAndSnapshotsFromAnotherThread) {
  const map::Gaussians truth = plane(20, 10, -1.6f, 1.6f, 1);
  auto actor = make_actor(actor_config());
  actor->start();
  actor->insert_segment(
      perturbed(truth, 2), 0,
      {keyframe(0, -0.1, truth), keyframe(1, 0.0, truth), keyframe(2, 0.1, truth)}, intrinsics());
  ASSERT_TRUE(wait_for([&] { return actor->stats().iterations >= 5; },
                       30.0));  // a hang guard: returns as soon as it holds
  std::size_t seen = 0;
  std::thread reader([&] { seen = actor->request_snapshot().get().size(); });
  reader.join();
  EXPECT_EQ(seen, truth.size());
  ASSERT_TRUE(wait_for([&] { return actor->stats().iterations >= 60; },
                       30.0));  // a hang guard: returns as soon as it holds
  actor->stop();
  const MapActorStats s = actor->stats();
  EXPECT_TRUE(s.error.empty()) << s.error;
  EXPECT_EQ(s.gaussians, truth.size());
  EXPECT_EQ(s.segments, 1u);
  EXPECT_EQ(s.keyframes, 3u);
  EXPECT_LT(s.last_loss, 0.7 * s.first_loss) << "first " << s.first_loss << " last " << s.last_loss;
  EXPECT_EQ(s.refine_iterations, 0u);

  const RefineReport r = actor->refine({5, 0});
  EXPECT_EQ(r.iterations, 5u);
  EXPECT_EQ(actor->stats().refine_iterations, 5u);
  EXPECT_EQ(actor->stats().iterations, s.iterations) << "refinement is counted apart";
}

TEST(MapActor, CorrectionMovesTheSegmentAndItsKeyframes) {
  const map::Gaussians a = plane(6, 4, -1.6f, -0.2f, 3), b = plane(6, 4, 0.2f, 1.6f, 4);
  auto actor = make_actor(actor_config(), 0.f);  // no learning: moves are the correction's
  actor->start();
  actor->insert_segment(a, 0, {keyframe(0, 0.0, a)}, intrinsics());
  actor->insert_segment(b, 1, {keyframe(1, 0.0, b)}, intrinsics());
  const core::SE3 T(core::SO3(), Eigen::Vector3d(0.5, -0.2, 0.1));
  actor->apply_correction(1, T);
  map::Gaussians snap;
  std::thread reader([&] { snap = actor->request_snapshot().get(); });
  reader.join();
  ASSERT_EQ(snap.size(), a.size() + b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(snap.means[i], a.means[i]);
  for (std::size_t i = 0; i < b.size(); ++i) {
    const Eigen::Vector3f want = (T * b.means[i].cast<double>()).cast<float>();
    EXPECT_LT((snap.means[a.size() + i] - want).norm(), 1e-5f);
  }
  const auto pose = actor->keyframe_pose(1);
  ASSERT_TRUE(pose.has_value());
  EXPECT_LT((pose->translation() - T.translation()).norm(), 1e-12);
  EXPECT_LT(actor->keyframe_pose(0)->translation().norm(), 1e-12);
  actor->stop();
}

// A refinement that keeps the K-newest rule (RefineBudget's default unfreezes everything).
RefineBudget frozen_refine(std::uint64_t iterations) {
  RefineBudget b;
  b.iterations = iterations;
  b.all_trainable = false;
  return b;
}

TEST(MapActor, OnlyTheKMostRecentSegmentsTrain) {
  MapActorConfig c = actor_config();
  c.trainable_segments = 2;
  c.views.recent_views = 4;
  auto actor = make_actor(c);
  std::vector<map::Gaussians> truth, start;
  for (int s = 0; s < 4; ++s) {
    const float x0 = -1.6f + 0.8f * float(s);
    truth.push_back(plane(4, 8, x0, x0 + 0.6f, 10 + s));
    start.push_back(perturbed(truth.back(), 20 + s));
  }
  map::Gaussians all_truth = truth[0];
  for (int s = 1; s < 4; ++s)
    all_truth.append(truth[s]);
  for (int s = 0; s < 3; ++s)
    actor->insert_segment(start[s], std::uint32_t(s), {keyframe(s, 0.0, all_truth)}, intrinsics());
  actor->refine(frozen_refine(3));
  const std::size_t n = truth[0].size();
  map::Gaussians before(0);
  for (int s = 0; s < 3; ++s)
    before.append(start[s]);
  auto f = actor->request_snapshot();
  actor->refine(frozen_refine(1));
  const map::Gaussians after3 = f.get();
  EXPECT_FALSE(differs(before, after3, 0, n)) << "segment 0 is frozen";
  EXPECT_TRUE(differs(before, after3, n, 2 * n));
  EXPECT_TRUE(differs(before, after3, 2 * n, 3 * n));

  // A fourth segment freezes segment 1 as well.
  actor->insert_segment(start[3], 3, {keyframe(3, 0.0, all_truth)}, intrinsics());
  auto g = actor->request_snapshot();
  actor->refine(frozen_refine(3));
  const map::Gaussians at_insert = g.get();
  auto h = actor->request_snapshot();
  actor->refine(frozen_refine(1));
  const map::Gaussians later = h.get();
  EXPECT_FALSE(differs(at_insert, later, 0, 2 * n));
  EXPECT_TRUE(differs(at_insert, later, 2 * n, 3 * n));
  EXPECT_TRUE(differs(at_insert, later, 3 * n, 4 * n));
}

TEST(MapActor, PruningRemovesTransparentGaussiansWithinTheBound) {
  MapActorConfig c = actor_config();
  c.prune_every = 1;
  c.prune_opacity = 0.005;
  c.max_prune_ratio = 0.1;
  map::Gaussians g = plane(10, 10, -1.6f, 1.6f, 5);
  for (std::size_t i = 0; i < 30; ++i)
    g.opacity_logits[3 * i] = -10.f;  // sigmoid ≈ 4.5e-5
  auto actor = make_actor(c);
  actor->insert_segment(g, 0, {keyframe(0, 0.0, g)}, intrinsics());
  std::size_t size = g.size(), low = 30;
  for (int pass = 0; pass < 5; ++pass) {
    actor->refine({1, 0});
    const std::size_t now = actor->stats().gaussians;
    const std::size_t removed = size - now;
    const std::size_t cap = std::size_t(std::floor(0.1 * double(size)));
    EXPECT_LE(removed, cap) << "pass " << pass;
    EXPECT_EQ(removed, std::min(low, cap)) << "pass " << pass;
    low -= removed;
    size = now;
  }
  EXPECT_EQ(size, 70u);
  EXPECT_EQ(actor->stats().pruned, 30u);
  auto f = actor->request_snapshot();
  actor->refine({1, 0});
  for (const float o : f.get().opacity_logits)
    EXPECT_EQ(o, 2.f) << "only opaque ones are left";
}

TEST(MapActor, HeldOutKeyframesAreNeverSampled) {
  const map::Gaussians truth = plane(8, 6, -1.6f, 1.6f, 6);
  auto actor = make_actor(actor_config());
  actor->insert_segment(
      truth, 0, {keyframe(0, -0.1, truth), keyframe(1, 0.0, truth, true), keyframe(2, 0.1, truth)},
      intrinsics());
  EXPECT_EQ(actor->refine({10, 0}).iterations, 10u);
  const auto counts = actor->trained_view_counts();
  EXPECT_EQ(counts.count(1), 0u);
  EXPECT_EQ(counts.at(0), 10u);
  EXPECT_EQ(counts.at(2), 10u);
  EXPECT_EQ(actor->stats().held_out, 1u);
  EXPECT_EQ(actor->stats().keyframes, 2u);
  EXPECT_TRUE(actor->keyframe_pose(1).has_value()) << "held-out views keep their pose";
}

TEST(MapActor, StopIsCleanAndIdempotentAndCommandsAreChecked) {
  auto actor = make_actor(actor_config());
  actor->stop();  // never started
  actor->start();
  actor->start();  // no-op while running
  EXPECT_TRUE(actor->running());
  EXPECT_THROW(actor->refine({1, 0}), std::logic_error);
  actor->stop();
  actor->stop();
  EXPECT_FALSE(actor->running());
  EXPECT_THROW(actor->refine({0, 0}), std::invalid_argument);
  EXPECT_EQ(actor->refine({5, 0}).iterations, 0u) << "nothing to train";

  const map::Gaussians g = plane(4, 4, -1.f, 1.f, 7);
  actor->insert_segment(g, 0, {keyframe(0, 0.0, g)}, intrinsics());
  EXPECT_THROW(actor->insert_segment(g, 0, {}, intrinsics()), std::invalid_argument);
  EXPECT_THROW(actor->insert_segment(g, 1, {}, {0, 0, 0, 0}), std::invalid_argument);
  actor->start();  // restart after stop; the destructor stops it
  ASSERT_TRUE(wait_for([&] { return actor->stats().iterations >= 1; },
                       30.0));  // a hang guard: returns as soon as it holds
  EXPECT_TRUE(actor->stats().error.empty());
}

// Tracking first (issue 19): idle slots give the optimizer's time away, counted per
// iteration; the thread entry runs the actor's loop on its own thread; a snapshot is answered
// mid-idle.
TEST(MapActor, IdleSlotsAreCountedPerIterationAndCommandsStillGetThrough) {
  const map::Gaussians truth = plane(8, 6, -1.f, 1.f, 3);
  auto actor = make_actor(actor_config());
  EXPECT_THROW(actor->set_idle_slots(-1), std::invalid_argument);
  std::thread::id hook_thread;
  actor->set_idle_slots(3);
  std::atomic<bool> loop_returned{false};
  actor->start([&](const std::function<void()>& loop) {
    hook_thread = std::this_thread::get_id();
    loop();  // the actor's whole life on its thread runs inside the entry
    loop_returned = true;
  });
  actor->insert_segment(perturbed(truth, 4), 0, {keyframe(0, 0.0, truth)}, intrinsics());
  ASSERT_TRUE(wait_for([&] { return actor->stats().iterations >= 3; },
                       60.0));  // a hang guard: returns as soon as it holds
  actor->stop();
  MapActorStats s = actor->stats();
  EXPECT_TRUE(s.error.empty()) << s.error;
  EXPECT_EQ(s.iterations_shed, 3 * s.iterations);
  EXPECT_NE(hook_thread, std::thread::id());
  EXPECT_NE(hook_thread, std::this_thread::get_id());
  EXPECT_TRUE(loop_returned);  // stop() returned after the loop left the entry

  // An idle that would last for hours: the optimizer really gives its time away (no
  // iteration runs during it), a snapshot is still answered within seconds, and stop() cuts
  // it short.
  actor->set_idle_slots(1'000'000);
  const std::uint64_t at_start = s.iterations;
  actor->start();
  ASSERT_TRUE(wait_for([&] { return actor->stats().iterations >= at_start + 1; }, 60.0));
  const std::uint64_t idling_at = actor->stats().iterations;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(actor->stats().iterations, idling_at) << "an iteration ran during the idle";
  auto snapshot = actor->request_snapshot();
  ASSERT_EQ(snapshot.wait_for(std::chrono::seconds(10)), std::future_status::ready)
      << "a snapshot waited out the idle";
  EXPECT_EQ(snapshot.get().size(), truth.size());
  const auto stop_start = std::chrono::steady_clock::now();
  actor->stop();
  EXPECT_LT(std::chrono::steady_clock::now() - stop_start, std::chrono::seconds(10));
  s = actor->stats();
  actor->set_idle_slots(3);

  actor->set_idle_slots(0);  // back to full time: no more slots shed
  const std::uint64_t before = s.iterations, shed = s.iterations_shed;
  actor->start();
  ASSERT_TRUE(wait_for([&] { return actor->stats().iterations >= before + 2; },
                       60.0));  // a hang guard: returns as soon as it holds
  actor->stop();
  EXPECT_EQ(actor->stats().iterations_shed, shed);
  EXPECT_EQ(actor->refine({2, 0}).iterations, 2u);
  EXPECT_EQ(actor->stats().iterations_shed, shed) << "refinement never idles";
}

TEST(MapActor, AFailedActorReportsAndDoesNotBlockReaders) {
  auto actor = make_actor(actor_config());
  actor->start();
  const map::Gaussians g = plane(4, 4, -1.f, 1.f, 8);
  map::Gaussians other_degree(1);
  other_degree.push_back({0, 0, 2}, Eigen::Vector3f::Constant(-2.f), {1, 0, 0, 0}, 0.f);
  actor->insert_segment(g, 0, {keyframe(0, 0.0, g)}, intrinsics());
  actor->insert_segment(other_degree, 1, {}, intrinsics());  // the backend refuses it
  ASSERT_TRUE(wait_for([&] { return !actor->stats().error.empty(); },
                       30.0));  // a hang guard: returns as soon as it holds
  EXPECT_THROW(actor->request_snapshot().get(), std::runtime_error);
  actor->stop();
}

// A keyframe with a flat grey image (its content does not matter to the test).
map::Keyframe blank_keyframe(std::uint64_t id, const core::SE3& T, bool held_out) {
  map::Keyframe k;
  k.id = k.frame_id = id;
  k.T_world_camera = k.T_world_imu = T;
  k.width = kW;
  k.height = kH;
  k.held_out = held_out;
  k.rgb.assign(std::size_t(kW) * kH * 3, 128);
  return k;
}

// The pixel of the largest accumulated opacity.
std::pair<int, int> brightest(const render::RenderImages& im) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < im.alpha.size(); ++i)
    if (im.alpha[i] > im.alpha[best]) best = i;
  return {int(best % std::size_t(im.width)), int(best / std::size_t(im.width))};
}

TEST(MapActor, SnapshotNowAndRenderHeldOutRefuseWhileRunning) {
  auto actor = make_actor(actor_config());
  actor->start();
  EXPECT_THROW(actor->snapshot_now(), std::logic_error);
  EXPECT_THROW(actor->render_held_out(), std::logic_error);
  actor->stop();
  EXPECT_EQ(actor->snapshot_now().size(), 0u);
  EXPECT_TRUE(actor->render_held_out().empty());
}

TEST(MapActor, SnapshotNowAppliesQueuedCommandsFirst) {
  const map::Gaussians a = plane(4, 3, -1.f, 1.f, 11);
  auto actor = make_actor(actor_config(), 0.f);
  actor->insert_segment(a, 5, {}, intrinsics());
  const core::SE3 T(core::SO3::exp(Eigen::Vector3d(0, 0, 0.3)), Eigen::Vector3d(1, 2, 3));
  actor->apply_correction(5, T);
  const map::Gaussians s = actor->snapshot_now();
  ASSERT_EQ(s.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_LT((s.means[i] - (T * a.means[i].cast<double>()).cast<float>()).norm(), 1e-5f);
  EXPECT_EQ(actor->stats().gaussians, a.size());
  EXPECT_EQ(actor->stats().segments, 1u);
}

TEST(MapActor, RenderHeldOutRendersEveryHeldOutViewAtItsCurrentPose) {
  const CameraIntrinsics in = intrinsics();
  // One small opaque Gaussian 2 m in front of held-out camera 1, on its pixel (40, 12).
  const core::SE3 T1(core::SO3::exp(Eigen::Vector3d(0, -0.15, 0)), Eigen::Vector3d(0.4, 0.1, 0));
  const double z = 2.0;
  const Eigen::Vector3d X_c((40 - in.cx) * z / in.fx, (12 - in.cy) * z / in.fy, z);
  const Eigen::Vector3d X_w = T1 * X_c;
  map::Gaussians g(0);
  g.push_back(X_w.cast<float>(), Eigen::Vector3f::Constant(std::log(0.04f)), {1, 0, 0, 0}, 4.f,
              {float((0.9 - 0.5) / kC0), float((0.2 - 0.5) / kC0), float((0.1 - 0.5) / kC0)});
  auto actor = make_actor(actor_config(), 0.f);
  actor->insert_segment(g, 0,
                        {blank_keyframe(0, core::SE3(), false), blank_keyframe(1, T1, true),
                         blank_keyframe(2, core::SE3(), true)},
                        in);
  auto views = actor->render_held_out();
  ASSERT_EQ(views.size(), 2u) << "only the held-out keyframes, in insertion order";
  EXPECT_EQ(views[0].keyframe.id, 1u);
  EXPECT_EQ(views[1].keyframe.id, 2u);
  for (const auto& v : views) {
    EXPECT_TRUE(v.keyframe.held_out);
    EXPECT_EQ(v.images.width, kW);
    EXPECT_EQ(v.images.height, kH);
    ASSERT_EQ(v.images.rgb.size(), std::size_t(kW) * kH * 3);
  }
  EXPECT_EQ(brightest(views[0].images), std::make_pair(40, 12));
  const std::size_t px = std::size_t(12) * kW + 40;
  EXPECT_GT(views[0].images.alpha[px], 0.5f);
  EXPECT_GT(views[0].images.rgb[3 * px], views[0].images.rgb[3 * px + 2]) << "red, not blue";
  EXPECT_LT(views[0].images.alpha[std::size_t(40) * kW + 5], 1e-3f) << "far from the splat";
  // The same Gaussian seen by camera 2 (identity pose) lands at its projection there.
  const int u2 = int(std::lround(in.fx * X_w.x() / X_w.z() + in.cx));
  const int v2 = int(std::lround(in.fy * X_w.y() / X_w.z() + in.cy));
  ASSERT_TRUE(u2 >= 0 && u2 < kW && v2 >= 0 && v2 < kH);
  ASSERT_NE(std::make_pair(u2, v2), std::make_pair(40, 12));
  const auto [bx, by] = brightest(views[1].images);
  EXPECT_LE(std::abs(bx - u2), 1);
  EXPECT_LE(std::abs(by - v2), 1);

  // A correction moves the segment and its held-out views together: the splat stays on
  // pixel (40, 12) of view 1, whose recorded pose is the corrected one.
  const core::SE3 C(core::SO3::exp(Eigen::Vector3d(0.1, 0, 0.2)), Eigen::Vector3d(-0.3, 0.2, 0.1));
  actor->apply_correction(0, C);
  views = actor->render_held_out();
  ASSERT_EQ(views.size(), 2u);
  EXPECT_LT((views[0].keyframe.T_world_camera.translation() - (C * T1).translation()).norm(),
            1e-12);
  EXPECT_EQ(brightest(views[0].images), std::make_pair(40, 12));
  EXPECT_GT(views[0].images.alpha[px], 0.5f);
}

TEST(MapActor, RefineWithAllTrainableAlsoTrainsOlderSegments) {
  MapActorConfig c = actor_config();
  c.trainable_segments = 1;
  std::vector<map::Gaussians> truth, start;
  for (int s = 0; s < 3; ++s) {
    const float x0 = -0.9f + 0.6f * float(s);
    truth.push_back(plane(3, 6, x0, x0 + 0.4f, 30 + s));
    start.push_back(perturbed(truth.back(), 40 + s));
  }
  map::Gaussians all_truth = truth[0];
  for (int s = 1; s < 3; ++s)
    all_truth.append(truth[s]);
  auto actor = make_actor(c);
  for (int s = 0; s < 3; ++s)
    actor->insert_segment(start[s], std::uint32_t(s), {keyframe(s, 0.0, all_truth)}, intrinsics());
  const std::size_t n = truth[0].size();
  const map::Gaussians before = actor->snapshot_now();

  RefineBudget frozen{2, 0};
  frozen.all_trainable = false;
  EXPECT_EQ(actor->refine(frozen).iterations, 2u);
  const map::Gaussians after_frozen = actor->snapshot_now();
  EXPECT_FALSE(differs(before, after_frozen, 0, 2 * n)) << "segments 0 and 1 are frozen (K = 1)";
  EXPECT_TRUE(differs(before, after_frozen, 2 * n, 3 * n));

  RefineBudget all{2, 0};
  EXPECT_TRUE(all.all_trainable) << "the default";
  EXPECT_EQ(actor->refine(all).iterations, 2u);
  const map::Gaussians after_all = actor->snapshot_now();
  EXPECT_TRUE(differs(after_frozen, after_all, 0, n));
  EXPECT_TRUE(differs(after_frozen, after_all, n, 2 * n));
  EXPECT_TRUE(differs(after_frozen, after_all, 2 * n, 3 * n));

  // Once unfrozen by the refinement they stay trainable.
  EXPECT_EQ(actor->refine(frozen).iterations, 2u);
  EXPECT_TRUE(differs(after_all, actor->snapshot_now(), 0, n));
}

}  // namespace
}  // namespace rmgs::mapping
