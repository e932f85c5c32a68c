#include "eval/lpips.hpp"

#include <cmath>
#include <filesystem>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <stdexcept>

#include "core/error.hpp"

namespace rmgs::eval {

struct LpipsModel::Impl {
  cv::dnn::Net net;
  std::mutex mutex;  // cv::dnn::Net::forward mutates the net
};

namespace {

cv::Mat to_blob(const RgbImage& im) {
  const int shape[] = {1, 3, im.height, im.width};
  cv::Mat blob(4, shape, CV_32F);
  float* out = blob.ptr<float>();
  const std::size_t n = im.pixels();
  for (std::size_t p = 0; p < n; ++p)
    for (int c = 0; c < 3; ++c)
      out[std::size_t(c) * n + p] = 2.f * im.rgb[3 * p + c] - 1.f;
  return blob;
}

}  // namespace

LpipsModel::LpipsModel(LpipsConfig config) : config_(std::move(config)), impl_(new Impl) {
  const std::string& path = config_.model_path;
  if (path.empty()) throw core::ConfigError("LPIPS: no model path given");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw core::ConfigError("LPIPS model '" + path + "': no such file");
  try {
    impl_->net = cv::dnn::readNetFromONNX(path);
  } catch (const cv::Exception& e) {
    throw core::InputError("LPIPS model '" + path +
                           "': OpenCV cannot load it as ONNX: " + e.what());
  }
  if (impl_->net.empty()) throw core::InputError("LPIPS model '" + path + "': empty network");
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  if (!config_.output.empty() && impl_->net.getLayerId(config_.output) < 0)
    throw core::InputError("LPIPS model '" + path + "': has no output tensor '" + config_.output +
                           "'");
}

LpipsModel::~LpipsModel() = default;

double LpipsModel::distance(const RgbImage& a, const RgbImage& b) const {
  if (a.width != b.width || a.height != b.height || a.rgb.size() != 3 * a.pixels() ||
      b.rgb.size() != 3 * b.pixels() || a.pixels() == 0)
    throw std::invalid_argument("LPIPS: the two images must be non-empty and of one size");
  const std::string where = "LPIPS model '" + config_.model_path + "'";
  cv::Mat out;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    try {
      impl_->net.setInput(to_blob(a), config_.input_a);
      impl_->net.setInput(to_blob(b), config_.input_b);
      out = config_.output.empty() ? impl_->net.forward() : impl_->net.forward(config_.output);
    } catch (const cv::Exception& e) {
      throw core::InputError(where + ": inputs '" + config_.input_a + "', '" + config_.input_b +
                             "' rejected: " + e.what());
    }
  }
  if (out.empty() || out.type() != CV_32F) throw core::InputError(where + ": no float output");
  const cv::Mat flat = out.isContinuous() ? out : out.clone();
  const float* v = flat.ptr<float>();
  double sum = 0;
  for (std::size_t i = 0; i < flat.total(); ++i)
    sum += v[i];
  const double d = sum / double(flat.total());
  if (!std::isfinite(d)) throw core::InputError(where + ": the output is not finite");
  return d;
}

}  // namespace rmgs::eval
