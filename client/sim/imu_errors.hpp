// What a real MEMS IMU adds to white noise and bias random walk (issue 19). All zero (the
// default) is the ideal IMU model: the samples are exactly those without this struct.
#pragma once

namespace rmgs::sim {

struct ImuErrors {
  // Per-axis scale factor errors: each axis's factor is 1 + s, s drawn (seeded) with
  // |s| ≈ this fraction (0.003 = 0.3 %), accelerometer and gyro separately.
  double accel_scale_error = 0;
  double gyro_scale_error = 0;
  // Axis misalignment: the sensing axes are off orthogonal by about this angle, deg (a
  // seeded small-angle matrix per sensor).
  double axis_misalignment_deg = 0;
  // Bias turn-on offsets: a constant added at power-on, drawn with about these magnitudes
  // (deg/s, m/s²), on top of the preset's initial biases and the random walk.
  double turn_on_gyro_bias_dps = 0;
  double turn_on_accel_bias_mps2 = 0;
  // Vibration added to the specific force and the rates: band-limited (centre frequency
  // and width, Hz: a walking cadence ~2 Hz, an engine band ~30 Hz), RMS amplitudes.
  double vibration_accel_rms_mps2 = 0;
  double vibration_gyro_rms_dps = 0;
  double vibration_frequency_hz = 0;
  double vibration_bandwidth_hz = 0;
};

}  // namespace rmgs::sim
