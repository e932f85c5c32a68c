// The feed-forward model runner on a tiny ONNX graph that make_test_ffm.py writes at test
// time (see that script for what each output computes), plus its config parsing, error
// messages and the bilinear sampler.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "ffm_test_model.hpp"
#include "mapping/ffm/ffm_runner.hpp"

namespace rmgs::mapping {
namespace {


constexpr int kNet = test::kTestModelSize;
using test::scratch_dir;
using test::test_model;

FfmConfig parse(const std::string& yaml) {
  return parse_ffm_config(core::ConfigNode::from_string(yaml, "<test>"));
}

// The generated model's tensor names at the fixed 8x8 network size. `input_extra` is
// appended inside the input mapping; `outputs` replaces the named output entries (YAML
// keeps the first of duplicate keys, so they cannot simply be appended).
FfmConfig model_config(const std::string& input_extra = "",
                       const std::map<std::string, std::string>& outputs = {}) {
  std::map<std::string, std::string> out = {
      {"scale_ratio", "{tensor: scale}"},
      {"quaternion", "{tensor: quat}"},
      {"opacity", "{tensor: opacity}"},
      {"sh_dc", "{tensor: sh}"},
      {"sh_rest", "{tensor: extra, first_channel: 1, degree: 1}"},
      {"validity", "{tensor: valid, threshold: 0.5}"}};
  for (const auto& [key, value] : outputs)
    out[key] = value;
  std::string yaml = "model: " + test_model() +
                     "\ninput: {current: current, previous: previous, width: 8, height: 8" +
                     input_extra + "}\noutputs:\n";
  for (const auto& [key, value] : out)
    yaml += "  " + key + ": " + value + "\n";
  return parse(yaml);
}

struct Image {
  int w, h;
  std::vector<std::uint8_t> px;
  Image(int w_, int h_, std::uint8_t r, std::uint8_t g, std::uint8_t b)
      : w(w_), h(h_), px(std::size_t(w_) * h_ * 3) {
    for (int i = 0; i < w * h; ++i)
      set(i % w, i / w, r, g, b);
  }
  void set(int u, int v, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    std::uint8_t* p = &px[(std::size_t(v) * w + u) * 3];
    p[0] = r, p[1] = g, p[2] = b;
  }
  Rgb8View view() const { return Rgb8View(px.data(), w, h, 3); }
};

float sigmoid(float x) {
  return 1.0f / (1.0f + std::exp(-x));
}

TEST(FfmConfig, DefaultsAreTheDocumentedOnes) {
  const FfmConfig c = parse("{}");
  EXPECT_EQ(c.model_path, "");
  EXPECT_FALSE(c.opencv_fusion);
  EXPECT_EQ(c.current_input, "current");
  EXPECT_EQ(c.previous_input, "previous");
  EXPECT_EQ(c.input_width, 0);
  EXPECT_FALSE(c.bgr);
  EXPECT_DOUBLE_EQ(c.input_scale, 1.0 / 255.0);
  EXPECT_EQ(c.scale_ratio.tensor, "scale_ratio");
  EXPECT_EQ(c.scale_ratio.activation, FfmActivation::kExp);
  EXPECT_EQ(c.quaternion.activation, FfmActivation::kNormalize);
  EXPECT_EQ(c.opacity.activation, FfmActivation::kSigmoid);
  EXPECT_EQ(c.sh_dc.activation, FfmActivation::kNone);
  EXPECT_EQ(c.sh_rest.tensor, "");
  EXPECT_EQ(c.sh_rest_count(), 0);
  EXPECT_EQ(c.validity.tensor, "");
  EXPECT_DOUBLE_EQ(c.validity_threshold, 0.5);
}

TEST(FfmConfig, ReadsEveryKey) {
  const FfmConfig c = parse(
      "model: m.onnx\nopencv_fusion: true\n"
      "input: {current: a, previous: b, width: 64, height: 32, channel_order: bgr, scale: 2,"
      " mean: [1, 2, 3], std: [4, 5, 6]}\n"
      "outputs:\n"
      "  scale_ratio: {tensor: s, first_channel: 2, activation: softplus}\n"
      "  sh_rest: {tensor: r, degree: 3}\n"
      "  validity: {tensor: v, activation: sigmoid, threshold: 0.25}\n");
  EXPECT_EQ(c.model_path, "m.onnx");
  EXPECT_TRUE(c.opencv_fusion);
  EXPECT_EQ(c.previous_input, "b");
  EXPECT_EQ(c.input_width, 64);
  EXPECT_EQ(c.input_height, 32);
  EXPECT_TRUE(c.bgr);
  EXPECT_EQ(c.mean[2], 3.0);
  EXPECT_EQ(c.stddev[1], 5.0);
  EXPECT_EQ(c.scale_ratio.first_channel, 2);
  EXPECT_EQ(c.scale_ratio.activation, FfmActivation::kSoftplus);
  EXPECT_EQ(c.sh_rest_count(), 45);
  EXPECT_EQ(c.validity.activation, FfmActivation::kSigmoid);
  EXPECT_DOUBLE_EQ(c.validity_threshold, 0.25);
}

TEST(FfmConfig, RejectsBadValuesNamingTheKey) {
  const auto message = [](const std::string& yaml) {
    try {
      parse(yaml);
    } catch (const core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("modle: x").find("modle"), std::string::npos);
  EXPECT_NE(message("input: {width: 8}").find("height"), std::string::npos);
  EXPECT_NE(message("input: {std: [1, 0, 1]}").find("std"), std::string::npos);
  EXPECT_NE(message("input: {channel_order: rbg}").find("channel_order"), std::string::npos);
  EXPECT_NE(message("outputs: {opacity: {activation: relu}}").find("activation"),
            std::string::npos);
  EXPECT_NE(message("outputs: {sh_rest: {tensor: r}}").find("degree"), std::string::npos);
  EXPECT_NE(message("outputs: {sh_dc: {tensor: ''}}").find("sh_dc"), std::string::npos);
  EXPECT_NE(message("outputs: {validity: {tensr: v}}").find("tensr"), std::string::npos);
}

TEST(FfmRunner, NoModelGivesNullRunnerAndSaysSoOnce) {
  std::ostringstream log;
  const auto previous = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>(
      "test", std::make_shared<spdlog::sinks::ostream_sink_mt>(log)));
  const auto a = make_ffm_runner(FfmConfig{});
  const auto b = make_ffm_runner(FfmConfig{});
  spdlog::set_default_logger(previous);
  EXPECT_EQ(a, nullptr);
  EXPECT_EQ(b, nullptr);
  const std::string text = log.str();
  const std::string said = "no feed-forward model configured: cascaded initialization runs PCA";
  ASSERT_NE(text.find(said), std::string::npos) << text;
  EXPECT_EQ(text.find(said, text.find(said) + 1), std::string::npos) << "logged twice: " << text;
}

TEST(FfmRunner, MissingFileIsAConfigErrorNamingIt) {
  FfmConfig c;
  c.model_path = (scratch_dir() / "absent.onnx").string();
  try {
    FfmRunner r(c);
    FAIL() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(c.model_path), std::string::npos) << e.what();
  }
}

TEST(FfmRunner, CorruptFileIsAnInputErrorNamingIt) {
  FfmConfig c;
  c.model_path = (scratch_dir() / "corrupt.onnx").string();
  std::ofstream(c.model_path) << "this is not a protobuf \x01\x02\xff";
  try {
    make_ffm_runner(c);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(c.model_path), std::string::npos) << e.what();
  }
}

