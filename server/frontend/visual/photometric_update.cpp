#include "frontend/visual/photometric_update.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "frontend/visual/patch_equations.hpp"

namespace rmgs::frontend {
namespace {

constexpr int kZCell = kPatchSize;  // z-buffer cell side, level-0 pixels

// True when the depth image has a valid sample nearer than z − margin in the 5×5 window.
bool hidden_by_depth(const cv::Mat& depth, const Eigen::Vector2d& u, double z, double margin) {
  const int cx = static_cast<int>(std::lround(u.x())), cy = static_cast<int>(std::lround(u.y()));
  for (int y = std::max(0, cy - 2); y <= std::min(depth.rows - 1, cy + 2); ++y) {
    const float* row = depth.ptr<float>(y);
    for (int x = std::max(0, cx - 2); x <= std::min(depth.cols - 1, cx + 2); ++x)
      if (row[x] > 0 && row[x] < z - margin) return true;  // NaN compares false
  }
  return false;
}

// dᵀ P⁻¹ d over the pose block (rotation then position, contiguous in the state), with P's
// pose block factored once per prior.
class PoseNis {
 public:
  explicit PoseNis(const StateCov& P)
      : ldlt_(Eigen::Matrix<double, 6, 6>(P.block<6, 6>(kRot, kRot))) {
    static_assert(kPos == kRot + 3, "the pose block is contiguous");
  }
  double operator()(const StateVec& d) const {
    if (ldlt_.info() != Eigen::Success) return 0;
    const Eigen::Matrix<double, 6, 1> d_pose = d.segment<6>(kRot);
    return d_pose.dot(ldlt_.solve(d_pose));
  }

 private:
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt_;
};

// The information scale α in (0, 1] at which the camera moves the pose by `max_nis` squared
// σ of the prior: from the converged iterate x and its normal equations, one Gauss–Newton step
// with the rows scaled by α is the α-weighted solution (the photometric rows are close to
// linear this near the solution); the NIS grows with α, so α is bisected. Writes the scaled
// solution into *x and the scaled equations into *eq.
double limit_disagreement(const Belief& prior, const PoseNis& pose_nis, double max_nis, NavState* x,
                          NormalEquations* eq) {
  const StateCov P0inv = prior_information(prior);  // once for the whole bisection
  const auto nis_at = [&](double alpha, NavState* out) {
    NormalEquations scaled = *eq;
    scaled.A *= alpha;
    scaled.b *= alpha;
    const IeskfStep step = ieskf_iterate(prior, P0inv, *x, scaled);
    if (out) *out = step.x;
    return step.ok ? pose_nis(step.x.boxminus(prior.x)) : 0.0;
  };
  double lo = 0, hi = 1;
  for (int i = 0; i < 20; ++i) {
    const double mid = 0.5 * (lo + hi);
    (nis_at(mid, nullptr) > max_nis ? hi : lo) = mid;
  }
  const double alpha = std::max(lo, 1e-6);
  nis_at(alpha, x);
  eq->A *= alpha;
  eq->b *= alpha;
  return alpha;
}

}  // namespace

PhotometricUpdate::PhotometricUpdate(VisualConfig config) : config_(config) {
  validate(config_);
}

void PhotometricUpdate::select_visible(const ImagePyramid& pyr, const PinholeCamera& nominal,
                                       const VisualMap& map, const NavState& x,
                                       const cv::Mat& depth, VisualUpdateStats* st) {
  const PinholeCamera camera = nominal.corrected(x);
  cands_.clear();
  const bool use_depth = !depth.empty() && depth.type() == CV_32FC1 && depth.cols == pyr.width() &&
                         depth.rows == pyr.height();
  const int gw = (pyr.width() + kZCell - 1) / kZCell, gh = (pyr.height() + kZCell - 1) / kZCell;
  zbuf_.assign(static_cast<std::size_t>(gw * gh), std::numeric_limits<float>::infinity());
  const auto& pts = map.points();
  const RowPoses rows(camera, motion_, x);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!(pts[i].level_mask & 1u)) continue;
    const core::Vec3 p_c = camera.T_camera_imu() * rows.at(pts[i].p_world).p_i;
    if (!(p_c.z() >= config_.min_depth_m)) continue;
    const Eigen::Vector2d u = camera.project(p_c);
    if (!patch_fits(pyr.level(0), u.x(), u.y())) continue;
    if (use_depth && hidden_by_depth(depth, u, p_c.z(), config_.occlusion_margin_m)) {
      ++st->occluded;
      continue;
    }
    Candidate c;
    c.point = static_cast<int>(i);
    c.depth = static_cast<float>(p_c.z());
    c.cell = int(u.y()) / kZCell * gw + int(u.x()) / kZCell;
    float& zb = zbuf_[static_cast<std::size_t>(c.cell)];
    zb = std::min(zb, c.depth);
    cands_.push_back(c);
  }
  const float margin = static_cast<float>(config_.occlusion_margin_m);
  const auto hidden = std::remove_if(cands_.begin(), cands_.end(), [&](const Candidate& c) {
    return c.depth > zbuf_[static_cast<std::size_t>(c.cell)] + margin;
  });
  st->occluded += static_cast<int>(cands_.end() - hidden);
  cands_.erase(hidden, cands_.end());

  // Warp each reference into the prior's view (compacting cands_ to those that warp).
  if (warped_.size() < cands_.size() * kMaxPyramidLevels * kPatchArea)
    warped_.resize(cands_.size() * kMaxPyramidLevels * kPatchArea);
  if (ref_calib_jac_.size() < cands_.size()) ref_calib_jac_.resize(cands_.size());
  // The warp's shape hardly depends on the row's few ms of motion: the stamp's pose.
  const core::SE3 T_cw = camera.T_camera_world(x);
  std::size_t n = 0;
  for (std::size_t ci = 0; ci < cands_.size(); ++ci) {
    Candidate c = cands_[ci];
    if (warp_reference(camera, x, T_cw, pts[static_cast<std::size_t>(c.point)], n, &c))
      cands_[n++] = c;
  }
  cands_.resize(n);
  st->visible = static_cast<int>(cands_.size());
}

