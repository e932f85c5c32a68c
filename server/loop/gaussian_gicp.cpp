#include "loop/gaussian_gicp.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "loop/point_index.hpp"

namespace rmgs::loop {
namespace {

using Clock = std::chrono::steady_clock;

[[noreturn]] void fail(const std::string& message) {
  throw std::invalid_argument(message);
}

void require(bool ok, const char* field, const char* rule) {
  if (!ok) fail(std::string(field) + " must be " + rule);
}

// Sums over the inliers at one T; H and b only when asked (LM trial steps need the cost only).
struct Linearization {
  core::Mat6 H = core::Mat6::Zero();
  core::Vec6 b = core::Vec6::Zero();
  double cost = 0;
  double sq_distance = 0;  // Σ |r|², m²
  std::size_t inliers = 0;

  void add(const Linearization& o) {
    H += o.H;
    b += o.b;
    cost += o.cost;
    sq_distance += o.sq_distance;
    inliers += o.inliers;
  }
};

// Grain of the parallel loops: large enough that a task's 6x6 sums outweigh its overhead.
constexpr std::size_t kGrain = 512;

// corr[i]: the target element nearest to T μ_i^src within max_correspondence_m, or -1.
void find_correspondences(const RegistrationCloud& source, const detail::PointIndex& index,
                          const core::SE3& T, double max_correspondence_m, std::vector<int>& corr) {
  corr.resize(source.size());
  const double max_sq = max_correspondence_m * max_correspondence_m;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, source.size(), kGrain), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      corr[i] = index.nearest(T * source.means[i], max_sq, nullptr);
  });
}

// The weights Ω = (Σ_tar + R Σ_src Rᵀ)⁻¹ are computed at T and stored in `omegas`
// (with_jacobians), or taken from `omegas` as stored by the last linearization (a trial
// step's cost): within one iteration the cost minimized is then exactly the one whose
// gradient is b, as in Segal et al. and PCL, so a damped step always descends.
Linearization linearize(const RegistrationCloud& source, const RegistrationCloud& target,
                        const std::vector<int>& corr, const core::SE3& T, double huber_delta,
                        bool with_jacobians, std::vector<core::Mat3>& omegas) {
  if (with_jacobians) omegas.resize(source.size());
  const core::Mat3 R = T.rotation().matrix();
  const core::Vec3 t = T.translation();
  const double huber_sq = huber_delta * huber_delta;
  const auto body = [&](const tbb::blocked_range<std::size_t>& range, Linearization acc) {
    Eigen::Matrix<double, 3, 6> J;
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      if (corr[i] < 0) continue;
      const auto n = static_cast<std::size_t>(corr[i]);
      const core::Vec3& mu = source.means[i];
      const core::Vec3 r = target.means[n] - (R * mu + t);
      if (with_jacobians)
        omegas[i] = (target.covariances[n] + R * source.covariances[i] * R.transpose()).inverse();
      const core::Mat3& omega = omegas[i];
      const double m2 = r.dot(omega * r);
      // Huber: quadratic inside δ, linear outside; IRLS weight w = ρ'(m²).
      double w = 1.0, cost = m2;
      if (huber_delta > 0 && m2 > huber_sq) {
        const double m = std::sqrt(m2);
        w = huber_delta / m;
        cost = 2.0 * huber_delta * m - huber_sq;
      }
      acc.cost += cost;
      acc.sq_distance += r.squaredNorm();
      ++acc.inliers;
      if (!with_jacobians) continue;
      // r(T·Exp(ξ)) ≈ r − [R, −R·hat(μ)] ξ  (right perturbation, ξ = [ρ; φ]).
      J.leftCols<3>() = -R;
      J.rightCols<3>() = R * core::hat(mu);
      const Eigen::Matrix<double, 3, 6> omega_J = w * omega * J;
      acc.H.noalias() += J.transpose() * omega_J;
      acc.b.noalias() += omega_J.transpose() * r;
    }
    return acc;
  };
  // Deterministic: the same split and join order on every run, so results are repeatable.
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, source.size(), kGrain), Linearization{}, body,
      [](Linearization a, const Linearization& b) {
        a.add(b);
        return a;
      });
}

