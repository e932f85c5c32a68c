// The rmgs-eval output: the summary's last line, the plot PNG, and the built tool itself
// (usage and input errors, exit codes, a run on simulator ground truth).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "eval/ate.hpp"
#include "eval/ate_plot.hpp"
#include "eval/ate_report.hpp"
#include "eval_test_util.hpp"

using namespace rmgs::eval;
using namespace rmgs_eval_test;
namespace fs = std::filesystem;

namespace {

const SE3 kMotion(SO3::exp(Vec3(0.0, 0.1, -0.7)), Vec3(-2.0, 1.0, 0.5));
const std::string kTool = std::string(RMGS_BINARY_DIR) + "/bin/rmgs-eval";
const std::string kSim = std::string(RMGS_BINARY_DIR) + "/bin/rmgs-sim";

fs::path temp_dir() {
  const fs::path d =
      fs::temp_directory_path() / ("rmgs_eval_test_" + std::to_string(::getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

std::string last_line(const std::string& text) {
  std::string s = text;
  while (!s.empty() && s.back() == '\n')
    s.pop_back();
  const std::size_t nl = s.rfind('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

struct ToolRun {
  int rc = -1;
  std::string out, err;
};

// Runs a shell command; stdout and stderr captured separately.
ToolRun run_command(const std::string& cmd) {
  const std::string err_file = (temp_dir() / "stderr.txt").string();
  ToolRun r;
  std::FILE* p = ::popen((cmd + " 2>" + err_file).c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0)
    r.out.append(buf, n);
  const int status = ::pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream e(err_file);
  std::stringstream ss;
  ss << e.rdbuf();
  r.err = ss.str();
  return r;
}

// Width and height from a PNG's IHDR chunk; {0, 0} when the file is not a PNG.
std::pair<int, int> png_size(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  unsigned char h[24] = {};
  f.read(reinterpret_cast<char*>(h), sizeof h);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!f || !std::equal(sig, sig + 8, h) || std::string(h + 12, h + 16) != "IHDR") return {0, 0};
  const auto be32 = [&](int o) {
    return (h[o] << 24) | (h[o + 1] << 16) | (h[o + 2] << 8) | h[o + 3];
  };
  return {be32(16), be32(20)};
}

TEST(AteReport, LastLineIsTheRmse) {
  const AteResult r =
      compute_ate(sample(200, 20), transformed(sample(10, 19, 0.5), kMotion, 1.0, 0.05, 3));
  const std::string report = format_ate_report(r);
  ASSERT_FALSE(report.empty());
  EXPECT_EQ(report.back(), '\n');
  const std::string last = last_line(report);
  EXPECT_TRUE(std::regex_match(last, std::regex(R"(ate_rmse_m=[0-9]+\.[0-9]{6})"))) << last;
  EXPECT_EQ(last, format_ate_rmse_line(r));
  EXPECT_NEAR(std::stod(last.substr(11)), r.translation_m.rmse, 5e-7);
  for (const char* part : {"pairs", "191 of 191", "duration", "19.00 s", "alignment", "se3", "rmse",
                           "median", "translation [m]", "rotation [deg]"})
    EXPECT_NE(report.find(part), std::string::npos) << part << " not in:\n" << report;
  EXPECT_EQ(report.find("scale"), std::string::npos);  // only for sim3

  AteOptions sim3;
  sim3.alignment = AlignmentMode::kSim3;
  const AteResult s =
      compute_ate(sample(200, 20), transformed(sample(10, 19, 0.5), kMotion, 0.5), sim3);
  const RpeResult rpe = compute_rpe(s.pairs, 10.0);
  const std::string rs = format_ate_report(s, rpe);
  EXPECT_NE(rs.find("scale              2.0000"), std::string::npos) << rs;
  EXPECT_NE(rs.find("rpe 10m [%]"), std::string::npos) << rs;
  EXPECT_EQ(last_line(rs).rfind("ate_rmse_m=", 0), 0u);
}

TEST(AtePlot, WritesAPng) {
  const TumTrajectory gt = sample(200, 20);
  const AteResult r = compute_ate(gt, transformed(sample(10, 19, 0.5), kMotion, 1.0, 0.05, 3));
  const std::string path = (temp_dir() / "ate.png").string();
  write_ate_plot(path, r, gt);
  const auto [w, h] = png_size(path);
  EXPECT_EQ(w, 1200);
  EXPECT_GT(h, 1200);
  AtePlotOptions small;
  small.width = 600;
  write_ate_plot(path, r, {}, small);
  EXPECT_EQ(png_size(path).first, 600);
  EXPECT_THROW(write_ate_plot((temp_dir() / "no_dir" / "x.png").string(), r), std::exception);
  EXPECT_THROW(write_ate_plot(path, AteResult{}), std::invalid_argument);
}

class Tool : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kTool))
      GTEST_SKIP() << kTool << " is not built (cmake --build . --target rmgs-eval)";
  }
};

TEST_F(Tool, UsageErrorsExitTwo) {
  EXPECT_EQ(run_command(kTool + " --help").rc, 0);
  EXPECT_NE(run_command(kTool + " --help").out.find("--max-dt"), std::string::npos);
  const std::string gt = (temp_dir() / "gt.tum").string();
  for (const std::string& args :
       {std::string(""), std::string("bogus"), std::string("ate"), "ate --gt " + gt,
        "ate --gt " + gt + " --est " + gt + " --frobnicate", "ate --gt " + gt + " --est",
        "ate --gt " + gt + " --est " + gt + " --align affine",
        "ate --gt " + gt + " --est " + gt + " --max-dt -1",
        "ate --gt " + gt + " --est " + gt + " --max-dt x"}) {
    const ToolRun r = run_command(kTool + " " + args);
    EXPECT_EQ(r.rc, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("rmgs-eval: "), std::string::npos) << args;
  }
  const ToolRun r = run_command(kTool + " ate --gt " + gt + " --est " + gt + " --frobnicate");
  EXPECT_NE(r.err.find("unknown option --frobnicate"), std::string::npos) << r.err;
  EXPECT_NE(run_command(kTool + " ate --gt " + gt + " --est").err.find("--est needs a value"),
            std::string::npos);
}

TEST_F(Tool, InputErrorsExitOne) {
  const fs::path d = temp_dir();
  const std::string gt = (d / "gt.tum").string(), bad = (d / "bad.tum").string();
  rmgs::storage::write_tum_trajectory(gt, sample(200, 5));
  std::ofstream(bad) << "# est\n1700000000.0 0 0 0 0 0 0 1\n1700000000.1 0 0 zero 0 0 0 1\n";
  ToolRun r = run_command(kTool + " ate --gt " + gt + " --est " + bad);
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find(bad + ":3: bad value for tz"), std::string::npos) << r.err;
  r = run_command(kTool + " ate --gt " + gt + " --est " + (d / "missing.tum").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("missing.tum: cannot open"), std::string::npos) << r.err;
  // Estimate stamped from 0: nothing associates, both ranges are named.
  TumTrajectory shifted = sample(10, 5);
  for (StampedPose& p : shifted)
    p.stamp -= kT0;
  const std::string est = (d / "est0.tum").string();
  rmgs::storage::write_tum_trajectory(est, shifted);
  r = run_command(kTool + " ate --gt " + gt + " --est " + est);
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("only 0 of 51"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("t = 0.000 .. 5.000 s"), std::string::npos) << r.err;
}

