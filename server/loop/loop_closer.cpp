#include "loop/loop_closer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/log.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/loop_registration.hpp"
#include "loop/registration_cloud.hpp"
#include "loop/source_set.hpp"
#include "map/rigid_transform.hpp"

namespace rmgs::loop {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kRadToDeg = 180.0 / M_PI;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double angle_deg(const core::SE3& T) {
  return T.rotation().log().norm() * kRadToDeg;
}

// The odometry edge's information: the front-end's covariance at the loopframe with its
// standard deviations floored (the filter is confident relative to its local map, which
// itself drifts).
core::Mat6 odometry_information(const core::Mat6& cov, const LoopClosureConfig& c) {
  core::Mat6 s = 0.5 * (cov + cov.transpose());
  const double t2 = c.odometry_min_sigma_m * c.odometry_min_sigma_m;
  const double r = c.odometry_min_sigma_deg / kRadToDeg;
  for (int i = 0; i < 6; ++i)
    s(i, i) = std::max(s(i, i), i < 3 ? t2 : r * r);
  Eigen::LLT<core::Mat6> llt(s);
  if (llt.info() != Eigen::Success) {  // not positive definite: keep the floors only
    s.setZero();
    for (int i = 0; i < 6; ++i)
      s(i, i) = i < 3 ? t2 : r * r;
    return s.inverse();
  }
  return llt.solve(core::Mat6::Identity());
}

// g[indices] without colour: what a LoopTrial keeps of a registration's input.
map::Gaussians shapes_of(const map::Gaussians& g, const std::vector<std::size_t>& indices) {
  map::Gaussians out(0);
  for (const std::size_t i : indices)
    out.push_back(g.means[i], g.log_scales[i], g.rotations[i], g.opacity_logits[i]);
  return out;
}

}  // namespace

LoopTrial LoopCloser::trial_of(const Node& cur, const Node& cand, bool coarse_first,
                               map::Gaussians source, map::Gaussians target) const {
  LoopTrial t;
  t.from = cand.id;
  t.to = cur.id;
  t.from_stamp = cand.stamp;
  t.to_stamp = cur.stamp;
  t.T_world_from = cand.T_world;
  t.T_world_to = cur.T_world;
  t.to_stored_map = cand.stored;
  t.coarse_first = coarse_first;
  t.path_m = std::abs(cur.path_m - cand.path_m);
  t.source = std::move(source);
  t.target = std::move(target);
  return t;
}

LoopCloser::LoopCloser(const LoopClosureConfig& config, MapAccess access)
    : config_(config), access_(std::move(access)), graph_(config.graph) {
  config_.check();
  if (!access_.snapshot || !access_.correct_segment || !access_.correct_world)
    throw std::invalid_argument("LoopCloser: every map access function is required");
}

LoopCloser::~LoopCloser() {
  stop();
}

void LoopCloser::add_stored(const LoopframeEvent& e) {
  if (thread_.joinable()) throw std::logic_error("LoopCloser::add_stored after start()");
  Node n;
  n.id = e.loopframe_id;
  n.segment = e.segment_id;
  n.index = order_.size();
  n.stored = true;
  n.stamp = e.stamp;
  n.T_world = e.T_world_imu;
  n.T_odom = e.T_odom_imu;
  n.keyframes = e.keyframes;
  n.intrinsics = e.intrinsics;
  graph_.add_node(n.id, n.T_world);
  graph_.set_fixed(n.id);
  candidates_.add({n.id, std::uint64_t(n.index), n.stamp, n.T_world.translation(), true});
  order_.push_back(n.id);
  nodes_[n.id] = std::move(n);
  has_stored_ = true;
}

void LoopCloser::start(core::ThreadEntry entry) {
  if (thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = false;
  }
  thread_ = std::thread(
      [this, entry = std::move(entry)] { core::enter_thread(entry, [this] { run(); }); });
}

void LoopCloser::post(LoopframeEvent e) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stats_.error.empty()) return;  // the thread is gone
    queue_.push_back(std::move(e));
  }
  cv_.notify_all();
}

void LoopCloser::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] {
    return (queue_.empty() && !busy_) || !stats_.error.empty() || !thread_.joinable();
  });
}

void LoopCloser::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  queue_.clear();
  cv_.notify_all();
}