bool PhotometricUpdate::warp_reference(const PinholeCamera& camera, const NavState& x,
                                       const core::SE3& T_cw, const VisualMapPoint& p,
                                       std::size_t slot, Candidate* c) {
  constexpr double h = 4.0;  // finite-difference step, level-0 px (A is affine: exact for it)
  // The reference view under the calibration of x: where its window was sampled (the
  // calibration then) and where the point is now seen in it differ by `shift`.
  const core::SE3 T_ref_cw = reference_T_camera_world(p, camera, x);
  const core::Vec3 pr = T_ref_cw * p.p_world, pr_then = p.ref_T_camera_world * p.p_world;
  if (!(pr.z() > 0) || !(pr_then.z() > 0)) return false;
  const core::SE3 T_cur_ref = T_cw * T_ref_cw.inverse();
  const Eigen::Vector2d ur = camera.project(pr);
  const Eigen::Vector2d shift = ur - camera.project(pr_then);  // level-0 px
  const Eigen::Vector2d uc = camera.project(T_cur_ref * pr);
  // A = ∂u_cur/∂u_ref for the plane through the point fronto-parallel to the reference
  // camera (the same at every level).
  Eigen::Matrix2d A;
  for (int k = 0; k < 2; ++k) {
    const core::Vec3 q = T_cur_ref * camera.unproject(ur + h * Eigen::Vector2d::Unit(k), pr.z());
    if (!(q.z() > 0)) return false;
    A.col(k) = (camera.project(q) - uc) / h;
  }
  const double det = A.determinant();
  if (!(det > 0.25 && det < 4.0)) return false;  // a view too different from the reference
  const Eigen::Matrix2d Ainv = A.inverse();
  // Window coordinates of patch sample (i, j): w0 + i·a0 + j·a1 (affine, so the four corners
  // bound them all).
  constexpr double half_p = 0.5 * (kPatchSize - 1), half_w = 0.5 * (kRefSide - 1);
  const Eigen::Vector2d a0 = Ainv.col(0), a1 = Ainv.col(1);
  const Eigen::Vector2d centred = Eigen::Vector2d::Constant(half_w) - half_p * (a0 + a1);
  c->level_mask = 0;
  for (int l = 0; l < kMaxPyramidLevels; ++l) {
    if (!(p.level_mask & (1u << l))) continue;
    const Eigen::Vector2d w0 = centred + shift / double(1 << l);
    bool inside = true;
    for (int corner = 0; corner < 4; ++corner) {
      const Eigen::Vector2d w = w0 + (kPatchSize - 1) * ((corner & 1) * a0 + (corner >> 1) * a1);
      inside = inside && w.x() >= 0 && w.y() >= 0 && w.x() <= kRefSide - 1 && w.y() <= kRefSide - 1;
    }
    if (!inside) continue;  // the view changed too much for the stored window
    float* out = warped_.data() + (slot * kMaxPyramidLevels + std::size_t(l)) * kPatchArea;
    for (int j = 0; j < kPatchSize; ++j)
      for (int i = 0; i < kPatchSize; ++i) {
        const Eigen::Vector2d w = w0 + double(i) * a0 + double(j) * a1;
        window_value(p.window(l), w.x(), w.y(), out + j * kPatchSize + i);
      }
    c->level_mask |= 1u << l;
  }
  if (!(c->level_mask & 1u)) return false;
  if (estimates_calibration()) {
    // How the reference pixel moves with the calibration, seen in the current view.
    const Mat26 J_ref =
        camera.pose_jacobian(camera.T_imu_camera() * pr, pr, T_ref_cw.rotation().matrix());
    ref_calib_jac_[slot] =
        A * camera.calibration_jacobian(pr, J_ref, p.ref_omega_imu, p.ref_v_world);
  }
  return true;
}

