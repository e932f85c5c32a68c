// TUM files in the shapes other tools write (tests/fixtures/, made by make_text_fixtures.py):
// TUM RGB-D's motion-capture ground truth with repeated stamps, numpy.savetxt's scientific
// notation, and a Windows tab-separated export; stamps that go backwards are refused.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "../core/log_capture_test_util.hpp"
#include "core/error.hpp"
#include "storage/tum_trajectory.hpp"

using namespace rmgs::storage;
using rmgs::core::InputError;

namespace {

const std::string kFixtures = std::string(RMGS_SOURCE_DIR) + "/tests/fixtures/";

using rmgs::test::LogCapture;

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1))
    ++n;
  return n;
}

// 40 mocap rows, 4 of which repeat the stamp before them (one run of three): the first
// pose of each stamp is kept, and one warning says how many were dropped.
TEST(TumRealFiles, TumRgbdGroundTruthWithRepeatedStamps) {
  const std::string path = kFixtures + "tum_rgbd_groundtruth.txt";
  LogCapture log;
  std::size_t dropped = 99;
  const TumTrajectory t = read_tum_trajectory(path, &dropped);
  ASSERT_EQ(t.size(), 36u);
  EXPECT_EQ(dropped, 4u);
  EXPECT_EQ(t.front().stamp, 1311867170452100000);
  // Line 10 (sample 6) and line 11 (sample 7) share 1311867170.5121: line 10 is kept.
  EXPECT_EQ(t[6].stamp, 1311867170512100000);
  EXPECT_NEAR(t[6].T_world_body.translation().x(), 2.1928, 1e-12);
  EXPECT_EQ(t[7].stamp, 1311867170532100000);
  // Samples 14, 15, 16 share a stamp: sample 14's pose, then sample 17's stamp.
  EXPECT_EQ(t[13].stamp, 1311867170592100000);
  EXPECT_NEAR(t[13].T_world_body.translation().y(), -0.3236, 1e-12);
  EXPECT_EQ(t[14].stamp, 1311867170622100000);
  for (std::size_t i = 1; i < t.size(); ++i)
    ASSERT_GT(t[i].stamp, t[i - 1].stamp) << i;
  EXPECT_EQ(count_of(log.text(), "dropped 4 pose(s) with the same stamp"), 1u) << log.text();
  EXPECT_NE(log.text().find(path), std::string::npos) << log.text();
}

TEST(TumRealFiles, NoWarningWithoutRepeatedStamps) {
  LogCapture log;
  std::size_t dropped = 99;
  std::istringstream in("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1\n");
  EXPECT_EQ(parse_tum_trajectory(in, "mem.tum", &dropped).size(), 2u);
  EXPECT_EQ(dropped, 0u);
  EXPECT_EQ(log.text(), "");
}

TEST(TumRealFiles, StampsGoingBackwardsNameBothLines) {
  std::istringstream in(
      "# ground truth trajectory\n"
      "1311867170.4521 0 0 0 0 0 0 1\n"
      "1311867170.4621 0 0 0 0 0 0 1\n"
      "1311867170.4621 0 0 0 0 0 0 1\n"
      "1311867170.4600 0 0 0 0 0 0 1\n");
  try {
    parse_tum_trajectory(in, "gt.txt");
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("gt.txt:5: timestamp 1311867170.460000000 s goes back in time from "
                       "1311867170.462100000 s on line 3"),
              std::string::npos)
        << msg;
  }
}

// numpy.savetxt's default: 18-digit scientific notation for every column, stamp included.
TEST(TumRealFiles, ScientificNotationAsNumpySavetxtWrites) {
  const TumTrajectory t = read_tum_trajectory(kFixtures + "tum_savetxt_scientific.txt");
  ASSERT_EQ(t.size(), 20u);
  EXPECT_EQ(t[0].stamp, 1311867170452100039);  // the double's 18 digits, exact to the ns
  EXPECT_NEAR(t[0].T_world_body.translation().x(), 2.2, 1e-15);
  EXPECT_NEAR(t[1].T_world_body.translation().y(), -0.5600106658133657822, 1e-15);
}

// Tabs, CRLF, a UTF-8 byte order mark before the header comment, a trailing comment.
TEST(TumRealFiles, WindowsTabSeparatedExport) {
  const TumTrajectory t = read_tum_trajectory(kFixtures + "tum_crlf_tabs.txt");
  ASSERT_EQ(t.size(), 10u);
  EXPECT_EQ(t[0].stamp, 1311867170452100000);
  EXPECT_EQ(t[2].stamp, 1311867170532100000);  // the row with "# keyframe" after qw
  EXPECT_NEAR(t[2].T_world_body.translation().z(), 1.58, 1e-12);
}

TEST(TumRealFiles, NanosecondStampsAreNamedAsSuch) {
  std::istringstream in("1403636579763555584 0 0 0 0 0 0 1\n");
  try {
    parse_tum_trajectory(in, "euroc.txt");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("euroc.txt:1: timestamp '1403636579763555584' is out "
                                         "of range for seconds"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