TEST_F(Tool, PrintsTableAndLastLine) {
  const fs::path d = temp_dir();
  const std::string gt = (d / "gt.tum").string(), est = (d / "est.tum").string();
  const TumTrajectory g = sample(200, 20),
                      e = transformed(sample(10, 19, 0.5), kMotion, 1.0, 0.05, 3);
  rmgs::storage::write_tum_trajectory(gt, g);
  rmgs::storage::write_tum_trajectory(est, e);
  const std::string png = (d / "plot.png").string();
  const ToolRun r =
      run_command(kTool + " ate --gt " + gt + " --est " + est + " --plot " + png + " --rpe-m 5");
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string last = last_line(r.out);
  ASSERT_EQ(last.rfind("ate_rmse_m=", 0), 0u) << r.out;
  // The tool reads what write_tum_trajectory wrote: same answer as the library in memory.
  EXPECT_NEAR(std::stod(last.substr(11)), compute_ate(g, e).translation_m.rmse, 2e-6);
  EXPECT_NE(r.out.find("rpe 5m [%]"), std::string::npos) << r.out;
  EXPECT_GT(png_size(png).first, 0);
  const ToolRun none = run_command(kTool + " ate --gt " + gt + " --est " + est +
                                   " --align none --assoc nearest --max-dt 0.01");
  ASSERT_EQ(none.rc, 0) << none.err;
  EXPECT_GT(std::stod(last_line(none.out).substr(11)), 1.0);
}

