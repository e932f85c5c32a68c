// The small ONNX model that tests/mapping/make_test_ffm.py writes with Debian's
// python3-onnx, shared by the feed-forward runner and cascaded-initialization tests.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace rmgs::mapping::test {

// A directory per test process (ctest runs tests in parallel processes), removed at exit.
inline std::filesystem::path scratch_dir() {
  struct Dir {
    std::filesystem::path path = std::filesystem::path(::testing::TempDir()) /
                                 ("rmgs_test_mapping_" + std::to_string(::getpid()));
    Dir() { std::filesystem::create_directories(path); }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

inline bool python_has_onnx() {
  static const bool has = std::system("/usr/bin/python3 -c 'import onnx' >/dev/null 2>&1") == 0;
  return has;
}

constexpr int kTestModelSize = 8;  // the generated model's input and output size

// The generated model's path, written once per process; empty when it could not be written.
inline const std::string& test_model() {
  static const std::string path = [] {
    if (!python_has_onnx()) return std::string();
    const std::filesystem::path out = scratch_dir() / "test_ffm.onnx";
    const std::string n = std::to_string(kTestModelSize);
    const std::string cmd = "/usr/bin/python3 " RMGS_SOURCE_DIR "/tests/mapping/make_test_ffm.py " +
                            out.string() + " " + n + " " + n;
    return std::system(cmd.c_str()) == 0 ? out.string() : std::string();
  }();
  return path;
}

}  // namespace rmgs::mapping::test

// Skips without onnx (a machine without deploy/setup.sh); fails when onnx is there but the
// script does not work, so a broken generator cannot pass as a skip.
#define REQUIRE_TEST_MODEL()                                                       \
  do {                                                                             \
    if (!::rmgs::mapping::test::python_has_onnx())                                 \
      GTEST_SKIP() << "/usr/bin/python3 cannot import onnx: install python3-onnx " \
                      "(deploy/setup.sh) to run the generated-model tests";        \
    ASSERT_FALSE(::rmgs::mapping::test::test_model().empty())                      \
        << "tests/mapping/make_test_ffm.py failed";                                \
  } while (false)