void fill_statistics(const Linearization& lin, std::size_t source_size, GicpResult& out) {
  out.cost = lin.cost;
  out.inliers = lin.inliers;
  out.inlier_ratio = static_cast<double>(lin.inliers) / static_cast<double>(source_size);
  const double n = lin.inliers > 0 ? static_cast<double>(lin.inliers) : 1.0;
  out.mean_mahalanobis_sq = lin.inliers > 0 ? lin.cost / n : 0.0;
  out.rmse_m = lin.inliers > 0 ? std::sqrt(lin.sq_distance / n) : 0.0;
  out.information = lin.H;
}

void check_inputs(const RegistrationCloud& source, const core::SE3& T, const GicpConfig& c,
                  const char* what) {
  c.validate();
  source.check_valid((std::string(what) + ": source").c_str());
  if (!T.matrix().allFinite()) fail(std::string(what) + ": the initial guess is not finite");
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

void GicpConfig::validate() const {
  const auto pos = [](double x) { return std::isfinite(x) && x > 0; };
  require(pos(max_correspondence_m), "GicpConfig.max_correspondence_m", "finite and > 0");
  require(max_iterations >= 1, "GicpConfig.max_iterations", ">= 1");
  require(pos(rotation_eps_rad), "GicpConfig.rotation_eps_rad", "finite and > 0");
  require(pos(translation_eps_m), "GicpConfig.translation_eps_m", "finite and > 0");
  require(std::isfinite(initial_lambda) && initial_lambda >= 0, "GicpConfig.initial_lambda",
          "finite and >= 0");
  require(max_lm_tries >= 1, "GicpConfig.max_lm_tries", ">= 1");
  require(std::isfinite(huber_delta) && huber_delta >= 0, "GicpConfig.huber_delta",
          "finite and >= 0 (0: off)");
  require(min_inliers >= 3, "GicpConfig.min_inliers", ">= 3");
}

void AcceptanceConfig::validate() const {
  require(std::isfinite(min_inlier_ratio) && min_inlier_ratio >= 0 && min_inlier_ratio <= 1,
          "AcceptanceConfig.min_inlier_ratio", "in [0, 1]");
  require(std::isfinite(max_rmse_m) && max_rmse_m > 0, "AcceptanceConfig.max_rmse_m",
          "finite and > 0");
}

bool is_accepted(const GicpResult& result, const AcceptanceConfig& acceptance) {
  acceptance.validate();
  return result.converged && result.inlier_ratio >= acceptance.min_inlier_ratio &&
         result.rmse_m <= acceptance.max_rmse_m;
}

struct GicpTarget::Impl {
  explicit Impl(RegistrationCloud c) : cloud(std::move(c)), index(cloud.means) {}
  RegistrationCloud cloud;
  detail::PointIndex index;
};

GicpTarget::GicpTarget(RegistrationCloud cloud) {
  cloud.check_valid("GicpTarget: target");
  impl_ = std::make_unique<Impl>(std::move(cloud));
}
GicpTarget::~GicpTarget() = default;
GicpTarget::GicpTarget(GicpTarget&&) noexcept = default;
GicpTarget& GicpTarget::operator=(GicpTarget&&) noexcept = default;
const RegistrationCloud& GicpTarget::cloud() const {
  return impl_->cloud;
}
const detail::PointIndex& GicpTarget::index() const {
  return impl_->index;
}

GicpResult register_gaussian_gicp(const RegistrationCloud& source, const GicpTarget& target,
                                  const core::SE3& initial_T_target_source,
                                  const GicpConfig& config) {
  const auto t0 = Clock::now();
  check_inputs(source, initial_T_target_source, config, "register_gaussian_gicp");
  const RegistrationCloud& tgt = target.cloud();

  GicpResult out;
  core::SE3 T = initial_T_target_source;
  double lambda = config.initial_lambda;
  std::vector<int> corr;
  std::vector<core::Mat3> omegas;
  const auto small = [&](const core::Vec6& xi) {
    return xi.tail<3>().norm() < config.rotation_eps_rad &&
           xi.head<3>().norm() < config.translation_eps_m;
  };
  for (int iter = 0; iter < config.max_iterations; ++iter) {
    out.iterations = iter + 1;
    find_correspondences(source, target.index(), T, config.max_correspondence_m, corr);
    const Linearization lin = linearize(source, tgt, corr, T, config.huber_delta, true, omegas);
    if (lin.inliers < config.min_inliers) break;  // under-determined: not converged

    // A step is evidence of convergence only while the damping is negligible against H;
    // a heavily damped step is small because of λ, not because T is at the minimum.
    const double h_scale = lin.H.diagonal().maxCoeff();
    bool accepted = false, accepted_small = false, first_small = false;
    core::Vec6 xi = core::Vec6::Zero();
    for (int attempt = 0; attempt < config.max_lm_tries; ++attempt) {
      const core::Mat6 A = lin.H + lambda * core::Mat6::Identity();
      xi = A.ldlt().solve(-lin.b);
      if (!xi.allFinite()) {
        lambda = std::max(lambda * 10.0, 1e-9);
        continue;
      }
      const bool undamped = lambda <= 1e-3 * h_scale;
      if (attempt == 0) first_small = undamped && small(xi);
      const core::SE3 candidate = T.boxplus(xi);
      const double cost =
          linearize(source, tgt, corr, candidate, config.huber_delta, false, omegas).cost;
      if (cost <= lin.cost) {
        T = candidate;
        lambda /= 10.0;
        accepted = true;
        accepted_small = undamped && small(xi);
        break;
      }
      lambda = std::max(lambda * 10.0, 1e-9);
    }
    // A step too small to matter, taken or not (at the minimum, rounding can make the
    // cost of a tiny step compare higher): converged. No descent at all otherwise: stop.
    if (accepted_small || first_small) {
      out.converged = true;
      break;
    }
    if (!accepted) break;
  }

  find_correspondences(source, target.index(), T, config.max_correspondence_m, corr);
  fill_statistics(linearize(source, tgt, corr, T, config.huber_delta, true, omegas), source.size(),
                  out);
  out.T_target_source = T;
  out.seconds = seconds_since(t0);
  return out;
}

GicpResult register_gaussian_gicp(const RegistrationCloud& source, const RegistrationCloud& target,
                                  const core::SE3& initial_T_target_source,
                                  const GicpConfig& config) {
  const auto t0 = Clock::now();
  check_inputs(source, initial_T_target_source, config, "register_gaussian_gicp");
  const GicpTarget indexed(target);
  GicpResult out = register_gaussian_gicp(source, indexed, initial_T_target_source, config);
  out.seconds = seconds_since(t0);
  return out;
}

GicpResult evaluate_alignment(const RegistrationCloud& source, const GicpTarget& target,
                              const core::SE3& T_target_source, const GicpConfig& config) {
  const auto t0 = Clock::now();
  check_inputs(source, T_target_source, config, "evaluate_alignment");
  std::vector<int> corr;
  find_correspondences(source, target.index(), T_target_source, config.max_correspondence_m, corr);
  GicpResult out;
  std::vector<core::Mat3> omegas;
  fill_statistics(
      linearize(source, target.cloud(), corr, T_target_source, config.huber_delta, true, omegas),
      source.size(), out);
  out.T_target_source = T_target_source;
  out.seconds = seconds_since(t0);
  return out;
}

}  // namespace rmgs::loop
