#include "frontend/lio/lio_update.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "frontend/ieskf_update.hpp"

namespace rmgs::frontend {

LioUpdateConfig parse_lio_update_config(const core::ConfigNode& s) {
  LioUpdateConfig c;
  c.max_iterations = s.get_in_range<int>("max_iterations", c.max_iterations, 1, 50);
  c.converge_rot_deg = s.get_in_range<double>("converge_rot_deg", c.converge_rot_deg, 0.0, 10.0);
  c.converge_pos_m = s.get_in_range<double>("converge_pos_m", c.converge_pos_m, 0.0, 1.0);
  c.downsample_m = s.get_in_range<double>("downsample_m", c.downsample_m, 0.0, 10.0);
  c.weight_eps = s.get_in_range<double>("weight_eps", c.weight_eps, 1e-9, 1.0);
  c.robust_sigma = s.get_in_range<double>("robust_sigma", c.robust_sigma, 0.0, 100.0);
  c.wide_gate_prior_std_m =
      s.get_in_range<double>("wide_gate_prior_std_m", c.wide_gate_prior_std_m, 0.0, 100.0);
  c.wide_gate_step_m = s.get_in_range<double>("wide_gate_step_m", c.wide_gate_step_m, 0.0, 100.0);
  c.wide_gate_step_deg =
      s.get_in_range<double>("wide_gate_step_deg", c.wide_gate_step_deg, 0.0, 180.0);
  c.min_matched_ratio = s.get_in_range<double>("min_matched_ratio", c.min_matched_ratio, 0.0, 1.0);
  c.max_rms_sigma = s.get_in_range<double>("max_rms_sigma", c.max_rms_sigma, 0.1, 1e6);
  c.max_correction_m = s.get_in_range<double>("max_correction_m", c.max_correction_m, 0.0, 1e4);
  c.max_correction_deg =
      s.get_in_range<double>("max_correction_deg", c.max_correction_deg, 0.0, 180.0);
  c.max_correction_sigma =
      s.get_in_range<double>("max_correction_sigma", c.max_correction_sigma, 0.0, 1e4);
  if (auto n = s.optional_child("noise")) c.noise = parse_lidar_noise(*n);
  c.estimate_extrinsic_rotation =
      s.get_or<bool>("estimate_extrinsic_rotation", c.estimate_extrinsic_rotation);
  c.estimate_extrinsic_translation =
      s.get_or<bool>("estimate_extrinsic_translation", c.estimate_extrinsic_translation);
  c.extrinsic_prior_rotation_deg = s.get_in_range<double>(
      "extrinsic_prior_rotation_deg", c.extrinsic_prior_rotation_deg, 1e-4, 30.0);
  c.extrinsic_prior_translation_m = s.get_in_range<double>(
      "extrinsic_prior_translation_m", c.extrinsic_prior_translation_m, 1e-5, 1.0);
  s.check_no_unknown_keys();
  return c;
}

void set_lidar_extrinsic_prior(const LioUpdateConfig& c, Belief* belief) {
  belief->x.lidar_rot_correction = core::SO3();
  belief->x.lidar_pos_correction.setZero();
  const double rot = c.extrinsic_prior_rotation_deg * M_PI / 180.0;
  const double pos = c.extrinsic_prior_translation_m;
  Eigen::Matrix<double, 6, 1> var;
  var.head<3>().setConstant(c.estimate_extrinsic_rotation ? rot * rot : kFixedCalibrationVariance);
  var.tail<3>().setConstant(c.estimate_extrinsic_translation ? pos * pos
                                                             : kFixedCalibrationVariance);
  set_prior_block<6>(kLidRot, core::Mat6(var.asDiagonal()), &belief->P);
}

namespace {

// One point's contribution at an iterate.
struct Row {
  PoseRow h, h_ext;  // on the pose; on the extrinsic correction (when estimated)
  double r = 0, w = 0, residual = 0;
  bool valid = false, downweighted = false;
};

}  // namespace

LioScan prepare_lio_scan(const std::vector<core::Vec3>& pts, const core::SE3& T_imu_lidar,
                         const LioUpdateConfig& c, const std::vector<float>* intensity) {
  LioScan out;
  const auto keep = [&](std::size_t i) {
    out.points_imu.push_back(pts[i]);
    if (intensity) out.intensity.push_back((*intensity)[i]);
  };
  if (c.downsample_m <= 0) {
    for (std::size_t i = 0; i < pts.size(); ++i)
      keep(i);
  } else {
    // Sort by cube, keep the point nearest each cube's centre (ties: the earlier point), in
    // cube order: deterministic and allocation-light (no hash table per scan).
    const double inv = 1.0 / c.downsample_m;
    struct Entry {
      std::uint64_t cube;
      float d2;
      std::uint32_t index;
    };
    std::vector<Entry> e;
    e.reserve(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const core::Vec3 s = pts[i] * inv;
      const core::Vec3 f(std::floor(s.x()), std::floor(s.y()), std::floor(s.z()));
      // 21 bits per axis around the origin: ±104 km at 0.1 m, far beyond any LiDAR range.
      const auto bits = [](double v) {
        return std::uint64_t(std::int64_t(v) + (1 << 20)) & 0x1FFFFF;
      };
      const std::uint64_t cube = bits(f.x()) << 42 | bits(f.y()) << 21 | bits(f.z());
      const float d2 = float((s - f - core::Vec3::Constant(0.5)).squaredNorm());
      e.push_back({cube, d2, std::uint32_t(i)});
    }
    std::sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) {
      return a.cube != b.cube ? a.cube < b.cube : (a.d2 != b.d2 ? a.d2 < b.d2 : a.index < b.index);
    });
    for (std::size_t k = 0; k < e.size(); ++k)
      if (k == 0 || e[k].cube != e[k - 1].cube) keep(e[k].index);
  }
  out.cov_imu.resize(out.points_imu.size());
  for (std::size_t i = 0; i < out.points_imu.size(); ++i)
    out.cov_imu[i] = imu_point_covariance(out.points_imu[i], T_imu_lidar, c.noise);
  return out;
}

