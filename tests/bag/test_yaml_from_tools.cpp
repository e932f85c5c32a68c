// The two YAML files of a user's own data (dataset topics, rig calibration) as other tools
// write them: the repository's configs re-written by PyYAML (yaml.safe_dump: block style,
// sorted keys, unindented sequences, 1.0e-05 floats) and saved by a Windows editor (UTF-8
// byte order mark, CRLF). Each must load to the same values as the original.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "bag/dataset_config.hpp"
#include "bag_test_util.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;

// Debian's interpreter, which has PyYAML (python3-yaml); not whatever python3 is on PATH.
constexpr const char* kPython = "/usr/bin/python3";
const fs::path kConfig = fs::path(RMGS_SOURCE_DIR) / "config";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// `src` as yaml.safe_dump writes it, in a temporary file.
fs::path pyyaml_copy(const fs::path& src) {
  const fs::path out = test::temp_bag(src.stem().string() + "_pyyaml.yaml");
  const std::string cmd = std::string(kPython) +
                          " -c 'import sys, yaml; yaml.safe_dump(yaml.safe_load(open(sys.argv[1])),"
                          " open(sys.argv[2], \"w\"))' " +
                          src.string() + " " + out.string();
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return out;
}

// `src` with a byte order mark and CRLF line ends, in a temporary file.
fs::path windows_copy(const fs::path& src) {
  std::string text = "\xEF\xBB\xBF";
  for (const char c : slurp(src))
    text += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const fs::path out = test::temp_bag(src.stem().string() + "_windows.yaml");
  std::ofstream(out, std::ios::binary) << text;
  return out;
}

class YamlFromTools : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string probe = std::string(kPython) + " -c 'import yaml' >/dev/null 2>&1";
    if (std::system(probe.c_str()) != 0)
      GTEST_SKIP() << kPython << " cannot import yaml (install python3-yaml)";
  }
};

TEST_F(YamlFromTools, SensorConfigs) {
  for (const auto& e : fs::directory_iterator(kConfig / "sensors")) {
    SCOPED_TRACE(e.path().string());
    const std::string want = sensors::sensor_config_to_yaml(sensors::load_sensor_config(e.path()));
    for (const fs::path& copy : {pyyaml_copy(e.path()), windows_copy(e.path())})
      EXPECT_EQ(sensors::sensor_config_to_yaml(sensors::load_sensor_config(copy.string())), want)
          << copy;
  }
}

TEST_F(YamlFromTools, DatasetConfigs) {
  for (const auto& e : fs::directory_iterator(kConfig / "datasets")) {
    SCOPED_TRACE(e.path().string());
    const std::string want = dataset_config_to_yaml(load_dataset_config(e.path()));
    for (const fs::path& copy : {pyyaml_copy(e.path()), windows_copy(e.path())})
      EXPECT_EQ(dataset_config_to_yaml(load_dataset_config(copy.string())), want) << copy;
  }
}

}  // namespace
}  // namespace rmgs::bag
