// Configuration of the feed-forward model runner (PAPER.md Sec. III-B, model branch): which
// ONNX file, which tensors carry the two loopframe images and each attribute map, how the
// images are normalized and which activation turns each raw output into its attribute.
//
// YAML layout of the section (every key optional; the values shown are the defaults):
//   model: ""                 # path to the .onnx file (relative: to the working directory);
//                             # empty = no model, the cascade runs PCA + heuristic ("w/o FFM")
//   opencv_fusion: false      # OpenCV's layer fusion; off because OpenCV 4.6 fuses a Conv
//                             # followed by a comparison with a constant into an addition
//   input:
//     current: current        # tensor name of the current loopframe image
//     previous: previous      # tensor name of the previous loopframe image
//     width: 0                # network input size; 0 and 0 = the image's own size
//     height: 0               #   (for fully convolutional models)
//     channel_order: rgb      # rgb | bgr: the order of the 3 input channels (NCHW)
//     scale: 0.00392156862745098  # x = (pixel * scale - mean[c]) / std[c]; 1/255 -> [0, 1]
//     mean: [0, 0, 0]         # per network input channel (after channel_order)
//     std: [1, 1, 1]
//   outputs:                  # each: tensor name, first channel in it, activation
//     scale_ratio: {tensor: scale_ratio, first_channel: 0, activation: exp}  # 3 channels
//     quaternion: {tensor: quaternion, first_channel: 0, activation: normalize}  # 4: w x y z
//     opacity: {tensor: opacity, first_channel: 0, activation: sigmoid}    # 1
//     sh_dc: {tensor: sh_dc, first_channel: 0, activation: none}           # 3
//     sh_rest: {tensor: "", first_channel: 0, activation: none, degree: 0} # 3((d+1)^2-1),
//                             # channel-major as the PLY f_rest_*; empty tensor = none
//     validity: {tensor: "", first_channel: 0, activation: none, threshold: 0.5}  # 1;
//                             # valid where the activated value > threshold; empty = all
// Activations: none | exp | sigmoid | softplus | normalize (divide the attribute's channels
// by their Euclidean norm). Tensors are [1, C, h, w]; h, w may differ from the input size.
#pragma once

#include <array>
#include <string>

#include "core/config_node.hpp"

namespace rmgs::mapping {

enum class FfmActivation { kNone, kExp, kSigmoid, kSoftplus, kNormalize };

// One attribute inside one output tensor: channels [first_channel, first_channel + n).
struct FfmOutput {
  std::string tensor;  // empty: the model does not predict it (only sh_rest and validity)
  int first_channel = 0;
  FfmActivation activation = FfmActivation::kNone;
};

struct FfmConfig {
  std::string model_path;  // empty: no model configured
  bool opencv_fusion = false;

  std::string current_input = "current";
  std::string previous_input = "previous";
  int input_width = 0, input_height = 0;  // 0, 0: feed the image at its own size
  bool bgr = false;                       // channel_order: bgr
  double input_scale = 1.0 / 255.0;
  std::array<double, 3> mean{0.0, 0.0, 0.0};
  std::array<double, 3> stddev{1.0, 1.0, 1.0};  // key: std

  FfmOutput scale_ratio{"scale_ratio", 0, FfmActivation::kExp};
  FfmOutput quaternion{"quaternion", 0, FfmActivation::kNormalize};
  FfmOutput opacity{"opacity", 0, FfmActivation::kSigmoid};
  FfmOutput sh_dc{"sh_dc", 0, FfmActivation::kNone};
  FfmOutput sh_rest{"", 0, FfmActivation::kNone};
  int sh_rest_degree = 0;  // 0..3; must be > 0 when sh_rest.tensor is set
  FfmOutput validity{"", 0, FfmActivation::kNone};
  double validity_threshold = 0.5;

  // Higher SH values per pixel: 3 ((degree + 1)^2 - 1); 0 without sh_rest.
  int sh_rest_count() const {
    return sh_rest.tensor.empty() ? 0 : 3 * ((sh_rest_degree + 1) * (sh_rest_degree + 1) - 1);
  }
};

// Reads the section described above; throws core::ConfigError naming the key and the file
// for an unknown key, an out-of-range value or an inconsistent combination (one of width /
// height zero, sh_rest without degree, a zero std).
FfmConfig parse_ffm_config(const core::ConfigNode& section);

const char* to_string(FfmActivation a);

}  // namespace rmgs::mapping
