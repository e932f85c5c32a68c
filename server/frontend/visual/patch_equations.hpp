// The normal equations of one map point's patch, reduced before they reach the IESKF. Every
// pixel k of a patch has the row h_k = [a_kx, a_ky]·J on the pose plus a_ke on the exposure,
// where J (2×6) is the point's pixel Jacobian ∂u/∂[δθ, δp] and a_k = τ∇I_k, I_k. Since J is
// shared, the patch's contribution Σ w_k h_kᵀh_k, Σ w_k h_kᵀr_k only depends on the 3×3
// Σ w_k a_kᵀa_k and the 3-vector Σ w_k a_kᵀr_k; add_patch_rows() turns them into at most
// three equivalent rows (an LDLT square root), so a point costs 3 NormalEquations::add calls
// instead of 64.
#pragma once

#include "frontend/ieskf_update.hpp"
#include "frontend/visual/pinhole_camera.hpp"

namespace rmgs::frontend {

struct PatchSystem {
  double m00 = 0, m01 = 0, m02 = 0, m11 = 0, m12 = 0, m22 = 0;  // Σ w aᵀa (upper)
  double b0 = 0, b1 = 0, b2 = 0;                                // Σ w aᵀr
  double wrr = 0;                                               // Σ w r²
  int pixels = 0;

  // One pixel row: a = (ax, ay, ae), residual r, weight w.
  void add(double ax, double ay, double ae, double r, double w) {
    const double wx = w * ax, wy = w * ay, we = w * ae;
    m00 += wx * ax, m01 += wx * ay, m02 += wx * ae;
    m11 += wy * ay, m12 += wy * ae, m22 += we * ae;
    b0 += wx * r, b1 += wy * r, b2 += we * r;
    wrr += w * r * r;
    ++pixels;
  }
};

// Adds to eq rows whose Σ hᵀh and Σ hᵀr equal those of add()ing each pixel's row
// ([a_x, a_y]·J, r, w, a_e) (to rounding), and corrects eq->rows and eq->weighted_sq so that
// they also count the pixels (rows += pixels, weighted_sq += Σ w r²). Directions with no
// information (e.g. a flat patch) give no row. With with_exposure false the exposure column
// is ignored. With J_calib (the pixel's calibration Jacobian, PinholeCamera::
// calibration_jacobian, already scaled like J) the rows also act on the camera calibration.
// Returns the number of rows added.
int add_patch_rows(const PatchSystem& s, const Mat26& J, bool with_exposure, NormalEquations* eq,
                   const Mat27* J_calib = nullptr);

}  // namespace rmgs::frontend
