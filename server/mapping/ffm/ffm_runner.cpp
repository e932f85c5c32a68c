#include "mapping/ffm/ffm_runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace rmgs::mapping {

struct FfmRunner::Impl {
  cv::dnn::Net net;
  std::mutex mutex;  // cv::dnn::Net::forward mutates the net
};

namespace {

std::string where(const FfmConfig& c) {
  return "feed-forward model '" + c.model_path + "'";
}

// Resizes `image` to the network size and lays it out as a [1, 3, h, w] float blob in the
// network's channel order, normalized as configured.
cv::Mat to_blob(const FfmConfig& c, const Rgb8View& image) {
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data));
  cv::Mat sized = rgb;
  if (c.input_width > 0 && (c.input_width != image.width || c.input_height != image.height)) {
    // Area averaging when shrinking avoids aliasing; bilinear when enlarging.
    const bool shrink = c.input_width < image.width && c.input_height < image.height;
    cv::resize(rgb, sized, cv::Size(c.input_width, c.input_height), 0, 0,
               shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  const int h = sized.rows, w = sized.cols;
  const int shape[4] = {1, 3, h, w};
  cv::Mat blob(4, shape, CV_32F);
  float* out = blob.ptr<float>();
  for (int ch = 0; ch < 3; ++ch) {
    const int src = c.bgr ? 2 - ch : ch;
    const float scale = float(c.input_scale / c.stddev[ch]);
    const float offset = float(-c.mean[ch] / c.stddev[ch]);
    float* plane = out + std::size_t(ch) * h * w;
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* row = sized.ptr<std::uint8_t>(y);
      for (int x = 0; x < w; ++x)
        plane[std::size_t(y) * w + x] = row[3 * x + src] * scale + offset;
    }
  }
  return blob;
}

float activate(FfmActivation a, float x) {
  switch (a) {
    case FfmActivation::kExp:
      return std::exp(x);
    case FfmActivation::kSigmoid:
      return 1.0f / (1.0f + std::exp(-x));
    case FfmActivation::kSoftplus:
      // log(1 + e^x) overflows for large x, where it equals x to float precision.
      return x > 20.0f ? x : std::log1p(std::exp(x));
    case FfmActivation::kNone:
    case FfmActivation::kNormalize:
      break;
  }
  return x;
}

// The `n` channels of attribute `key` from `tensor`, activated at the network resolution,
// resized to width x height and interleaved into `dst` (n values per pixel).
void extract(const FfmConfig& c, const char* key, const FfmOutput& o, int n, const cv::Mat& tensor,
             int width, int height, std::vector<float>& dst) {
  const auto fail = [&](const std::string& what) {
    throw core::ConfigError(where(c) + ": output '" + o.tensor + "' (outputs." + key +
                            ".tensor): " + what);
  };
  if (tensor.dims != 4 || tensor.size[0] != 1 || tensor.type() != CV_32F)
    fail("expected a float tensor [1, C, h, w]");
  if (tensor.size[1] < o.first_channel + n)
    fail("has " + std::to_string(tensor.size[1]) + " channels, the attribute needs channels " +
         std::to_string(o.first_channel) + ".." + std::to_string(o.first_channel + n - 1));
  const int h = tensor.size[2], w = tensor.size[3];
  const cv::Mat t = tensor.isContinuous() ? tensor : tensor.clone();
  std::vector<cv::Mat> planes(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const float* src = t.ptr<float>() + std::size_t(o.first_channel + k) * h * w;
    planes[k].create(h, w, CV_32F);
    float* p = planes[k].ptr<float>();
    for (std::size_t i = 0; i < std::size_t(h) * w; ++i)
      p[i] = activate(o.activation, src[i]);
  }
  if (o.activation == FfmActivation::kNormalize) {
    for (std::size_t i = 0; i < std::size_t(h) * w; ++i) {
      float sq = 0.0f;
      for (int k = 0; k < n; ++k)
        sq += planes[k].ptr<float>()[i] * planes[k].ptr<float>()[i];
      // A zero vector stays zero; for the quaternion that marks the pixel invalid later.
      const float inv = sq > 0.0f ? 1.0f / std::sqrt(sq) : 0.0f;
      for (int k = 0; k < n; ++k)
        planes[k].ptr<float>()[i] *= inv;
    }
  }
  dst.assign(std::size_t(width) * height * n, 0.0f);
  for (int k = 0; k < n; ++k) {
    cv::Mat sized = planes[k];
    if (w != width || h != height)
      cv::resize(planes[k], sized, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
    const float* s = sized.ptr<float>();
    for (std::size_t i = 0; i < std::size_t(width) * height; ++i)
      dst[i * n + k] = s[i];
  }
}

bool all_finite(const float* v, int n) {
  for (int k = 0; k < n; ++k)
    if (!std::isfinite(v[k])) return false;
  return true;
}

void check_image(const char* which, const Rgb8View& im) {
  if (im.data == nullptr || im.width <= 0 || im.height <= 0 || im.channels != 3)
    throw std::invalid_argument(std::string("FfmRunner::predict: the ") + which +
                                " image must be a non-empty RGB8 image (3 channels)");
}

}  // namespace

