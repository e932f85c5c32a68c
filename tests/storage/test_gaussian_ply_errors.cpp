// INRIA 3DGS PLY: bad files are refused with a message naming the file and the problem.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "gaussian_ply_test_util.hpp"
#include "storage/gaussian_ply.hpp"

using namespace rmgs_ply_test;
using rmgs::core::InputError;
using namespace rmgs::storage;

namespace {

TEST_F(GaussianPly, TruncatedFile) {
  const std::string path = file("trunc.ply");
  write_gaussian_ply(path, synthetic(1, 10));
  fs::resize_file(path, fs::file_size(path) - 5);
  expect_read_error(path, {"truncated", "expected 10 vertices", "ends at vertex 9"});
  EXPECT_THROW(inspect_gaussian_ply(path), InputError);
  // A prefix (1 MB, well under the 2 MB budget) of the real file.
  if (fs::exists(kDonut)) {
    spit(path, slurp(kDonut).substr(0, 1 << 20));
    const std::size_t header = slurp(kDonut).find("end_header\n") + 11;
    const std::size_t rows = ((1u << 20) - header) / (14 * 4);
    expect_read_error(path, {"expected 45624 vertices", "ends at vertex " + std::to_string(rows)});
  }
}

TEST_F(GaussianPly, MissingPropertyIsNamed) {
  const std::string path = file("missing.ply");
  std::vector<std::string> props(kProps0.begin(), kProps0.end() - 1);
  spit(path, ply("binary_little_endian", props, 1, floats({kRow0.begin(), kRow0.end() - 1})));
  expect_read_error(path, {"missing", "'rot_3'"});
  EXPECT_THROW(inspect_gaussian_ply(path), InputError);
}

TEST_F(GaussianPly, WrongRestCount) {
  std::vector<std::string> props = kProps0;
  std::vector<float> row = kRow0;
  for (int j = 0; j < 5; ++j) {
    props.push_back("f_rest_" + std::to_string(j));
    row.push_back(0);
  }
  const std::string path = file("rest.ply");
  spit(path, ply("binary_little_endian", props, 1, floats(row)));
  expect_read_error(path, {"5 f_rest_* properties", "0, 9, 24 or 45"});
  // 9 of them but with a gap: f_rest_5..8 missing.
  for (const char* n : {"f_rest_9", "f_rest_10", "f_rest_11", "f_rest_12"})
    props.push_back(n);
  row.resize(row.size() + 4, 0);
  spit(path, ply("binary_little_endian", props, 1, floats(row)));
  expect_read_error(path, {"missing", "'f_rest_5'"});
}

TEST_F(GaussianPly, BadValuesAreNamed) {
  std::vector<float> rows = kRow0;
  rows.insert(rows.end(), kRow0.begin(), kRow0.end());
  rows[14 + 8] = std::numeric_limits<float>::quiet_NaN();  // vertex 1, scale_1
  const std::string path = file("nan.ply");
  spit(path, ply("binary_little_endian", kProps0, 2, floats(rows)));
  expect_read_error(path, {"vertex 1", "'scale_1'", "not finite"});
  rows[14 + 8] = std::numeric_limits<float>::infinity();
  spit(path, ply("binary_little_endian", kProps0, 2, floats(rows)));
  expect_read_error(path, {"vertex 1", "'scale_1'"});
  rows[14 + 8] = 0;
  rows[14 + 10] = 0;  // rot_0 of vertex 1; rot_1..3 are already 0
  spit(path, ply("binary_little_endian", kProps0, 2, floats(rows)));
  expect_read_error(path, {"vertex 1", "zero norm"});
}

TEST_F(GaussianPly, NotAPlyAndBadHeaders) {
  const std::string path = file("bad.ply");
  spit(path, "hello world\nthis is text\n");
  expect_read_error(path, {"not a PLY"});
  spit(path, "");
  expect_read_error(path, {"not a PLY"});
  spit(path, "ply\nformat binary_little_endian 1.0\nelement vertex 1\n");
  expect_read_error(path, {"no end_header"});
  spit(path, ply("binary_big_endian", kProps0, 1, floats(kRow0)));
  expect_read_error(path, {"big_endian", "not supported"});
  EXPECT_THROW(inspect_gaussian_ply(path), InputError);
  spit(path,
       "ply\nformat binary_little_endian 1.0\nelement face 0\nproperty float x\nend_header\n");
  expect_read_error(path, {"no 'vertex' element"});
  spit(path, ply("binary_little_endian", kProps0, 1, std::string(14, '\0'), "uchar"));
  expect_read_error(path, {"'x'", "type uchar", "float or double"});
  spit(path, ply("binary_little_endian", kProps0, 1, floats(kRow0), "float16"));
  expect_read_error(path, {"unknown property type 'float16'"});
  expect_read_error(file("does_not_exist.ply"), {"cannot open"});
}

TEST_F(GaussianPly, WriteErrors) {
  const std::string bad_dir = file("no/such/dir/out.ply");
  try {
    write_gaussian_ply(bad_dir, synthetic(0, 3));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad_dir), std::string::npos) << e.what();
  }
  Gaussians g = synthetic(1, 3);
  g.sh[5] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(write_gaussian_ply(file("nan.ply"), g), std::invalid_argument);
  EXPECT_FALSE(fs::exists(file("nan.ply")));
}

}  // namespace
