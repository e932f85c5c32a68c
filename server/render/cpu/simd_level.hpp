// Which vector instruction set the CPU rasterizer's float pixel kernels use. Chosen once
// at run time from what the CPU supports (the binary stays portable), overridable by the
// environment variable RMGS_RASTER_SIMD=portable|avx2|avx512 or, for tests and benchmarks,
// by set_simd_level(). The double (reference) path always runs the portable loops.
#pragma once

#include <string>
#include <vector>

namespace rmgs::render::cpu {

enum class SimdLevel {
  kPortable,  // plain C++ loops (what the double path runs)
  kAvx2,      // 8 pixels per vector, AVX2 + FMA
  kAvx512,    // 16 pixels per vector, AVX-512 F/DQ/BW/VL + FMA
};

// "portable", "avx2" or "avx512".
const char* simd_level_name(SimdLevel level);

// The levels this CPU can run, portable first.
std::vector<SimdLevel> supported_simd_levels();

// The level the kernels use now: set_simd_level()'s, else RMGS_RASTER_SIMD's, else the
// best supported. Throws std::runtime_error naming the variable when RMGS_RASTER_SIMD
// is unknown or asks for a level this CPU lacks.
SimdLevel simd_level();

// Forces `level` for every later render in this process (not thread-safe against renders
// in flight). Throws std::invalid_argument when this CPU cannot run it.
void set_simd_level(SimdLevel level);

}  // namespace rmgs::render::cpu