FfmRunner::FfmRunner(FfmConfig config) : config_(std::move(config)), impl_(new Impl) {
  const FfmConfig& c = config_;
  if (c.model_path.empty())
    throw core::ConfigError("FfmRunner: no model path (key 'model') is configured");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(c.model_path, ec))
    throw core::ConfigError(where(c) + " (key 'model'): no such file");
  try {
    impl_->net = cv::dnn::readNetFromONNX(c.model_path);
  } catch (const cv::Exception& e) {
    throw core::InputError(where(c) + ": OpenCV cannot load it as ONNX: " + e.what());
  }
  if (impl_->net.empty()) throw core::InputError(where(c) + ": OpenCV loaded an empty network");
  impl_->net.enableFusion(c.opencv_fusion);
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);

  const std::pair<const char*, const FfmOutput*> outputs[] = {
      {"scale_ratio", &c.scale_ratio}, {"quaternion", &c.quaternion},
      {"opacity", &c.opacity},         {"sh_dc", &c.sh_dc},
      {"sh_rest", &c.sh_rest},         {"validity", &c.validity}};
  for (const auto& [key, o] : outputs) {
    if (o->tensor.empty()) continue;
    // The ONNX importer names each layer after its node's first output tensor.
    if (impl_->net.getLayerId(o->tensor) < 0)
      throw core::ConfigError(where(c) + ": has no output tensor '" + o->tensor + "' (outputs." +
                              key + ".tensor)");
  }
  if (c.input_width > 0) {
    const std::vector<std::uint8_t> blank(std::size_t(c.input_width) * c.input_height * 3, 0);
    const Rgb8View view(blank.data(), c.input_width, c.input_height, 3);
    predict(view, view);
  }
}

FfmRunner::~FfmRunner() = default;

FfmPrediction FfmRunner::predict(const Rgb8View& current, const Rgb8View& previous) const {
  const FfmConfig& c = config_;
  check_image("current", current);
  check_image("previous", previous);
  if (current.width != previous.width || current.height != previous.height)
    throw std::invalid_argument(
        "FfmRunner::predict: the current and previous images differ in size");
  const cv::Mat cur = to_blob(c, current), prev = to_blob(c, previous);

  // Each tensor once, even when several attributes share it.
  std::vector<cv::String> names;
  const FfmOutput* used[] = {&c.scale_ratio, &c.quaternion, &c.opacity,
                             &c.sh_dc,       &c.sh_rest,    &c.validity};
  for (const FfmOutput* o : used)
    if (!o->tensor.empty() && std::find(names.begin(), names.end(), o->tensor) == names.end())
      names.push_back(o->tensor);
  std::vector<cv::Mat> outs;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    const auto set = [&](const cv::Mat& blob, const std::string& name, const char* key) {
      try {
        impl_->net.setInput(blob, name);
      } catch (const cv::Exception& e) {
        throw core::ConfigError(where(c) + ": has no input tensor '" + name + "' (input." + key +
                                "): " + e.what());
      }
    };
    set(cur, c.current_input, "current");
    set(prev, c.previous_input, "previous");
    try {
      impl_->net.forward(outs, names);
    } catch (const cv::Exception& e) {
      throw core::InputError(where(c) + ": inference failed: " + e.what());
    }
    // The outputs share the net's buffers, which the next forward overwrites.
    for (cv::Mat& m : outs)
      m = m.clone();
  }
  const auto tensor = [&](const FfmOutput& o) -> const cv::Mat& {
    return outs[std::size_t(std::find(names.begin(), names.end(), o.tensor) - names.begin())];
  };

  FfmPrediction p;
  p.width = current.width;
  p.height = current.height;
  p.sh_rest_count = c.sh_rest_count();
  const int w = p.width, h = p.height;
  extract(c, "scale_ratio", c.scale_ratio, 3, tensor(c.scale_ratio), w, h, p.scale_ratio);
  extract(c, "quaternion", c.quaternion, 4, tensor(c.quaternion), w, h, p.quat_wxyz);
  extract(c, "opacity", c.opacity, 1, tensor(c.opacity), w, h, p.opacity);
  extract(c, "sh_dc", c.sh_dc, 3, tensor(c.sh_dc), w, h, p.sh_dc);
  if (p.sh_rest_count > 0)
    extract(c, "sh_rest", c.sh_rest, p.sh_rest_count, tensor(c.sh_rest), w, h, p.sh_rest);
  std::vector<float> validity;
  if (!c.validity.tensor.empty())
    extract(c, "validity", c.validity, 1, tensor(c.validity), w, h, validity);

  p.valid.assign(p.pixels(), 0);
  for (std::size_t i = 0; i < p.pixels(); ++i) {
    float* q = &p.quat_wxyz[4 * i];
    const float* s = &p.scale_ratio[3 * i];
    const float qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    bool ok = validity.empty() || validity[i] > c.validity_threshold;
    ok = ok && all_finite(s, 3) && s[0] > 0 && s[1] > 0 && s[2] > 0;
    ok = ok && all_finite(q, 4) && qn > 1e-12f && std::isfinite(p.opacity[i]);
    ok = ok && all_finite(&p.sh_dc[3 * i], 3);
    ok = ok && all_finite(p.sh_rest.data() + std::size_t(p.sh_rest_count) * i, p.sh_rest_count);
    // Resizing blends unit vectors into shorter ones; the prediction promises unit norm.
    if (qn > 1e-12f)
      for (int k = 0; k < 4; ++k)
        q[k] /= qn;
    p.valid[i] = ok ? 1 : 0;
  }
  return p;
}

std::unique_ptr<FfmRunner> make_ffm_runner(const FfmConfig& config) {
  if (config.model_path.empty()) {
    static std::once_flag logged;
    std::call_once(logged, [] {
      spdlog::info(
          "no feed-forward model configured: cascaded initialization runs PCA + heuristic "
          "(the paper's w/o FFM variant)");
    });
    return nullptr;
  }
  return std::make_unique<FfmRunner>(config);
}

}  // namespace rmgs::mapping