int PhotometricUpdate::build(const ImagePyramid& pyr, const PinholeCamera& nominal,
                             const VisualMap& map, const NavState& x, int level,
                             NormalEquations* eq, double* sum_sq, int* pixels) {
  const PinholeCamera camera = nominal.corrected(x);
  const CameraCalibrationConfig& calib = config_.calibration;
  const bool with_calib = estimates_calibration();
  // The calibration's move since the references were warped (select_visible, at the prior).
  const Eigen::Matrix<double, kCamDim, 1> d_calib =
      with_calib
          ? Eigen::Matrix<double, kCamDim, 1>(x.boxminus(warped_at_).segment<kCamDim>(kCamRot))
          : Eigen::Matrix<double, kCamDim, 1>::Zero();
  eq->clear();
  *sum_sq = 0;
  *pixels = 0;
  const cv::Mat& img = pyr.level(level);
  const core::SE3& T_ci = camera.T_camera_imu();
  const core::Mat3 R_ci = T_ci.rotation().matrix();
  const RowPoses rows(camera, motion_, x);
  const double scale = 1.0 / double(1 << level);
  const double tau = x.inv_exposure;
  const double w0 = 1.0 / config_.img_point_cov;
  const double k = huber_k_;
  const bool expo = config_.estimate_exposure;
  const std::uint32_t bit = 1u << level;
  const auto& pts = map.points();
  alignas(32) float I[kPatchArea], gx[kPatchArea], gy[kPatchArea];
  int used = 0;
  for (Candidate& c : cands_) {
    c.in_last_build = false;
    if (c.outlier) continue;
    const std::size_t ci = static_cast<std::size_t>(&c - cands_.data());
    const VisualMapPoint& p = pts[static_cast<std::size_t>(c.point)];
    if (!(c.level_mask & bit)) continue;
    const RowPoint row = rows.at(p.p_world);
    const core::Vec3& p_i = row.p_i;
    const core::Vec3 p_c = T_ci * p_i;
    if (!(p_c.z() >= config_.min_depth_m)) continue;
    const Eigen::Vector2d ul = to_level(camera.project(p_c), level);
    if (!sample_patch_gradients(img, ul.x(), ul.y(), I, gx, gy)) continue;
    // Residuals, Huber weights and the 64-term patch sums in float (vectorizable).
    const float* ref = warped_.data() + (ci * kMaxPyramidLevels + std::size_t(level)) * kPatchArea;
    const float tr = static_cast<float>(p.ref_inv_exposure), tf = static_cast<float>(tau);
    const float kf = static_cast<float>(k), w0f = static_cast<float>(w0);
    // The warped reference follows the calibration to first order: it moves by s (level px),
    // and τ_ref ∇W ≈ τ ∇I at the solution.
    float sx = 0, sy = 0;
    if (with_calib) {
      const Eigen::Vector2d s_ref = ref_calib_jac_[ci] * d_calib * scale;
      sx = static_cast<float>(s_ref.x()), sy = static_cast<float>(s_ref.y());
    }
    alignas(32) float r[kPatchArea], w[kPatchArea];
    for (int q = 0; q < kPatchArea; ++q) {
      r[q] = tr * ref[q] - tf * I[q] + tf * (gx[q] * sx + gy[q] * sy);
      const float ar = std::abs(r[q]);
      w[q] = ar <= kf ? w0f : w0f * kf / ar;
    }
    float m00 = 0, m01 = 0, m02 = 0, m11 = 0, m12 = 0, m22 = 0, b0 = 0, b1 = 0, b2 = 0;
    float wrr = 0, sqf = 0;
    for (int q = 0; q < kPatchArea; ++q) {
      const float ax = tf * gx[q], ay = tf * gy[q], ae = I[q];
      const float wx = w[q] * ax, wy = w[q] * ay, we = w[q] * ae;
      m00 += wx * ax, m01 += wx * ay, m02 += wx * ae;
      m11 += wy * ay, m12 += wy * ae, m22 += we * ae;
      b0 += wx * r[q], b1 += wy * r[q], b2 += we * r[q];
      wrr += w[q] * r[q] * r[q];
      sqf += r[q] * r[q];
    }
    PatchSystem s;
    s.m00 = m00, s.m01 = m01, s.m02 = m02, s.m11 = m11, s.m12 = m12, s.m22 = m22;
    s.b0 = b0, s.b1 = b1, s.b2 = b2, s.wrr = wrr, s.pixels = kPatchArea;
    const double sq = sqf;
    // The row's rotation in place of the stamp's (equal without a rolling shutter); the
    // perturbation is still the stamp's state's, which differs by O(ω dt · δθ).
    const Mat26 J0 = camera.pose_jacobian(p_i, p_c, R_ci * row.R_iw);
    const Mat26 J = J0 * scale;
    if (with_calib) {
      Mat27 Jc = (camera.calibration_jacobian(p_c, J0, motion_.omega_imu, x.v_world) -
                  ref_calib_jac_[ci]) *
                 scale;
      if (!calib.estimate_rotation) Jc.leftCols<3>().setZero();
      if (!calib.estimate_translation) Jc.middleCols<3>(3).setZero();
      if (!calib.estimate_time_offset) Jc.col(6).setZero();
      add_patch_rows(s, J, expo, eq, &Jc);
    } else {
      add_patch_rows(s, J, expo, eq);
    }
    c.in_last_build = true;
    c.mean_sq_error = sq / kPatchArea;
    *sum_sq += sq;
    *pixels += kPatchArea;
    ++used;
  }
  rms_scratch_.clear();
  for (const Candidate& c : cands_)
    if (c.in_last_build) rms_scratch_.push_back(std::sqrt(c.mean_sq_error));
  if (!rms_scratch_.empty()) {
    const auto mid = rms_scratch_.begin() + static_cast<std::ptrdiff_t>(rms_scratch_.size() / 2);
    std::nth_element(rms_scratch_.begin(), mid, rms_scratch_.end());
    huber_k_ = std::clamp(config_.huber_scale * *mid, 1.0, config_.huber_threshold);
  }
  return used;
}