LoopClosureStats LoopCloser::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::map<std::uint32_t, NodePoses> LoopCloser::session_nodes() const {
  if (thread_.joinable()) throw std::logic_error("LoopCloser::session_nodes while running");
  std::map<std::uint32_t, NodePoses> out;
  for (const auto& [id, n] : nodes_)
    if (!n.stored) out[n.segment] = {n.T_world, n.T_odom};
  return out;
}

void LoopCloser::run() {
  for (;;) {
    LoopframeEvent e;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      e = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    const auto t0 = Clock::now();
    try {
      handle(std::move(e));
    } catch (const std::exception& ex) {
      spdlog::error("loop closure stopped: {}", ex.what());
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.error = ex.what();
      busy_ = false;
      queue_.clear();
      cv_.notify_all();
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const double s = seconds_since(t0);
    stats_.busy_s += s;
    stats_.max_event_s = std::max(stats_.max_event_s, s);
    busy_ = false;
    cv_.notify_all();
  }
}

void LoopCloser::reject(const std::string& why) {
  spdlog::info("loop candidate rejected: {}", why);
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.rejections[why];
}

void LoopCloser::issue_world(const core::SE3& T) {
  world_issued_ = T * world_issued_;
  access_.correct_world(T);
}

void LoopCloser::handle(LoopframeEvent e) {
  // Mapped before the latest corrections reached the mapper: bring it up to date first.
  const core::SE3 behind = world_issued_ * e.world_applied.inverse();
  if (behind.translation().norm() > 1e-9 || behind.rotation().log().norm() > 1e-12) {
    e.T_world_imu = behind * e.T_world_imu;
    map::rigid_transform(e.keyframes, behind);
    map::rigid_transform(e.source, behind);
    access_.correct_segment(e.segment_id, behind);
    if (access_.deduplicate_segment && stats().aligned_to_stored)
      access_.deduplicate_segment(e.segment_id);
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.events;
  }
  if (nodes_.count(e.loopframe_id))
    throw std::invalid_argument("LoopCloser: loopframe " + std::to_string(e.loopframe_id) +
                                " posted twice");
  Node n;
  n.id = e.loopframe_id;
  n.segment = e.segment_id;
  n.index = order_.size();
  n.stamp = e.stamp;
  n.T_world = e.T_world_imu;
  n.T_odom = e.T_odom_imu;
  n.keyframes = e.keyframes;
  n.intrinsics = e.intrinsics;
  graph_.add_node(n.id, n.T_world);
  if (last_session_node_) {
    const Node& prev = nodes_.at(*last_session_node_);
    const core::SE3 rel = prev.T_odom.inverse() * n.T_odom;
    n.path_m = prev.path_m + rel.translation().norm();
    graph_.add_odometry_edge(prev.id, n.id, rel,
                             odometry_information(e.odometry_covariance, config_));
  }
  last_session_node_ = n.id;
  order_.push_back(n.id);
  nodes_[n.id] = n;
  candidates_.add({n.id, std::uint64_t(n.index), n.stamp, n.T_world.translation(), false});
  if (!config_.enabled) return;
  if (last_loop_index_ &&
      n.index - *last_loop_index_ <= std::size_t(config_.loopframes_between_loops))
    return;  // this stretch has its loop

  // Nearest first: the session's own history, and the stored map's loopframes (farther out
  // while the session is not aligned to it yet).
  const bool unaligned = has_stored_ && !stats().aligned_to_stored;
  CandidateQuery q;
  q.radius_m = config_.candidate_radius_m;
  q.skip_recent_count = std::size_t(config_.skip_recent);
  q.min_time_gap_s = config_.min_time_gap_s;
  std::vector<LoopCandidate> found = candidates_.query(n.id, q);
  if (!config_.in_session_loops)  // the stored map's loopframes only
    found.erase(std::remove_if(found.begin(), found.end(),
                               [](const LoopCandidate& c) { return !c.stored; }),
                found.end());
  if (unaligned) {  // the stored map's loopframes from farther out, nearest first
    q.radius_m = config_.stored_candidate_radius_m;
    std::vector<LoopCandidate> far = candidates_.query(n.id, q);
    std::vector<LoopCandidate> merged;
    for (const LoopCandidate& c : far)
      if (c.stored) merged.push_back(c);
    for (const LoopCandidate& c : found)
      if (!c.stored) merged.push_back(c);
    std::stable_sort(
        merged.begin(), merged.end(),
        [](const LoopCandidate& a, const LoopCandidate& b) { return a.distance_m < b.distance_m; });
    found = std::move(merged);
  }
  if (found.empty()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.with_candidates;
  }
  std::optional<MapAccess::Snapshot> snap;
  int tried = 0;
  for (const LoopCandidate& c : found) {
    if (tried >= config_.max_attempts) break;
    ++tried;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.candidates_tried;
    }
    if (!snap) snap = access_.snapshot();
    if (try_candidate(nodes_.at(n.id), nodes_.at(c.id), e.source, *snap)) {
      last_loop_index_ = n.index;
      break;
    }
  }
}

