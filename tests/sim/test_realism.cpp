#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include <unistd.h>

#include "core/error.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/realism.hpp"

namespace rmgs::sim {
namespace {
namespace fs = std::filesystem;

std::uint64_t fnv1a(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : bytes)
    h = (h ^ c) * 0x100000001b3ull;
  return h;
}

TEST(Realism, ProfilesAreIdealTypicalHarsh) {
  EXPECT_TRUE(is_ideal(realism_profile("ideal")));
  EXPECT_TRUE(is_ideal(RealismProfile{}));
  RealismProfile typical = realism_profile("typical");
  RealismProfile harsh = realism_profile("harsh");
  EXPECT_FALSE(is_ideal(typical));
  EXPECT_THROW(realism_profile("realistic"), core::InputError);
  // Every option is on in typical, and harsh is never milder.
  for (const RealismKey& k : realism_keys()) {
    EXPECT_NE(k.field(typical), 0) << k.name;
    if (k.name == "camera.jpeg_quality")  // a lower quality is the harsher one
      EXPECT_LE(k.field(harsh), k.field(typical));
    else
      EXPECT_GE(std::abs(k.field(harsh)), std::abs(k.field(typical))) << k.name;
  }
}

TEST(Realism, KeysAreUniqueAndEachBelongsToAnEffect) {
  std::set<std::string> names;
  for (const RealismKey& k : realism_keys()) {
    EXPECT_TRUE(names.insert(k.name).second) << k.name;
    EXPECT_FALSE(k.unit.empty() || k.effect.empty() || k.what.empty()) << k.name;
  }
  // Effects are contiguous in the table (realism_effects lists each once).
  const auto effects = realism_effects();
  EXPECT_EQ(std::set<std::string>(effects.begin(), effects.end()).size(), effects.size());
}

TEST(Realism, SetChangesOneOptionAndRefusesUnknownOrNegative) {
  RealismProfile p = realism_profile("ideal");
  set_realism_key(p, "camera.exposure_time_ms", 8);
  EXPECT_EQ(p.camera.exposure_time_ms, 8);
  EXPECT_EQ(p.name, "custom");
  EXPECT_FALSE(is_ideal(p));
  EXPECT_THROW(set_realism_key(p, "camera.exposure_ms", 8), core::InputError);
  EXPECT_THROW(set_realism_key(p, "camera.exposure_time_ms", -1), core::InputError);
  EXPECT_THROW(set_realism_key(p, "camera.exposure_time_ms", NAN), core::InputError);
  set_realism_key(p, "lidar.body_max_elevation_deg", -25);  // below the horizon is valid
  EXPECT_EQ(p.lidar.body_max_elevation_deg, -25);
  set_realism_key(p, "calibration.camera_time_offset_ms", -5);  // a clock behind the IMU's
  EXPECT_EQ(p.calibration.camera_time_offset_ms, -5);
  EXPECT_THROW(set_realism_key(p, "calibration.lidar_imu_rotation_deg", -1), core::InputError);
}

TEST(Realism, OnlyEffectsKeepsTheirOptionsAndNothingElse) {
  const RealismProfile typical = realism_profile("typical");
  const RealismProfile p = only_effects(typical, {"lidar_imu_extrinsic"});
  EXPECT_EQ(p.calibration.lidar_imu_rotation_deg, typical.calibration.lidar_imu_rotation_deg);
  EXPECT_EQ(p.calibration.lidar_imu_translation_m, typical.calibration.lidar_imu_translation_m);
  RealismProfile rest = p;
  rest.calibration.lidar_imu_rotation_deg = rest.calibration.lidar_imu_translation_m = 0;
  EXPECT_TRUE(is_ideal(rest));
  EXPECT_THROW(only_effects(typical, {"lens_flare"}), core::InputError);
}

TEST(Realism, ManifestListsEveryOption) {
  const nlohmann::json j = realism_json(realism_profile("typical"));
  EXPECT_EQ(j.at("name"), "typical");
  for (const RealismKey& k : realism_keys())
    EXPECT_TRUE(j.contains(k.name)) << k.name;
}

// The ideal profile's files are the ones the generator wrote before profiles existed: these
// hashes (FNV-1a 64) are of the files rmgs-sim wrote at 0789a9b (`--preset small_loop
// --duration 3`), on an AMD EPYC with AVX-512. A change here changes every ideal dataset;
// make it only on purpose, and say so. The ground truth and the configs are analytic; the
// bag's LiDAR ranges (and the manifest's counts of them) come from Embree, which picks its
// kernels by the CPU's instruction set and need not agree in the last bit across sets, so
// those two are compared where the hashes were taken (AVX-512) and reported elsewhere.
TEST(Realism, IdealFilesAreUnchanged) {
  const fs::path dir =
      fs::path(RMGS_BINARY_DIR) / "test-sim-out" / (std::to_string(::getpid()) + "-ideal");
  fs::remove_all(dir);
  GeneratorOptions o;
  o.duration_s = 3.0;
  o.out_dir = dir.string();
  o.realism = realism_profile("ideal");
  generate_dataset(make_preset("small_loop"), o);
  struct Expected {
    const char* file;
    std::uint64_t hash;
    bool ray_cast;  // holds values Embree computed
  };
  const Expected expected[] = {
      {"small_loop.bag", 0xc2488ad8f0e1fe22ull, true},
      {"manifest.json", 0x1d46ceaee6e6b491ull, true},
      {"groundtruth.tum", 0x37e549c12c01f9fcull, false},
      {"sensors.yaml", 0x3a0a6062b45d583cull, false},
      {"dataset.yaml", 0x4e4e9a4fd2317ce2ull, false},
      {"held_out.txt", 0xd88419d310e608d7ull, false},
  };
  const bool same_kernels = __builtin_cpu_supports("avx512f");
  for (const Expected& e : expected) {
    if (e.ray_cast && !same_kernels) {
      std::cout << "[ note     ] " << e.file << " not compared: no AVX-512 here, Embree runs "
                << "other kernels than where the hash was taken\n";
      continue;
    }
    EXPECT_EQ(fnv1a(dir / e.file), e.hash) << e.file << " differs from the ideal generator's";
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rmgs::sim
