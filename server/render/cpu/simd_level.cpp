#include "render/cpu/simd_level.hpp"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <stdexcept>

namespace rmgs::render::cpu {
namespace {

bool cpu_can(SimdLevel level) {
  switch (level) {
    case SimdLevel::kPortable:
      return true;
#if defined(__x86_64__) || defined(__i386__)
    case SimdLevel::kAvx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
             __builtin_cpu_supports("popcnt");
    case SimdLevel::kAvx512:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
             __builtin_cpu_supports("popcnt") && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl");
#endif
    default:
      return false;
  }
}

SimdLevel from_environment() {
  const std::vector<SimdLevel> ok = supported_simd_levels();
  const char* env = std::getenv("RMGS_RASTER_SIMD");
  if (!env || !*env) return ok.back();
  const std::string want = env;
  for (SimdLevel l : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512})
    if (want == simd_level_name(l)) {
      if (std::find(ok.begin(), ok.end(), l) == ok.end())
        throw std::runtime_error("RMGS_RASTER_SIMD=" + want + ": this CPU cannot run it");
      return l;
    }
  throw std::runtime_error("RMGS_RASTER_SIMD=" + want +
                           ": unknown (expected portable, avx2 or avx512)");
}

constexpr int kUnset = -1;
std::atomic<int> g_forced{kUnset};

}  // namespace

const char* simd_level_name(SimdLevel level) {
  switch (level) {
    case SimdLevel::kAvx2:
      return "avx2";
    case SimdLevel::kAvx512:
      return "avx512";
    default:
      return "portable";
  }
}

std::vector<SimdLevel> supported_simd_levels() {
  std::vector<SimdLevel> out;
  for (SimdLevel l : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512})
    if (cpu_can(l)) out.push_back(l);
  return out;
}

SimdLevel simd_level() {
  const int forced = g_forced.load(std::memory_order_relaxed);
  if (forced != kUnset) return static_cast<SimdLevel>(forced);
  static const SimdLevel chosen = from_environment();
  return chosen;
}

void set_simd_level(SimdLevel level) {
  if (!cpu_can(level))
    throw std::invalid_argument(std::string("set_simd_level: this CPU cannot run ") +
                                simd_level_name(level));
  g_forced.store(static_cast<int>(level), std::memory_order_relaxed);
}

}  // namespace rmgs::render::cpu