LioUpdateStats lio_update(const LioScan& scan, const VoxelMap& map, const LioUpdateConfig& c,
                          Belief& belief) {
  LioUpdateStats st;
  st.points = scan.points_imu.size();
  if (st.points == 0) {
    st.reason = "no points";
    return st;
  }
  const Belief prior = belief;
  NavState x = prior.x;
  std::vector<Row> rows(st.points);
  NormalEquations eq;
  const double rot_tol = c.converge_rot_deg * M_PI / 180.0;
  bool wide = true;
  const bool uncertain_prior =
      std::sqrt(prior.P.block<3, 3>(kPos, kPos).trace()) > c.wide_gate_prior_std_m;
  const bool with_extrinsic = c.estimate_extrinsic_rotation || c.estimate_extrinsic_translation;
  for (int it = 0; it < c.max_iterations; ++it) {
    st.iterations = it + 1;
    const core::Mat3 R = x.R_world_imu.matrix();
    const core::Mat3 dR = x.lidar_rot_correction.matrix();
    const core::Vec3& dt = x.lidar_pos_correction;
    const core::Mat6 P_pose = prior.P.topLeftCorner<6, 6>();
    // Matching is independent per point; rows are summed serially below so the result is
    // the same whatever the thread count.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, st.points, 256), [&](const auto& rg) {
      for (std::size_t i = rg.begin(); i != rg.end(); ++i) {
        Row& row = rows[i];
        row.valid = false;
        const core::Vec3& p_nominal = scan.points_imu[i];
        const core::Vec3 p_i = dR * p_nominal + dt;  // the extrinsic correction applied
        const core::Vec3 p_w = R * p_i + x.p_world_imu;
        const core::Mat3 cov_meas_w = R * scan.cov_imu[i] * R.transpose();
        // While the iterate still moves by more than the wide-gate step (and always first),
        // association gates with the prior's pose uncertainty (the iterate may be off by
        // it); near the solution with the measurement noise alone: with the wide gate
        // VoxelMap's probability can prefer a wrong plane whose normal happens to be along
        // a direction of small point covariance.
        const core::Mat3 cov_w =
            wide ? world_point_covariance(p_i, scan.cov_imu[i], x.R_world_imu, P_pose) : cov_meas_w;
        PlaneMatch m;
        if (!map.match(p_w, cov_w, &m)) continue;
        // Weight from the measurement and the plane only: the pose uncertainty is the prior.
        const double var = c.weight_eps + m.sigma_plane + m.normal.dot(cov_meas_w * m.normal);
        row.h = m.normal.transpose() * world_point_pose_jacobian(p_i, x.R_world_imu);
        if (with_extrinsic) {
          // p_i = ΔR Exp(δφl) p + Δt + δtl: ∂p_w/∂δφl = −R ΔR [p]×, ∂p_w/∂δtl = R.
          const Eigen::RowVector3d nR = m.normal.transpose() * R;
          row.h_ext.head<3>() = c.estimate_extrinsic_rotation
                                    ? Eigen::RowVector3d(-nR * dR * core::hat(p_nominal))
                                    : Eigen::RowVector3d::Zero();
          row.h_ext.tail<3>() = c.estimate_extrinsic_translation ? nR : Eigen::RowVector3d::Zero();
        }
        row.residual = m.residual;
        row.r = -m.residual;  // z − h(x) with z = 0 on the plane
        row.w = 1.0 / var;
        // Huber: beyond robust_sigma the row's cost grows linearly, its pull stays bounded.
        const double e = std::abs(m.residual) / std::sqrt(var);
        row.downweighted = c.robust_sigma > 0 && e > c.robust_sigma;
        if (row.downweighted) row.w *= c.robust_sigma / e;
        row.valid = true;
      }
    });
    eq.clear();
    double sum_r2 = 0;
    st.downweighted = 0;
    for (const Row& row : rows)
      if (row.valid) {
        if (with_extrinsic)
          eq.add_with_extrinsic(row.h, row.h_ext, row.r, row.w);
        else
          eq.add(row.h, row.r, row.w);
        sum_r2 += row.residual * row.residual;
        st.downweighted += row.downweighted;
      }
    st.matched = eq.rows;
    st.rms_residual_m = eq.rows ? std::sqrt(sum_r2 / double(eq.rows)) : 0;
    st.rms_sigma = eq.rows ? std::sqrt(eq.weighted_sq / double(eq.rows)) : 0;
    if (eq.rows < 6) break;
    const IeskfStep step = ieskf_iterate(prior, x, eq);
    if (!step.ok) {
      st.reason = "information matrix not positive definite";
      return st;
    }
    x = step.x;
    wide = uncertain_prior && (step.step_pos > c.wide_gate_step_m ||
                               step.step_rot > c.wide_gate_step_deg * M_PI / 180);
    if (step.step_rot < rot_tol && step.step_pos < c.converge_pos_m) {
      st.converged = true;
      break;
    }
  }
  if (double(st.matched) < c.min_matched_ratio * double(st.points) || st.matched < 6) {
    st.reason = "too few points matched a plane";
    return st;
  }
  if (st.rms_sigma > c.max_rms_sigma) {
    st.reason = "residuals too large for their covariance";
    return st;
  }
  const StateVec d = x.boxminus(prior.x);
  st.correction_m = d.segment<3>(kPos).norm();
  st.correction_deg = d.segment<3>(kRot).norm() * 180 / M_PI;
  const double sigma_pos = std::sqrt(prior.P.block<3, 3>(kPos, kPos).trace());
  const double sigma_rot_deg = std::sqrt(prior.P.block<3, 3>(kRot, kRot).trace()) * 180 / M_PI;
  if (st.correction_m > std::max(c.max_correction_m, c.max_correction_sigma * sigma_pos) ||
      st.correction_deg > std::max(c.max_correction_deg, c.max_correction_sigma * sigma_rot_deg)) {
    st.reason = "correction far beyond the prior's uncertainty";
    st.diverged = true;
    return st;
  }
  belief.x = x;
  belief.P = ieskf_posterior(prior, eq);
  st.accepted = true;
  return st;
}

std::vector<VoxelPoint> world_voxel_points(const LioScan& scan, const Belief& belief) {
  std::vector<VoxelPoint> out(scan.points_imu.size());
  const core::Mat3 R = belief.x.R_world_imu.matrix();
  const core::Mat6 P_pose = belief.P.topLeftCorner<6, 6>();
  const core::SE3 correction = belief.x.lidar_correction();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, out.size(), 512), [&](const auto& rg) {
    for (std::size_t i = rg.begin(); i != rg.end(); ++i) {
      const core::Vec3 p_i = correction * scan.points_imu[i];
      out[i].p = R * p_i + belief.x.p_world_imu;
      out[i].cov = world_point_covariance(p_i, scan.cov_imu[i], belief.x.R_world_imu, P_pose);
    }
  });
  return out;
}

}  // namespace rmgs::frontend
