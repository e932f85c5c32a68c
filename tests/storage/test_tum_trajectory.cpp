// TUM trajectory files: exact ns stamps, round trips, the simulator's format, and errors
// that name the file and line.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "core/error.hpp"
#include "storage/tum_trajectory.hpp"

using namespace rmgs::storage;
using rmgs::core::InputError;
using rmgs::core::SE3;
using rmgs::core::SO3;
using rmgs::core::Vec3;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir() {
  const fs::path d =
      fs::temp_directory_path() /
      ("rmgs_tum_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
       ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

TumTrajectory parse(const std::string& text) {
  std::istringstream in(text);
  return parse_tum_trajectory(in, "mem.tum");
}

// The InputError message for `text`, or "" when it parses.
std::string parse_error(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TumStamp, ParsesExactlyWithoutDouble) {
  EXPECT_EQ(parse_seconds_to_ns("1700000000.123456789"), 1700000000123456789);
  EXPECT_EQ(parse_seconds_to_ns("1700000000.000000001"), 1700000000000000001);
  EXPECT_EQ(parse_seconds_to_ns("12"), 12'000'000'000);
  EXPECT_EQ(parse_seconds_to_ns("12."), 12'000'000'000);
  EXPECT_EQ(parse_seconds_to_ns(".5"), 500'000'000);
  EXPECT_EQ(parse_seconds_to_ns("-0.5"), -500'000'000);
  EXPECT_EQ(parse_seconds_to_ns("+3.25"), 3'250'000'000);
  EXPECT_EQ(parse_seconds_to_ns("0"), 0);
  EXPECT_EQ(parse_seconds_to_ns("1.7e9"), 1'700'000'000'000'000'000);
  EXPECT_EQ(parse_seconds_to_ns("1.700000000123456789e+09"), 1700000000123456789);
  EXPECT_EQ(parse_seconds_to_ns("5E-9"), 5);
  // More than nine fractional digits round half away from zero.
  EXPECT_EQ(parse_seconds_to_ns("1700000000.1234567894"), 1700000000123456789);
  EXPECT_EQ(parse_seconds_to_ns("1700000000.1234567895"), 1700000000123456790);
  EXPECT_EQ(parse_seconds_to_ns("-0.0000000015"), -2);
  EXPECT_EQ(parse_seconds_to_ns("0.0000000004999"), 0);
  EXPECT_EQ(parse_seconds_to_ns("9223372036.854775807"), INT64_MAX);
}

TEST(TumStamp, RejectsGarbageAndOverflow) {
  for (const char* bad :
       {"", "-", ".", "abc", "1.2.3", "1e", "1e+", "--1", "1x", "0x10", " 1", "nan", "inf"})
    EXPECT_THROW(parse_seconds_to_ns(bad), std::invalid_argument) << "'" << bad << "'";
  EXPECT_THROW(parse_seconds_to_ns("9223372036.854775808"), std::out_of_range);
  EXPECT_THROW(parse_seconds_to_ns("-9223372036.854775809"), std::out_of_range);
  EXPECT_THROW(parse_seconds_to_ns("1e20"), std::out_of_range);
  EXPECT_THROW(parse_seconds_to_ns("99999999999999999999"), std::out_of_range);
}

TEST(TumStamp, FormatsAllNineDigits) {
  EXPECT_EQ(format_ns_as_seconds(1700000000000000005), "1700000000.000000005");
  EXPECT_EQ(format_ns_as_seconds(0), "0.000000000");
  EXPECT_EQ(format_ns_as_seconds(-1'500'000'000), "-1.500000000");
  EXPECT_EQ(parse_seconds_to_ns(format_ns_as_seconds(INT64_MIN)), INT64_MIN);
}

TEST(TumTrajectoryFile, RoundTripKeepsNanoseconds) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  TumTrajectory poses;
  std::int64_t t = 1700000000123456789;
  for (int i = 0; i < 500; ++i) {
    t += 5'000'001 + i % 7;  // odd ns steps: a double of seconds would lose them
    poses.push_back(
        {t, SE3(SO3::exp(Vec3(n(rng), n(rng), n(rng))), Vec3(100 * n(rng), 100 * n(rng), n(rng)))});
  }
  const std::string path = (temp_dir() / "rt.tum").string();
  write_tum_trajectory(path, poses);
  const TumTrajectory back = read_tum_trajectory(path);
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    ASSERT_EQ(back[i].stamp, poses[i].stamp) << i;
    EXPECT_LT((back[i].T_world_body.translation() - poses[i].T_world_body.translation()).norm(),
              2e-9);
    EXPECT_LT(back[i].T_world_body.rotation().boxminus(poses[i].T_world_body.rotation()).norm(),
              1e-8);
  }
  // The file holds the stamps as text with all nine digits, after a '#' header.
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("# ", 0), 0u);
  for (std::size_t i = 0; i < 3 && std::getline(in, line); ++i)
    EXPECT_EQ(line.substr(0, line.find(' ')), format_ns_as_seconds(poses[i].stamp));
}

TEST(TumTrajectoryFile, ReadsTheSimulatorFormat) {
  // Two lines exactly as client/sim/dataset_generator.cpp writes groundtruth.tum.
  const TumTrajectory t = parse(
      "1700000000.000000000 0.000000 0.000000 0.000000 0.000000000 0.000000000 0.000000000 "
      "1.000000000\n"
      "1700000000.005000000 0.012500 -0.300000 1.250000 0.000000000 0.000000000 0.382683432 "
      "0.923879533\n");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].stamp, 1700000000005000000);
  EXPECT_NEAR(t[1].T_world_body.translation().y(), -0.3, 1e-12);
  EXPECT_NEAR(t[1].T_world_body.translation().z(), 1.25, 1e-12);
  // qz = sin(pi/8), qw = cos(pi/8): 45 degrees about z, x y z w order.
  const Vec3 phi = t[1].T_world_body.rotation().log();
  EXPECT_NEAR(phi.z(), M_PI / 4, 1e-8);
  EXPECT_NEAR(phi.head<2>().norm(), 0.0, 1e-9);
}

TEST(TumTrajectoryFile, SkipsCommentsBlankLinesAndNormalizes) {
  const TumTrajectory t = parse(
      "# header\n\n   \n"
      "1.0 1 2 3 0 0 0 2\r\n"
      "\t# indented comment\n"
      "2.0\t4 5 6 0 0 1 1\n");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].stamp, 1'000'000'000);
  EXPECT_LT(t[0].T_world_body.rotation().log().norm(), 1e-12);  // (0 0 0 2) -> identity
  EXPECT_NEAR(t[1].T_world_body.rotation().quaternion().norm(), 1.0, 1e-12);
  EXPECT_NEAR(t[1].T_world_body.rotation().log().z(), M_PI / 2, 1e-12);  // 90° about z
  EXPECT_EQ(t[1].T_world_body.translation(), Vec3(4, 5, 6));
  EXPECT_TRUE(parse("").empty());
}

TEST(TumTrajectoryFile, ErrorsNameTheLine) {
  const std::string ok = "# c\n1.0 0 0 0 0 0 0 1\n";
  struct Case {
    std::string line, expect;
  };
  for (const Case& c : std::vector<Case>{
           {"2.0 0 0 0 0 0 1", "expected 8 fields"},
           {"2.0 0 0 0 0 0 0 1 9", "found 9"},
           {"2.0x 0 0 0 0 0 0 1", "bad timestamp '2.0x'"},
           {"2.0 0 abc 0 0 0 0 1", "bad value for ty: 'abc'"},
           {"2.0 0 0 1.5e 0 0 0 1", "bad value for tz"},
           {"2.0 0 0 0 nan 0 0 1", "bad value for qx"},
           {"2.0 0 0 0 0 0 0 inf", "bad value for qw"},
           {"2.0 0 0 0 0 0 0 0", "zero quaternion"},
           {"0.5 0 0 0 0 0 0 1", "0.500000000 s goes back in time from 1.000000000 s on line 2"},
       }) {
    const std::string msg = parse_error(ok + "\n" + c.line + "\n");
    EXPECT_NE(msg.find("mem.tum:4: "), std::string::npos) << c.line << " -> " << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.line << " -> " << msg;
  }
}

TEST(TumTrajectoryFile, FileErrors) {
  const std::string missing = (temp_dir() / "nope.tum").string();
  try {
    read_tum_trajectory(missing);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos);
  }
  const std::string bad = (temp_dir() / "bad.tum").string();
  std::ofstream(bad) << "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0\n";
  try {
    read_tum_trajectory(bad);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":2:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(write_tum_trajectory((temp_dir() / "no_dir" / "x.tum").string(), {}), InputError);
  const TumTrajectory unordered = {{2, SE3()}, {2, SE3()}};
  EXPECT_THROW(write_tum_trajectory((temp_dir() / "u.tum").string(), unordered),
               std::invalid_argument);
}

}  // namespace
