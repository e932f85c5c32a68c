// What a real camera adds to a sharp global-shutter frame (issue 19). All zero (the default)
// is the ideal camera: the images are exactly those of a model without this struct.
#pragma once

namespace rmgs::sim {

struct CameraEffects {
  // Rolling shutter: row r of an image of H rows is exposed at stamp + r · readout / H. The
  // whole frame's readout time, ms (a 1280×1024 sensor at ~30 µs a line: ~30 ms). 0: global.
  double rolling_shutter_readout_ms = 0;
  // Motion blur: each row integrates the scene over this exposure time, ms, centred on its
  // exposure instant. 0: an instantaneous exposure.
  double exposure_time_ms = 0;
  // Auto-exposure: the gain follows the scene's brightness in steps of this many dB (a real
  // controller's quantized gain). 0: the preset's smooth exposure drift only.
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

}  // namespace rmgs::sim
