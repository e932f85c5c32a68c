// Writes the fixture the browser's tile decoder is tested against (web/test, see
// web/test/FIXTURE.md), and checks it with the C++ decoder.
//
// Output folder: ${PROJECT_BINARY_DIR}/tests/viewer_fixture/ (RMGS_BINARY_DIR), or the
// folder in the environment variable RMGS_VIEWER_FIXTURE_DIR when set.
//   tile_plain.bin   one tile frame (PROTOCOL.md opcode 0x01) without SH 1, key (-1, 2, 0)
//   tile_sh1.bin     one tile frame with SH 1, key (0, 0, -1)
//   tile_empty.bin   a count-0 frame (tile removal), key (2, -3, 4)
//   expected.json    {"protocol_version": 1, "tiles": [Tile, ...]} where Tile is
//     {"file", "bytes", "header": {"opcode", "flags", "key": [kx, ky, kz], "version", "count",
//      "tile_size_m", "lmin", "lmax", "c1"},
//      "decoded":  what PROTOCOL.md's formulas give (the C++ decoder's float32 values):
//        {"means": [[x, y, z]...], "log_scales": [[..]...], "scales": exp of those,
//         "rotations_wxyz": [[w, x, y, z]...], "rgba": [[r, g, b, a] bytes...],
//         "sh1": [[9 values]...] (SH 1 tiles only)},
//      "original": the full-precision Gaussians before encoding:
//        {"means", "log_scales", "rotations_wxyz" (normalized; sign arbitrary),
//         "rgb" (clamped SH-0 colour in [0, 1]), "alpha" (sigmoid of the logit), "sh1"},
//      "tolerances": {"decoded": max |JS − decoded| per field (rgba: 0, exact),
//                     "original": max |decoded − original| per field, the codec's bounds:
//                     position_m, log_scale, rotation_angle_rad, colour (on [0, 1]), sh1}}
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "storage/tile_codec.hpp"
#include "tile_test_util.hpp"

namespace {

using namespace rmgs::storage;
using namespace rmgs_tile_test;
using nlohmann::json;
namespace fs = std::filesystem;

fs::path fixture_dir() {
  if (const char* env = std::getenv("RMGS_VIEWER_FIXTURE_DIR")) return env;
  return fs::path(RMGS_BINARY_DIR) / "tests" / "viewer_fixture";
}

json vec(const Eigen::VectorXf& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i)
    a.push_back(v[i]);
  return a;
}

json tile_entry(const std::string& file, const std::vector<std::uint8_t>& frame,
                const Gaussians& g) {
  const DecodedTile d = decode_tile(frame.data(), frame.size());
  const TileHeader& h = d.header;
  json t;
  t["file"] = file;
  t["bytes"] = frame.size();
  t["header"] = {
      {"opcode", frame[0]},      {"flags", frame[1]},       {"key", {h.key.x, h.key.y, h.key.z}},
      {"version", h.version},    {"count", h.count},        {"tile_size_m", h.tile_size_m},
      {"lmin", h.log_scale_min}, {"lmax", h.log_scale_max}, {"c1", h.sh1_scale}};
  json dec = {{"means", json::array()},
              {"log_scales", json::array()},
              {"scales", json::array()},
              {"rotations_wxyz", json::array()},
              {"rgba", json::array()}};
  json orig = {{"means", json::array()},
               {"log_scales", json::array()},
               {"rotations_wxyz", json::array()},
               {"rgb", json::array()},
               {"alpha", json::array()}};
  if (h.has_sh1) dec["sh1"] = orig["sh1"] = json::array();
  for (std::size_t i = 0; i < h.count; ++i) {
    dec["means"].push_back(vec(d.means[i]));
    dec["log_scales"].push_back(vec(d.log_scales[i]));
    dec["scales"].push_back(vec(d.log_scales[i].array().exp().matrix()));
    dec["rotations_wxyz"].push_back(vec(d.rotations[i]));
    dec["rgba"].push_back({d.rgba[i][0], d.rgba[i][1], d.rgba[i][2], d.rgba[i][3]});
    orig["means"].push_back(vec(g.means[i]));
    orig["log_scales"].push_back(vec(g.log_scales[i]));
    orig["rotations_wxyz"].push_back(vec(g.rotations[i].normalized()));
    const float* sh = g.sh_of(i);
    json rgb = json::array();
    for (int c = 0; c < 3; ++c)
      rgb.push_back(clamp01(rmgs::map::kShC0 * sh[c] + 0.5));
    orig["rgb"].push_back(rgb);
    orig["alpha"].push_back(sigmoid(g.opacity_logits[i]));
    if (h.has_sh1) {
      dec["sh1"].push_back(
          json(std::vector<float>(d.sh1.begin() + i * 9, d.sh1.begin() + (i + 1) * 9)));
      orig["sh1"].push_back(json(std::vector<float>(sh + 3, sh + 12)));
    }
  }
  t["decoded"] = dec;
  t["original"] = orig;
  const double lrange = double(h.log_scale_max) - h.log_scale_min;
  t["tolerances"] = {{"decoded",
                      {{"position_m", 1e-5},
                       {"log_scale", 1e-5},
                       {"scale_relative", 1e-5},
                       {"rotation", 1e-5},
                       {"rgba", 0},
                       {"sh1", 1e-6}}},
                     {"original",
                      {{"position_m", h.tile_size_m / 131070.0 + 4e-6},
                       {"log_scale", lrange / 510 + 1e-6},
                       {"rotation_angle_rad", 0.005},
                       {"colour", 0.5 / 255 + 1e-9},
                       {"sh1", h.sh1_scale / 254.0 + 1e-6}}}};
  return t;
}

