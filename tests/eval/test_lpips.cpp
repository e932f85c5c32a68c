// The LPIPS runner's plumbing (input layout and normalization, output reduction, errors)
// on a stand-in ONNX graph with a known function (make_test_lpips.py): no trained LPIPS
// weights exist on this machine.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "core/error.hpp"
#include "eval/heldout_report.hpp"
#include "eval/lpips.hpp"

namespace {

using rmgs::eval::RgbImage;

rmgs::eval::LpipsConfig cfg(std::string path, std::string a = "in0", std::string b = "in1",
                            std::string output = "") {
  rmgs::eval::LpipsConfig c;
  c.model_path = std::move(path);
  c.input_a = std::move(a);
  c.input_b = std::move(b);
  c.output = std::move(output);
  return c;
}

bool python_has_onnx() {
  return std::system("/usr/bin/python3 -c 'import onnx' >/dev/null 2>&1") == 0;
}

std::string model_path() {
  const auto dir = std::filesystem::temp_directory_path() / "rmgs_test_lpips";
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "lpips_stand_in.onnx").string();
  const std::string cmd =
      "/usr/bin/python3 " RMGS_SOURCE_DIR "/tests/eval/make_test_lpips.py " + out + " 12 16";
  return std::system(cmd.c_str()) == 0 ? out : std::string();
}

RgbImage random_image(std::mt19937& rng) {
  RgbImage im;
  im.width = 16;
  im.height = 12;
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (std::size_t i = 0; i < 3 * im.pixels(); ++i)
    im.rgb.push_back(u(rng));
  return im;
}

double mean_abs_diff(const RgbImage& a, const RgbImage& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i)
    s += std::abs(double(a.rgb[i]) - b.rgb[i]);
  return s / double(a.rgb.size());
}

#define REQUIRE_ONNX()                                                                      \
  if (!python_has_onnx())                                                                   \
    GTEST_SKIP() << "/usr/bin/python3 cannot import onnx: install python3-onnx (setup.sh)"; \
  const std::string path = model_path();                                                    \
  ASSERT_FALSE(path.empty()) << "make_test_lpips.py failed"

TEST(Lpips, FeedsBothImagesInMinusOneToOneAndAveragesTheOutput) {
  REQUIRE_ONNX();
  rmgs::eval::LpipsModel m(cfg(path));
  std::mt19937 rng(4);
  const RgbImage a = random_image(rng), b = random_image(rng);
  // in = 2x - 1, so mean |in0 - in1| = 2 mean |a - b|.
  EXPECT_NEAR(m.distance(a, b), 2.0 * mean_abs_diff(a, b), 1e-5);
  EXPECT_NEAR(m.distance(a, a), 0.0, 1e-7);
}

TEST(Lpips, TheHeldoutReportCarriesItPerViewAndAsAMean) {
  REQUIRE_ONNX();
  std::mt19937 rng(5);
  std::vector<rmgs::eval::HeldoutView> views(2);
  for (auto& v : views) {
    v.name = "kf";
    v.reference = random_image(rng);
    v.rendered = random_image(rng);
  }
  rmgs::eval::HeldoutEvalOptions o;
  o.lpips_model_path = path;
  const auto r = rmgs::eval::evaluate_heldout(views, o);
  ASSERT_TRUE(r.views[0].lpips && r.views[1].lpips && r.lpips_mean);
  EXPECT_NEAR(*r.views[1].lpips, 2.0 * mean_abs_diff(views[1].rendered, views[1].reference), 1e-5);
  EXPECT_NEAR(*r.lpips_mean, (*r.views[0].lpips + *r.views[1].lpips) / 2, 1e-12);
  const auto j = rmgs::eval::heldout_report_json(r);
  EXPECT_DOUBLE_EQ(j.at("lpips_mean").get<double>(), *r.lpips_mean);
  const std::string md = rmgs::eval::format_heldout_markdown(r);
  EXPECT_NE(md.find("| LPIPS |"), std::string::npos) << md;
  EXPECT_NE(md.find("LPIPS: model " + path), std::string::npos) << md;
  // Without a model: no values and the note says why.
  const auto none = rmgs::eval::evaluate_heldout(views);
  EXPECT_FALSE(none.lpips_mean.has_value());
  EXPECT_TRUE(rmgs::eval::heldout_report_json(none).at("lpips_mean").is_null());
}

TEST(Lpips, ErrorsNameTheProblem) {
  EXPECT_THROW(rmgs::eval::LpipsModel(cfg("")), rmgs::core::ConfigError);
  EXPECT_THROW(rmgs::eval::LpipsModel(cfg("/nonexistent/lpips.onnx")), rmgs::core::ConfigError);
  const auto junk = std::filesystem::temp_directory_path() / "rmgs_not_onnx.onnx";
  {
    std::FILE* f = std::fopen(junk.c_str(), "w");
    std::fputs("not a model", f);
    std::fclose(f);
  }
  EXPECT_THROW(rmgs::eval::LpipsModel(cfg(junk.string())), rmgs::core::InputError);
  REQUIRE_ONNX();
  EXPECT_THROW(rmgs::eval::LpipsModel(cfg(path, "in0", "in1", "no_such_output")),
               rmgs::core::InputError);
  rmgs::eval::LpipsModel wrong(cfg(path, "x", "y"));
  std::mt19937 rng(6);
  const RgbImage a = random_image(rng);
  try {
    wrong.distance(a, a);
    ADD_FAILURE() << "wrong input names accepted";
  } catch (const rmgs::core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'x'"), std::string::npos) << e.what();
  }
  RgbImage small = a;
  small.width = 8;
  small.rgb.resize(3 * small.pixels());
  EXPECT_THROW(rmgs::eval::LpipsModel(cfg(path)).distance(a, small), std::invalid_argument);
}

}  // namespace
