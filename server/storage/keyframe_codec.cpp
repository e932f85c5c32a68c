#include "storage/keyframe_codec.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "core/error.hpp"

namespace rmgs::storage {
namespace {

// RGB <-> BGR by hand rather than cv::cvtColor: OpenCV's thread pool is not fork-safe, and a
// checkpoint may run in a forked process.
void swap_red_blue(const std::uint8_t* in, std::uint8_t* out, std::size_t pixels) {
  for (std::size_t i = 0; i < pixels; ++i) {
    out[3 * i] = in[3 * i + 2];
    out[3 * i + 1] = in[3 * i + 1];
    out[3 * i + 2] = in[3 * i];
  }
}

}  // namespace

const char* image_codec_name(ImageCodec c) {
  return c == ImageCodec::kJpeg ? "jpeg" : "png";
}

ImageCodec parse_image_codec(const std::string& name) {
  if (name == "jpeg") return ImageCodec::kJpeg;
  if (name == "png") return ImageCodec::kPng;
  throw core::InputError("unknown image format '" + name + "' (expected jpeg or png)");
}

std::vector<std::uint8_t> encode_rgb_image(const std::vector<std::uint8_t>& rgb, int width,
                                           int height, ImageCodec codec, int jpeg_quality) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != 3 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    throw std::invalid_argument("image of " + std::to_string(rgb.size()) + " bytes is not " +
                                std::to_string(width) + " x " + std::to_string(height) + " RGB8");
  if (jpeg_quality < 1 || jpeg_quality > 100)
    throw std::invalid_argument("JPEG quality " + std::to_string(jpeg_quality) +
                                " outside [1, 100]");
  cv::Mat bgr(height, width, CV_8UC3);
  swap_red_blue(rgb.data(), bgr.data, rgb.size() / 3);
  std::vector<int> params;
  if (codec == ImageCodec::kJpeg)
    params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  else
    params = {cv::IMWRITE_PNG_COMPRESSION, 3};
  std::vector<std::uint8_t> out;
  if (!cv::imencode(codec == ImageCodec::kJpeg ? ".jpg" : ".png", bgr, out, params))
    throw std::runtime_error(std::string("OpenCV cannot encode a ") + image_codec_name(codec) +
                             " image");
  return out;
}

std::vector<std::uint8_t> decode_rgb_image(const std::vector<std::uint8_t>& data, int width,
                                           int height, ImageCodec codec) {
  // Check the signature first: imdecode would accept any format it knows.
  const bool is_jpeg = data.size() >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF;
  const bool is_png =
      data.size() >= 8 && data[0] == 0x89 && data[1] == 'P' && data[2] == 'N' && data[3] == 'G';
  if ((codec == ImageCodec::kJpeg && !is_jpeg) || (codec == ImageCodec::kPng && !is_png))
    throw core::InputError(std::string("image data are not ") + image_codec_name(codec));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(data, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw core::InputError(std::string("damaged ") + image_codec_name(codec) +
                           " image: " + e.what());
  }
  if (bgr.empty())
    throw core::InputError(std::string("damaged ") + image_codec_name(codec) + " image");
  if (bgr.cols != width || bgr.rows != height)
    throw core::InputError("image is " + std::to_string(bgr.cols) + " x " +
                           std::to_string(bgr.rows) + ", expected " + std::to_string(width) +
                           " x " + std::to_string(height));
  if (bgr.type() != CV_8UC3 || !bgr.isContinuous())
    throw core::InputError("image decodes to an unexpected pixel format");
  std::vector<std::uint8_t> rgb(3 * static_cast<std::size_t>(width) * height);
  swap_red_blue(bgr.data, rgb.data(), rgb.size() / 3);
  return rgb;
}

std::vector<std::uint8_t> encode_depth(const std::vector<float>& depth, int zstd_level) {
  return compress_floats(depth.data(), depth.size(), zstd_level);
}

std::vector<float> decode_depth(const std::vector<std::uint8_t>& data, std::size_t pixels) {
  std::vector<float> d = decompress_floats(data.data(), data.size(), pixels);
  for (std::size_t i = 0; i < d.size(); ++i)
    if (!std::isfinite(d[i]) || d[i] < 0.f)
      throw core::InputError("depth value " + std::to_string(i) + " is negative or non-finite");
  return d;
}

}  // namespace rmgs::storage
