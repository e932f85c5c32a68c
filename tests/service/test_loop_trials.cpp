// Loop trials on disk (service/loop_trials.hpp): written, listed in index order and read
// back exactly; a file without a key names it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "service/loop_trials.hpp"

namespace rmgs::service {
namespace {

namespace fs = std::filesystem;

loop::LoopTrial a_trial(float shift) {
  loop::LoopTrial t;
  t.from = 104;
  t.to = 217;
  t.from_stamp = 1'700'000'012'345'678'901;
  t.to_stamp = 1'700'000'099'000'000'001;
  t.T_world_from = core::SE3(core::SO3::exp(core::Vec3(0.1, -0.2, 0.3)), core::Vec3(12.5, -3, 1));
  t.T_world_to = core::SE3(core::SO3::exp(core::Vec3(0, 0, 1.2)), core::Vec3(13, -2.5, 1.1));
  t.coarse_first = true;
  t.path_m = 153.25;
  for (int i = 0; i < 5; ++i) {
    t.source.push_back({shift + i, 1, 2}, {-2, -2, -5}, {1, 0, 0, 0}, 0.5f);
    t.target.push_back({shift - i, 3, 4}, {-1, -2, -3}, {0, 1, 0, 0}, -0.5f);
  }
  t.target.push_back({9, 9, 9}, {-1, -1, -1}, {0.5f, 0.5f, 0.5f, 0.5f}, 1.f);
  return t;
}

TEST(LoopTrials, RoundTrip) {
  const fs::path dir = fs::temp_directory_path() / "rmgs_test_loop_trials";
  fs::remove_all(dir);
  write_loop_trial(dir.string(), 2, a_trial(1));
  write_loop_trial(dir.string(), 1, a_trial(0));
  const std::vector<std::string> files = list_loop_trials(dir.string());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(fs::path(files[0]).filename(), "trial_00001.txt");
  const loop::LoopTrial want = a_trial(1), got = read_loop_trial(files[1]);
  EXPECT_EQ(got.from, want.from);
  EXPECT_EQ(got.to, want.to);
  EXPECT_EQ(got.from_stamp, want.from_stamp);
  EXPECT_EQ(got.to_stamp, want.to_stamp);
  // 9 significant digits: nanometres and nanoradians here.
  EXPECT_LT((got.T_world_from.matrix() - want.T_world_from.matrix()).norm(), 1e-7);
  EXPECT_LT((got.T_world_to.matrix() - want.T_world_to.matrix()).norm(), 1e-7);
  EXPECT_TRUE(got.coarse_first);
  EXPECT_FALSE(got.to_stored_map);
  EXPECT_DOUBLE_EQ(got.path_m, want.path_m);
  ASSERT_EQ(got.source.size(), 5u);
  ASSERT_EQ(got.target.size(), 6u);
  EXPECT_EQ(got.source.means[4], want.source.means[4]);
  EXPECT_EQ(got.target.rotations[5], want.target.rotations[5]);
  EXPECT_EQ(got.target.log_scales[1], want.target.log_scales[1]);
  fs::remove_all(dir);
}

TEST(LoopTrials, AMissingKeyIsNamed) {
  const fs::path dir = fs::temp_directory_path() / "rmgs_test_loop_trials_bad";
  fs::remove_all(dir);
  write_loop_trial(dir.string(), 1, a_trial(0));
  const std::string txt = (dir / "trial_00001.txt").string();
  std::ofstream(txt) << "from 1\nto 2\n";
  try {
    read_loop_trial(txt);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("from_stamp_ns"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(list_loop_trials((dir / "none").string()).empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rmgs::service
