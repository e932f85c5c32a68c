// What a real camera adds to a sharp global-shutter frame (issue 19). All zero (the default)
// is the ideal camera: the images are exactly those of a model without this struct.
// CameraModel (camera_model.hpp) applies them in this order: rolling-shutter row times and
// motion-blur sub-exposures (poses), sky gain (in the renderer), then on the linear
// radiance vignetting and the auto-exposure gain, then the tone curve and JPEG.
#pragma once

#include <opencv2/core.hpp>

#include "sensors/sensor_config.hpp"

namespace rmgs::sim {

struct CameraEffects {
  // Rolling shutter: row r of an image of H rows is exposed at stamp + r · readout / H. The
  // whole frame's readout time, ms (a 1280×1024 sensor at ~30 µs a line: ~30 ms). 0: global.
  double rolling_shutter_readout_ms = 0;
  // Motion blur: each row integrates the scene over this exposure time, ms, centred on its
  // exposure instant. 0: an instantaneous exposure.
  double exposure_time_ms = 0;
  // Auto-exposure: the gain follows the scene's brightness in steps of this many dB (a real
  // controller's quantized gain), on top of the preset's smooth exposure drift (which then
  // plays the scene's illumination change). 0: the smooth drift only.
  double auto_exposure_step_db = 0;
  // Vignetting: brightness at the image corners relative to the centre is 1 − this, with a
  // cos⁴-like falloff in between. 0: none.
  double vignetting_corner_falloff = 0;
  // JPEG quality as deployed (cv::imencode, an integer 1-100). 0: the preset's quality.
  double jpeg_quality = 0;
  // Over-exposed sky: the sky's radiance times this factor before clipping. 1 (or 0): as
  // the preset renders it.
  double sky_gain = 0;
};

// True when any effect differs from the ideal camera.
bool any_camera_effect(const CameraEffects& e);
// Throws core::InputError naming the option when an effect is out of range: negative or
// not finite, readout or exposure beyond the frame period (s), corner falloff >= 1, a JPEG
// quality outside [0, 100] or not an integer, a gain step above 20 dB.
void validate_camera_effects(const CameraEffects& e, double frame_period_s);

// Motion blur's sub-exposures: enough that consecutive ones are at most a pixel apart for
// an image motion of `motion_px` pixels over the exposure, in [1, kMaxSubExposures] (each
// costs one render: the bound keeps generation time at most ~8× the sharp camera's).
inline constexpr int kMaxSubExposures = 8;
int motion_blur_sub_exposures(double motion_px);

// Vignetting's factor per pixel (CV_32FC1): 1 − falloff · (1 − cos⁴θ) / (1 − cos⁴θc), θ the
// angle of the pixel's ray from the optical axis (radius from (cx, cy) over √(fx fy)), θc
// that of the image corner farthest from (cx, cy): 1 at the principal point, 1 − falloff
// at the farthest corner.
cv::Mat vignetting_factors(const sensors::CameraIntrinsics& K, double corner_falloff);

// An auto-exposure controller with quantized gain: each frame it meters the mean linear
// luminance (before its gain) and steps the gain by at most one step of `step_db` dB toward
// the gain that would restore the first frame's luminance, moving only when that target is
// over 0.75 step away (hysteresis: no flicker at a step boundary). The gain is always a
// whole number of steps (0 dB on the first frame).
class AutoExposure {
 public:
  explicit AutoExposure(double step_db) : step_db_(step_db) {}
  // Meters one frame (mean luminance > 0, linear) and returns its gain, dB.
  double update(double mean_luminance);
  double gain_db() const { return steps_ * step_db_; }

 private:
  double step_db_;
  double reference_ = 0;  // the first frame's metered luminance
  int steps_ = 0;
};

// Mean luminance (Rec. 709 weights) of linear radiance (CV_32FC3, R first), each channel
// clipped to [0, 1] as the sensor would: what the auto-exposure meters.
double metered_luminance(const cv::Mat& linear);

}  // namespace rmgs::sim