TEST(FfmRunner, UndeclaredOutputOrInputIsAConfigErrorNamingTheTensor) {
  REQUIRE_TEST_MODEL();
  const auto message = [](const FfmConfig& c) {
    try {
      FfmRunner r(c);
    } catch (const core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string out = message(model_config("", {{"opacity", "{tensor: alpha}"}}));
  EXPECT_NE(out.find("'alpha'"), std::string::npos) << out;
  EXPECT_NE(out.find(test_model()), std::string::npos) << out;
  // The dry run at load (fixed input size) catches a wrong input name.
  const std::string in = message(parse("model: " + test_model() +
                                       "\ninput: {current: image, width: 8, height: 8}\n"
                                       "outputs: {scale_ratio: {tensor: scale}, quaternion: "
                                       "{tensor: quat}, opacity: {tensor: opacity}, sh_dc: "
                                       "{tensor: sh}}\n"));
  EXPECT_NE(in.find("'image'"), std::string::npos) << in;
  // "extra" has 10 channels: 2..10 do not fit.
  const std::string channels =
      message(model_config("", {{"sh_rest", "{tensor: extra, first_channel: 2, degree: 1}"}}));
  EXPECT_NE(channels.find("'extra'"), std::string::npos) << channels;
  EXPECT_NE(channels.find("10 channels"), std::string::npos) << channels;
}

// Network size = image size: every value is known per pixel.
TEST(FfmRunner, MapsAtTheNetworkSizeFollowTheImages) {
  REQUIRE_TEST_MODEL();
  const auto runner = make_ffm_runner(model_config());
  ASSERT_NE(runner, nullptr);
  Image cur(kNet, kNet, 0, 0, 0), prev(kNet, kNet, 255, 0, 0);
  for (int v = 0; v < kNet; ++v)
    for (int u = 0; u < kNet; ++u)
      cur.set(u, v, u < 3 ? 255 : 0, std::uint8_t(20 * u), std::uint8_t(30 * v));
  const FfmPrediction p = runner->predict(cur.view(), prev.view());
  ASSERT_EQ(p.width, kNet);
  ASSERT_EQ(p.height, kNet);
  ASSERT_EQ(p.sh_rest_count, 9);
  const std::size_t n = p.pixels();
  ASSERT_EQ(p.scale_ratio.size(), 3 * n);
  ASSERT_EQ(p.quat_wxyz.size(), 4 * n);
  ASSERT_EQ(p.opacity.size(), n);
  ASSERT_EQ(p.sh_dc.size(), 3 * n);
  ASSERT_EQ(p.sh_rest.size(), 9 * n);
  ASSERT_EQ(p.valid.size(), n);
  const float h = std::sqrt(0.5f);
  for (int v = 0; v < kNet; ++v) {
    for (int u = 0; u < kNet; ++u) {
      const std::size_t i = std::size_t(v) * kNet + u;
      SCOPED_TRACE("pixel " + std::to_string(u) + "," + std::to_string(v));
      EXPECT_NEAR(p.scale_ratio[3 * i + 0], 1.0f, 1e-5f);  // exp(log 1, log 2, log 4)
      EXPECT_NEAR(p.scale_ratio[3 * i + 1], 2.0f, 1e-5f);
      EXPECT_NEAR(p.scale_ratio[3 * i + 2], 4.0f, 1e-5f);
      EXPECT_NEAR(p.quat_wxyz[4 * i + 0], h, 1e-6f);  // (2, 0, 2, 0) normalized
      EXPECT_NEAR(p.quat_wxyz[4 * i + 1], 0.0f, 1e-6f);
      EXPECT_NEAR(p.quat_wxyz[4 * i + 2], h, 1e-6f);
      EXPECT_NEAR(p.quat_wxyz[4 * i + 3], 0.0f, 1e-6f);
      EXPECT_NEAR(p.opacity[i], sigmoid(1.0f), 1e-6f);  // red of the previous image
      EXPECT_NEAR(p.sh_dc[3 * i + 0], (u < 3 ? 1.0f : 0.0f) - 0.5f, 1e-6f);
      EXPECT_NEAR(p.sh_dc[3 * i + 1], 20 * u / 255.0f - 0.5f, 1e-6f);
      EXPECT_NEAR(p.sh_dc[3 * i + 2], 30 * v / 255.0f - 0.5f, 1e-6f);
      for (int k = 0; k < 9; ++k)
        EXPECT_NEAR(p.sh_rest[9 * i + k], 0.1f * (k + 1), 1e-6f);
      EXPECT_EQ(p.valid[i], u < 3 ? 1 : 0);  // red > 0.5
    }
  }
}

// A 16x12 image: down to 8x8 (area) and back (bilinear). The red half x < 8 becomes network
// columns 0..3; back at 16 wide, x = 7 reads 0.75 of column 3 and x = 8 only 0.25.
TEST(FfmRunner, MapsAreResizedBackToTheImage) {
  REQUIRE_TEST_MODEL();
  const auto runner = make_ffm_runner(model_config());
  Image cur(16, 12, 0, 100, 200), prev(16, 12, 0, 0, 0);
  for (int v = 0; v < 12; ++v)
    for (int u = 0; u < 8; ++u)
      cur.set(u, v, 255, 100, 200);
  const FfmPrediction p = runner->predict(cur.view(), prev.view());
  ASSERT_EQ(p.width, 16);
  ASSERT_EQ(p.height, 12);
  ASSERT_EQ(p.sh_dc.size(), 3u * 16 * 12);
  for (int v = 0; v < 12; ++v) {
    for (int u = 0; u < 16; ++u) {
      const std::size_t i = std::size_t(v) * 16 + u;
      EXPECT_EQ(p.valid[i], u < 8 ? 1 : 0) << u << "," << v;
      EXPECT_NEAR(p.opacity[i], 0.5f, 1e-6f);
      EXPECT_NEAR(p.sh_dc[3 * i + 1], 100 / 255.0f - 0.5f, 1e-5f);
      EXPECT_NEAR(p.sh_dc[3 * i + 2], 200 / 255.0f - 0.5f, 1e-5f);
    }
  }
  // Well inside the red half: red at full strength; the sampler agrees with the maps.
  EXPECT_NEAR(p.sh_dc[3 * (5 * 16 + 2)], 0.5f, 1e-5f);
  const auto s = p.sample(2.5, 5.25);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->sh_dc.x(), 0.5f, 1e-5f);
  EXPECT_NEAR(s->scale_ratio.y(), 2.0f, 1e-5f);
  EXPECT_NEAR(s->opacity, 0.5f, 1e-6f);
  EXPECT_EQ(s->sh_rest.size(), 9u);
  // Between the last valid column and the first invalid one.
  EXPECT_FALSE(p.sample(7.5, 5.0).has_value());
}

// bgr: network channel 0 is blue; mean/std move the input before the model sees it.
TEST(FfmRunner, ChannelOrderAndNormalizationReachTheModel) {
  REQUIRE_TEST_MODEL();
  const auto runner =
      make_ffm_runner(model_config(", channel_order: bgr, mean: [0.5, 0, 0], std: [0.25, 1, 1]"));
  Image cur(kNet, kNet, 255, 0, 0), prev(kNet, kNet, 0, 0, 255);
  for (int v = 0; v < kNet; ++v)
    cur.set(5, v, 0, 0, 255);  // one blue column
  const FfmPrediction p = runner->predict(cur.view(), prev.view());
  for (int v = 0; v < kNet; ++v) {
    for (int u = 0; u < kNet; ++u) {
      const std::size_t i = std::size_t(v) * kNet + u;
      EXPECT_EQ(p.valid[i], u == 5 ? 1 : 0) << u << "," << v;
      // Channel 0: (blue/255 - 0.5) / 0.25 = +-2, minus the model's 0.5.
      EXPECT_NEAR(p.sh_dc[3 * i], u == 5 ? 1.5f : -2.5f, 1e-5f);
      EXPECT_NEAR(p.opacity[i], sigmoid(2.0f), 1e-6f);  // previous blue = 255
    }
  }
}

TEST(FfmRunner, ActivationsAreConfigurable) {
  REQUIRE_TEST_MODEL();
  const auto runner = make_ffm_runner(
      model_config("", {{"scale_ratio", "{tensor: scale, activation: softplus}"},
                        {"validity", "{tensor: valid, activation: sigmoid, threshold: 0.6}"}}));
  Image cur(kNet, kNet, 255, 0, 0), prev(kNet, kNet, 0, 0, 0);
  cur.set(1, 1, 0, 0, 0);
  const FfmPrediction p = runner->predict(cur.view(), prev.view());
  EXPECT_NEAR(p.scale_ratio[2], std::log(5.0f), 1e-5f);  // softplus(log 4) = log(1 + 4)
  // sigmoid(1) = 0.73 > 0.6 where red, sigmoid(0) = 0.5 where not.
  EXPECT_EQ(p.valid[0], 1);
  EXPECT_EQ(p.valid[1 * kNet + 1], 0);
}

// input.width/height 0: the image goes in at its own size (a fully convolutional model).
TEST(FfmRunner, FeedsTheImageAtItsOwnSizeWhenNoInputSizeIsSet) {
  REQUIRE_TEST_MODEL();
  const auto runner = make_ffm_runner(parse("model: " + test_model() +
                                            "\noutputs: {scale_ratio: {tensor: scale}, "
                                            "quaternion: {tensor: quat}, opacity: {tensor: "
                                            "opacity}, sh_dc: {tensor: sh}, validity: {tensor: "
                                            "valid}}\n"));
  Image cur(12, 10, 0, 0, 0), prev(12, 10, 0, 0, 0);
  cur.set(7, 3, 255, 0, 0);
  const FfmPrediction p = runner->predict(cur.view(), prev.view());
  ASSERT_EQ(p.width, 12);
  ASSERT_EQ(p.height, 10);
  EXPECT_EQ(p.sh_rest_count, 0);
  EXPECT_TRUE(p.sh_rest.empty());
  for (int i = 0; i < 120; ++i)
    EXPECT_EQ(p.valid[i], i == 3 * 12 + 7 ? 1 : 0) << i;
}

TEST(FfmRunner, RejectsImagesOfDifferentSizes) {
  REQUIRE_TEST_MODEL();
  const auto runner = make_ffm_runner(model_config());
  const Image a(8, 8, 0, 0, 0), b(9, 8, 0, 0, 0);
  EXPECT_THROW(runner->predict(a.view(), b.view()), std::invalid_argument);
}

// A 3x2 prediction built by hand.
FfmPrediction hand_prediction() {
  FfmPrediction p;
  p.width = 3;
  p.height = 2;
  p.sh_rest_count = 1;
  for (int i = 0; i < 6; ++i) {
    p.scale_ratio.insert(p.scale_ratio.end(), {float(i), 1.0f, 2.0f});
    p.quat_wxyz.insert(p.quat_wxyz.end(), {1.0f, 0.0f, 0.0f, 0.0f});
    p.opacity.push_back(0.1f * i);
    p.sh_dc.insert(p.sh_dc.end(), {0.0f, float(i % 3), float(i / 3)});
    p.sh_rest.push_back(10.0f * i);
    p.valid.push_back(1);
  }
  return p;
}

TEST(FfmPrediction, SamplesBilinearly) {
  const FfmPrediction p = hand_prediction();
  const auto s = p.sample(0.25, 0.5);
  ASSERT_TRUE(s.has_value());
  // Pixels 0, 1, 3, 4 with weights .375, .125, .375, .125.
  EXPECT_NEAR(s->scale_ratio.x(), 0.125f * 1 + 0.375f * 3 + 0.125f * 4, 1e-6f);
  EXPECT_NEAR(s->opacity, 0.1f * (0.125f * 1 + 0.375f * 3 + 0.125f * 4), 1e-6f);
  EXPECT_NEAR(s->sh_dc.y(), 0.25f, 1e-6f);
  EXPECT_NEAR(s->sh_dc.z(), 0.5f, 1e-6f);
  ASSERT_EQ(s->sh_rest.size(), 1u);
  EXPECT_NEAR(s->sh_rest[0], 10.0f * (0.125f * 1 + 0.375f * 3 + 0.125f * 4), 1e-5f);
  // Exact pixels, the last column and row included.
  EXPECT_NEAR(p.sample(2.0, 1.0)->scale_ratio.x(), 5.0f, 1e-6f);
  EXPECT_NEAR(p.sample(1.0, 0.0)->scale_ratio.x(), 1.0f, 1e-6f);
}

TEST(FfmPrediction, OutsideOrNextToAnInvalidPixelIsEmpty) {
  FfmPrediction p = hand_prediction();
  EXPECT_FALSE(p.sample(-0.01, 0.5).has_value());
  EXPECT_FALSE(p.sample(2.01, 0.5).has_value());
  EXPECT_FALSE(p.sample(1.0, 1.2).has_value());
  EXPECT_FALSE(p.sample(std::nan(""), 0.5).has_value());
  p.valid[4] = 0;  // pixel (1, 1)
  EXPECT_FALSE(p.sample(0.5, 0.5).has_value());
  EXPECT_FALSE(p.sample(1.5, 0.5).has_value());
  EXPECT_FALSE(p.sample(2.0, 1.0).has_value());  // the pair (1..2, 0..1) includes it
  p.valid[4] = 1;
  p.valid[0] = 0;  // pixel (0, 0) is outside the 2x2 around (1.5, 0.5)
  EXPECT_TRUE(p.sample(1.5, 0.5).has_value());
}

TEST(FfmPrediction, QuaternionsOfOneRotationDoNotCancel) {
  FfmPrediction p = hand_prediction();
  const float h = std::sqrt(0.5f);
  for (int i = 0; i < 6; ++i) {
    const float sign = i % 2 ? -1.0f : 1.0f;  // q and -q alternate
    p.quat_wxyz[4 * i] = sign * h;
    p.quat_wxyz[4 * i + 3] = sign * h;
  }
  const auto s = p.sample(0.5, 0.5);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(std::abs(s->quat_wxyz[0]), h, 1e-6f);  // w
  EXPECT_NEAR(std::abs(s->quat_wxyz[3]), h, 1e-6f);  // z
  EXPECT_NEAR(s->quat_wxyz.norm(), 1.0f, 1e-6f);
}

}  // namespace
}  // namespace rmgs::mapping
