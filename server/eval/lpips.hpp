// LPIPS (Zhang et al. 2018) through an ONNX export of the metric, run with OpenCV DNN. RMGS
// ships no weights (nothing can be downloaded here): the user exports LPIPS (e.g. the
// reference `lpips.LPIPS(net='alex')` with torch.onnx.export of forward(in0, in1)) and
// passes the file. The runner feeds both images as float [1, 3, H, W] in [-1, 1] (LPIPS's
// own normalization of RGB in [0, 1]: 2x - 1) under the configured input names and reads
// the distance as the mean of the output tensor (the reference returns [1, 1, 1, 1]).
#pragma once

#include <memory>
#include <string>

#include "eval/image_metrics.hpp"

namespace rmgs::eval {

struct LpipsConfig {
  std::string model_path;
  std::string input_a = "in0";  // the reference implementation's forward(in0, in1)
  std::string input_b = "in1";
  std::string output;  // empty: the network's (last) unconnected output
};

class LpipsModel {
 public:
  // Throws core::ConfigError when the path is empty or missing, core::InputError (naming
  // the file) when OpenCV cannot read it as ONNX or the output name is not in the graph.
  explicit LpipsModel(LpipsConfig config);
  ~LpipsModel();
  LpipsModel(const LpipsModel&) = delete;
  LpipsModel& operator=(const LpipsModel&) = delete;

  // The distance between two images of the same size (std::invalid_argument otherwise);
  // core::InputError naming the file when the network rejects the inputs (wrong names,
  // sizes it cannot take) or its output is empty or not finite. Serialized internally.
  double distance(const RgbImage& a, const RgbImage& b) const;

  const LpipsConfig& config() const { return config_; }

 private:
  struct Impl;
  LpipsConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rmgs::eval