bool LoopCloser::try_candidate(const Node& cur, const Node& cand, const map::Gaussians& given,
                               MapAccess::Snapshot& snap) {
  const auto t0 = Clock::now();
  // Source: the current segment near its keyframes; target: what the candidate's keyframes
  // (and their neighbours') see, without the source segment.
  const map::Gaussians& src_g = given.size() == 0 ? snap.gaussians : given;
  const std::vector<std::size_t> src_near =
      given.size() == 0 ? segment_source_set(snap.gaussians, snap.segment_ids, cur.segment,
                                             cur.keyframes, config_.target_max_distance_m)
                        : near_keyframes(given, cur.keyframes, config_.target_max_distance_m);
  const std::vector<std::size_t> src = thin_by_voxel(src_g, src_near, config_.voxel_m);
  if (src.size() < config_.min_source) {
    reject("source set too small");
    return false;
  }
  // The target is the candidate's neighbourhood in the graph only: those segments are tied
  // to the candidate by a few metres of odometry, so the registration measures the pose
  // relative to it. Other visits of the same place (a later lap, the current one's last
  // segments) carry other drift; in the target they would pull the registration towards
  // an average of the visits.
  std::vector<map::Keyframe> views;
  SegmentFilter segments;
  PinholeIntrinsics in = cand.intrinsics;
  const std::size_t lo = cand.index >= std::size_t(config_.target_segments_around)
                             ? cand.index - std::size_t(config_.target_segments_around)
                             : 0;
  for (std::size_t i = lo;
       i <= cand.index + std::size_t(config_.target_segments_around) && i < order_.size(); ++i) {
    const Node& m = nodes_.at(order_[i]);
    if (m.stored != cand.stored || m.id == cur.id) continue;  // the same map's neighbours only
    views.insert(views.end(), m.keyframes.begin(), m.keyframes.end());
    segments.only.push_back(m.segment);
  }
  TargetSetConfig tc;
  tc.d_max_m = config_.target_max_distance_m;
  const std::vector<std::size_t> tgt_seen =
      target_set(snap.gaussians, snap.segment_ids, views, in, segments, tc);
  const std::vector<std::size_t> tgt = thin_by_voxel(snap.gaussians, tgt_seen, config_.voxel_m);
  if (tgt.size() < config_.min_target) {
    reject("target set too small");
    return false;
  }

  const bool cross = cand.stored && !stats().aligned_to_stored;
  if (access_.observe_trial)
    access_.observe_trial(trial_of(cur, cand, cross, shapes_of(src_g, src_near),
                                   shapes_of(snap.gaussians, tgt_seen)));
  const RegistrationCloud source = loop_cloud(src_g, src, config_);
  const GicpTarget target(loop_cloud(snap.gaussians, tgt, config_));
  const LoopRegistration reg = register_loop(source, target, cross, config_);
  const GicpResult& fine = reg.fine;
  spdlog::debug(
      "loop {} -> {}: source {}, target {}, coarse {} it, fine {} it, rmse {:.3f} m, "
      "inliers {:.2f}, converged {}",
      cur.id, cand.id, src.size(), tgt.size(), reg.coarse_iterations, fine.iterations, fine.rmse_m,
      fine.inlier_ratio, fine.converged);
  const LoopJudgement j = judge_loop(fine, cur.T_world, cur.path_m - cand.path_m, cross, config_);
  if (j.verdict == LoopVerdict::kConsistent) {
    spdlog::debug("loop {} -> {}: consistent with the odometry ({:.3f} m, {:.2f} deg)", cur.id,
                  cand.id, j.correction_m, j.correction_deg);
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.consistent;
    return true;  // this stretch is checked: the cool-down applies
  }
  if (j.verdict != LoopVerdict::kAccepted) {
    reject(rejection_reason(j.verdict));
    return false;
  }
  // How far the loop moves the current loopframe (world ← world correction applied to it).
  const core::SE3& C = fine.T_target_source;
  const core::SE3 moved = C * cur.T_world;
  if (cross) move_session(C);  // the session joins the stored map's frame
  const Node& now = nodes_.at(cur.id);
  // Loop edge cand → cur: T_cand⁻¹ · (C · T_cur) (after an alignment, C is already applied).
  const core::SE3 T_cur = cross ? now.T_world : moved;
  const core::SE3 meas = cand.T_world.inverse() * T_cur;
  // The registration's information is for a right perturbation of C; the edge's is for one
  // of the measurement: C Exp(ξ) T_cur = C T_cur Exp(Ad(T_cur⁻¹) ξ), so Λ = Adᵀ H Ad with
  // Ad = Ad(T_cur).
  const core::Mat6 Ad = T_cur.adjoint();
  core::Mat6 info = config_.loop_information_scale * (Ad.transpose() * fine.information * Ad);
  info = 0.5 * (info + info.transpose()) + 1e-6 * core::Mat6::Identity();
  const EdgeId edge = graph_.add_loop_edge(cand.id, cur.id, meas, info);
  const PoseGraphSolution sol = graph_.solve(config_.solve);
  if (!sol.report.usable) {
    graph_.remove_edge(edge);
    reject("pose graph failed: " + sol.report.message);
    return false;
  }
  apply_solution(sol);

  LoopClosure l;
  l.from = cand.id;
  l.to = cur.id;
  l.from_stamp = cand.stamp;
  l.to_stamp = cur.stamp;
  l.T_from_to = meas;
  l.to_stored_map = cand.stored;
  l.correction_m = j.correction_m;
  l.correction_deg = j.correction_deg;
  l.rmse_m = fine.rmse_m;
  l.inliers = fine.inliers;
  l.source = src.size();
  l.target = tgt.size();
  l.seconds = seconds_since(t0);
  spdlog::info(
      "loop closed: loopframe {} -> {}{}: moved {:.3f} m / {:.2f} deg, rmse {:.3f} m, {} of {} "
      "inliers, {:.2f} s",
      cur.id, cand.id, cand.stored ? " (stored map)" : "", j.correction_m, j.correction_deg,
      fine.rmse_m, fine.inliers, src.size(), l.seconds);
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.accepted;
  stats_.loops.push_back(l);
  return true;
}

