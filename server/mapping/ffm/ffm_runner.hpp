// The feed-forward model runner (PAPER.md Sec. III-B, model branch; DESIGN.md §3
// mapping/ffm): an ONNX model run with OpenCV DNN on the current and previous loopframe
// images, giving per-pixel Gaussian attribute maps at the image's resolution.
#pragma once

#include <cstdint>
#include <memory>

#include "mapping/ffm/ffm_config.hpp"
#include "mapping/ffm/ffm_prediction.hpp"
#include "render/image_view.hpp"

namespace rmgs::mapping {

using Rgb8View = render::ImageViewT<std::uint8_t>;  // channels == 3, R G B

class FfmRunner {
 public:
  // Loads config.model_path. Throws core::ConfigError when the path is empty or the file
  // does not exist, core::InputError (naming the file) when OpenCV cannot read it as ONNX,
  // and core::ConfigError naming the file and the tensor when a declared output tensor is
  // not in the graph. With a fixed input size (input.width/height) it also runs the model
  // once on blank images, so a wrong input name or a too-small output is reported here.
  explicit FfmRunner(FfmConfig config);
  ~FfmRunner();
  FfmRunner(const FfmRunner&) = delete;
  FfmRunner& operator=(const FfmRunner&) = delete;

  // Runs the model on the two images (same size, 3 channels RGB). The maps are resized
  // bilinearly from the output tensors' size to the image's; activations are applied at
  // the network resolution, the quaternion is renormalized after resizing. A pixel is
  // valid where the validity map (if any) exceeds the threshold and every value is finite,
  // the scales are > 0 and the quaternion is not zero. Throws std::invalid_argument for
  // bad images, core::ConfigError naming the file and tensor when an input name is wrong
  // or an output has too few channels or is not [1, C, h, w]. Serialized internally: safe
  // to call from several threads (OpenCV's Net is not).
  FfmPrediction predict(const Rgb8View& current, const Rgb8View& previous) const;

  const FfmConfig& config() const { return config_; }

 private:
  struct Impl;
  FfmConfig config_;
  std::unique_ptr<Impl> impl_;
};

// Null when config.model_path is empty, after logging once per process that the cascade
// runs PCA + heuristic (the paper's "w/o FFM" variant); otherwise FfmRunner(config).
std::unique_ptr<FfmRunner> make_ffm_runner(const FfmConfig& config);

}  // namespace rmgs::mapping