// TUM RGB-D's ground-truth shape (tests/fixtures/tum_rgbd_groundtruth.txt): repeated mocap
// stamps are read as one pose, with a warning on stderr that leaves stdout to the report;
// a stamp going backwards is an input error that names the file and the line.
TEST_F(Tool, TumRgbdGroundTruthWithRepeatedStamps) {
  const std::string gt = std::string(RMGS_SOURCE_DIR) + "/tests/fixtures/tum_rgbd_groundtruth.txt";
  const TumTrajectory g = rmgs::storage::read_tum_trajectory(gt);
  TumTrajectory e;
  for (std::size_t i = 0; i < g.size(); i += 3)
    e.push_back(g[i]);
  const fs::path d = temp_dir();
  const std::string est = (d / "est.tum").string();
  rmgs::storage::write_tum_trajectory(est, transformed(e, kMotion, 1.0));
  const ToolRun r = run_command(kTool + " ate --gt " + gt + " --est " + est + " --max-dt 0.001");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("dropped 4 pose(s) with the same stamp"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("dropped"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("12 of 12"), std::string::npos) << r.out;
  EXPECT_LT(std::stod(last_line(r.out).substr(11)), 1e-6);

  const std::string back = (d / "back.tum").string();
  std::ofstream(back) << "# ground truth trajectory\n1311867170.4521 0 0 0 0 0 0 1\n"
                         "1311867170.4621 0 0 0 0 0 0 1\n1311867170.4600 0 0 0 0 0 0 1\n";
  const ToolRun b = run_command(kTool + " ate --gt " + back + " --est " + est);
  EXPECT_EQ(b.rc, 1);
  EXPECT_NE(b.err.find(back + ":4: timestamp 1311867170.460000000 s goes back in time"),
            std::string::npos)
      << b.err;
}

// The simulator's own groundtruth.tum (200 Hz, ns stamps) against a 10 Hz copy of it moved
// to another frame with 2 cm noise.
TEST_F(Tool, SimulatorGroundTruth) {
  if (!fs::exists(kSim)) GTEST_SKIP() << kSim << " is not built";
  const fs::path d = temp_dir();
  const ToolRun sim =
      run_command(kSim + " --preset small_loop --duration 6 --no-camera --out " + d.string());
  ASSERT_EQ(sim.rc, 0) << sim.err;
  const std::string gt_path = (d / "groundtruth.tum").string();
  const TumTrajectory gt = rmgs::storage::read_tum_trajectory(gt_path);
  ASSERT_EQ(gt.size(), 1201u);  // 6 s at 200 Hz, both ends
  EXPECT_EQ(gt[1].stamp - gt[0].stamp, 5'000'000);
  TumTrajectory est;
  for (std::size_t i = 0; i < gt.size(); i += 20)
    est.push_back(gt[i]);
  est = transformed(est, kMotion, 1.0, 0.02, 5);
  const std::string est_path = (d / "est.tum").string();
  rmgs::storage::write_tum_trajectory(est_path, est);
  const ToolRun r = run_command(kTool + " ate --gt " + gt_path + " --est " + est_path + " --plot " +
                                (d / "sim.png").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  const double rmse = std::stod(last_line(r.out).substr(11));
  EXPECT_GT(rmse, 0.02);  // about 0.02 * sqrt(3)
  EXPECT_LT(rmse, 0.05);
  EXPECT_NE(r.out.find("61 of 61"), std::string::npos) << r.out;
  fs::remove_all(d);
}

}  // namespace