void LoopCloser::apply_solution(const PoseGraphSolution& sol) {
  const double min_rad = config_.min_correction_deg / kRadToDeg;
  std::uint64_t moved = 0;
  for (const auto& [id, u] : sol.nodes) {
    Node& n = nodes_.at(id);
    if (n.stored) continue;
    const core::SE3& C = u.T_correction;
    n.T_world = u.T_world_node;
    if (C.translation().norm() < config_.min_correction_m && C.rotation().log().norm() < min_rad)
      continue;
    map::rigid_transform(n.keyframes, C);
    candidates_.update_position(id, n.T_world.translation());
    access_.correct_segment(n.segment, C);
    ++moved;
  }
  // Frames after the newest node follow its correction.
  if (last_session_node_) {
    const auto it = sol.nodes.find(*last_session_node_);
    if (it != sol.nodes.end()) issue_world(it->second.T_correction);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.segments_corrected += moved;
}

void LoopCloser::move_session(const core::SE3& C) {
  std::uint64_t moved = 0;
  for (auto& [id, n] : nodes_) {
    if (n.stored) continue;
    n.T_world = C * n.T_world;
    graph_.set_pose(id, n.T_world);
    map::rigid_transform(n.keyframes, C);
    candidates_.update_position(id, n.T_world.translation());
    access_.correct_segment(n.segment, C);
    if (access_.deduplicate_segment) access_.deduplicate_segment(n.segment);
    ++moved;
  }
  issue_world(C);
  spdlog::info("session aligned to the stored map: moved {:.2f} m / {:.1f} deg",
               C.translation().norm(), angle_deg(C));
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.aligned_to_stored = true;
  stats_.alignment = C;
  stats_.segments_corrected += moved;
}

}  // namespace rmgs::loop