void write_file(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << "cannot write " << p;
}

TEST(TileFixture, WritesFramesAndExpectedValuesForTheJsDecoder) {
  const fs::path dir = fixture_dir();
  fs::create_directories(dir);

  // Plain: a few random Gaussians plus hand-picked edge cases (saturated colour and alpha,
  // the identity and an all-equal quaternion, means on the tile's lower faces).
  const TileKey plain_key{-1, 2, 0};
  Gaussians plain = random_tile(plain_key, 8.0f, 5, 0, 21);
  plain.push_back({-8.0f, 16.0f, 0.0f}, {-1, -6, -3}, {1, 0, 0, 0}, 20.0f, {3.0f, -3.0f, 0.0f});
  plain.push_back({-0.5f, 23.5f, 7.5f}, {-2, -2, -2}, {0.5f, -0.5f, 0.5f, -0.5f}, -20.0f,
                  {0.0f, 1.0f, -1.0f});
  const Gaussians sh1 = random_tile({0, 0, -1}, 8.0f, 64, 1, 22);

  struct Case {
    std::string file;
    std::vector<std::uint8_t> frame;
    Gaussians g;
  };
  const std::vector<Case> cases = {
      {"tile_plain.bin", encode_tile(plain_key, 3, 8.0f, plain, {false}), plain},
      {"tile_sh1.bin", encode_tile({0, 0, -1}, 7, 8.0f, sh1, {true}), sh1},
      {"tile_empty.bin", empty_tile_frame({2, -3, 4}, 12, 8.0f), Gaussians(0)}};
  json root = {{"protocol_version", 1}, {"tiles", json::array()}};
  for (const Case& c : cases) {
    write_file(dir / c.file, c.frame);
    root["tiles"].push_back(tile_entry(c.file, c.frame, c.g));
  }
  std::ofstream(dir / "expected.json") << root.dump(1) << "\n";

  // Read back what was written: the files are the frames, the JSON parses, counts agree.
  std::ifstream in(dir / "expected.json");
  const json back = json::parse(in);
  ASSERT_EQ(back["tiles"].size(), 3u);
  EXPECT_EQ(back["tiles"][0]["header"]["count"], 7);
  EXPECT_EQ(back["tiles"][1]["header"]["flags"], 1);
  EXPECT_EQ(back["tiles"][1]["decoded"]["sh1"].size(), 64u);
  EXPECT_EQ(back["tiles"][2]["header"]["count"], 0);
  for (const Case& c : cases)
    EXPECT_EQ(fs::file_size(dir / c.file), c.frame.size()) << c.file;
  std::printf("viewer fixture written to %s\n", dir.c_str());
}

}  // namespace