int PhotometricUpdate::mark_outliers() {
  int n = 0;
  for (Candidate& c : cands_)
    if (c.in_last_build && c.mean_sq_error > config_.outlier_threshold) {
      c.outlier = true;
      ++n;
    }
  return n;
}

VisualUpdateStats PhotometricUpdate::update(const ImagePyramid& pyr, const PinholeCamera& camera,
                                            VisualMap& map, Belief& belief, const cv::Mat& depth,
                                            const RowMotion& motion, bool estimate_calibration) {
  motion_ = motion;
  calibration_active_ = estimate_calibration;
  VisualUpdateStats st;
  st.map_points = static_cast<int>(map.size());
  if (pyr.empty()) return st;  // kNoImage
  if (map.empty()) {
    st.outcome = VisualOutcome::kEmptyMap;
    return st;
  }
  select_visible(pyr, camera, map, belief.x, depth, &st);
  warped_at_ = belief.x;
  st.outcome = VisualOutcome::kTooFewPoints;
  if (st.visible < config_.min_points) return st;

  huber_k_ = config_.huber_threshold;
  const int levels = std::min(config_.pyramid_levels, pyr.levels());
  st.levels = levels;
  NavState x = belief.x;
  NormalEquations eq;
  double sum_sq = 0;
  int pixels = 0, used = 0;
  for (int level = levels - 1; level >= 0; --level) {
    const double lscale = double(1 << (2 * level));  // coarse levels need only the basin
    int steps = 0, step_limit = config_.max_iterations;
    bool converged = false, rechecked = false;
    while (true) {
      used = build(pyr, camera, map, x, level, &eq, &sum_sq, &pixels);
      if (used < config_.min_points) break;
      if (converged || steps >= step_limit) {
        if (mark_outliers() == 0) break;
        if (!rechecked) {  // step again without them
          rechecked = true;
          converged = false;
          step_limit = steps + 2;
          continue;
        }
        used = build(pyr, camera, map, x, level, &eq, &sum_sq, &pixels);
        break;
      }
      const IeskfStep step = ieskf_iterate(belief, x, eq);
      if (!step.ok) {
        st.outcome = VisualOutcome::kSolveFailed;
        return st;
      }
      const double d_expo = std::abs(step.x.inv_exposure - x.inv_exposure);
      x = step.x;
      ++steps;
      ++st.iterations;
      converged = step.step_rot < config_.converge_rot_rad * lscale &&
                  step.step_pos < config_.converge_pos_m * lscale &&
                  d_expo < config_.converge_expo * lscale;
    }
  }
  for (const Candidate& c : cands_)
    st.outliers += c.outlier ? 1 : 0;
  st.used = used;
  st.final_rms_error = pixels > 0 ? std::sqrt(sum_sq / pixels) : 0.0;
  if (used < config_.min_points) return st;  // kTooFewPoints

  StateVec d = x.boxminus(belief.x);
  const PoseNis pose_nis(belief.P);
  st.correction_nis = pose_nis(d);
  if (config_.max_correction_nis > 0 && st.correction_nis > config_.max_correction_nis) {
    st.information_scale =
        limit_disagreement(belief, pose_nis, config_.max_correction_nis, &x, &eq);
    d = x.boxminus(belief.x);
    st.correction_nis = pose_nis(d);
  }
  st.correction_pos_m = d.segment<3>(kPos).norm();
  st.correction_rot_rad = d.segment<3>(kRot).norm();
  if (!(st.correction_pos_m <= config_.max_correction_m) ||
      !(st.correction_rot_rad <= config_.max_correction_deg * M_PI / 180.0)) {
    st.outcome = VisualOutcome::kCorrectionTooLarge;
    return st;
  }
  belief.P = ieskf_posterior(belief, eq);
  belief.x = x;
  st.outcome = VisualOutcome::kApplied;
  st.applied = true;

  // Bookkeeping on the map points tested in this frame.
  const std::int64_t frame = map.frame_index();
  auto& pts = map.mutable_points();
  for (const Candidate& c : cands_) {
    VisualMapPoint& p = pts[static_cast<std::size_t>(c.point)];
    p.last_update_frame = frame;
    p.last_update_inlier = !c.outlier && c.in_last_build;
    p.last_update_error = static_cast<float>(c.mean_sq_error);
    if (p.last_update_inlier) {
      p.last_seen_frame = frame;
      ++p.num_inlier_frames;
      p.consecutive_outliers = 0;
    } else if (c.outlier) {
      ++p.consecutive_outliers;
    }
  }
  return st;
}

}  // namespace rmgs::frontend
