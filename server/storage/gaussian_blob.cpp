#include "storage/gaussian_blob.hpp"
#include "storage/byte_io.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "core/error.hpp"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "gaussian_blob.cpp writes little-endian headers and assumes a little-endian host"
#endif

namespace rmgs::storage {
namespace {

constexpr char kMagic[4] = {'R', 'G', 'S', 'B'};
constexpr std::uint8_t kFlagShuffled = 1;
// A blob never holds more than this many Gaussians (a sanity bound on a corrupt count).
constexpr std::uint64_t kMaxCount = std::uint64_t(1) << 32;

static_assert(sizeof(map::Gaussians::Vec3) == 3 * sizeof(float));
static_assert(sizeof(map::Gaussians::Vec4) == 4 * sizeof(float));

void check_finite(const map::Gaussians& g) {
  const auto bad = [](const float* p, std::size_t n) {
    for (std::size_t j = 0; j < n; ++j)
      if (!std::isfinite(p[j])) return true;
    return false;
  };
  const std::size_t k = static_cast<std::size_t>(g.sh_coeffs()) * 3;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const char* field = bad(g.means[i].data(), 3)        ? "mean"
                        : bad(g.log_scales[i].data(), 3) ? "log_scale"
                        : bad(g.rotations[i].data(), 4)  ? "rotation"
                        : bad(&g.opacity_logits[i], 1)   ? "opacity_logit"
                        : bad(g.sh.data() + i * k, k)    ? "sh"
                                                         : nullptr;
    if (field)
      throw std::invalid_argument("Gaussian " + std::to_string(i) + " has a non-finite " + field);
  }
}

}  // namespace

std::vector<std::uint8_t> encode_gaussian_blob(const map::Gaussians& g, int zstd_level) {
  if (g.sh_degree < 0 || g.sh_degree > map::kMaxShDegree)
    throw std::invalid_argument("Gaussians: SH degree " + std::to_string(g.sh_degree) +
                                " outside 0..3");
  g.check_consistent();
  check_finite(g);
  const std::size_t n = g.size();
  const std::size_t k = static_cast<std::size_t>(g.sh_coeffs()) * 3;
  std::vector<float> raw;
  raw.reserve(n * floats_per_gaussian(g.sh_degree));
  const auto append = [&](const float* p, std::size_t count) {
    raw.insert(raw.end(), p, p + count);
  };
  if (n) {
    append(g.means[0].data(), 3 * n);
    append(g.log_scales[0].data(), 3 * n);
    append(g.rotations[0].data(), 4 * n);
    append(g.opacity_logits.data(), n);
    append(g.sh.data(), k * n);
  }
  const std::vector<std::uint8_t> z = compress_floats(raw.data(), raw.size(), zstd_level);
  std::vector<std::uint8_t> blob(kGaussianBlobHeaderBytes + z.size());
  std::memcpy(blob.data(), kMagic, 4);
  put_bytes<std::uint16_t>(blob.data() + 4, kGaussianBlobVersion);
  blob[6] = static_cast<std::uint8_t>(g.sh_degree);
  blob[7] = kFlagShuffled;
  put_bytes<std::uint64_t>(blob.data() + 8, n);
  put_bytes<std::uint64_t>(blob.data() + 16, z.size());
  std::memcpy(blob.data() + kGaussianBlobHeaderBytes, z.data(), z.size());
  return blob;
}

GaussianBlobInfo inspect_gaussian_blob(const std::uint8_t* data, std::size_t bytes) {
  if (bytes < kGaussianBlobHeaderBytes)
    throw core::InputError("Gaussian blob of " + std::to_string(bytes) +
                           " bytes is shorter than its 24-byte header");
  if (std::memcmp(data, kMagic, 4) != 0) throw core::InputError("not a Gaussian blob (bad magic)");
  GaussianBlobInfo info;
  info.version = get_bytes<std::uint16_t>(data + 4);
  if (info.version != 1)
    throw core::InputError("Gaussian blob format version " + std::to_string(info.version) +
                           ", this build reads version 1");
  info.sh_degree = data[6];
  if (info.sh_degree > map::kMaxShDegree)
    throw core::InputError("Gaussian blob SH degree " + std::to_string(info.sh_degree) +
                           " outside 0..3");
  if (data[7] != kFlagShuffled)
    throw core::InputError("Gaussian blob has unknown flags " + std::to_string(data[7]));
  info.count = get_bytes<std::uint64_t>(data + 8);
  if (info.count > kMaxCount)
    throw core::InputError("Gaussian blob count " + std::to_string(info.count) + " is implausible");
  info.compressed_bytes = get_bytes<std::uint64_t>(data + 16);
  if (info.compressed_bytes != bytes - kGaussianBlobHeaderBytes)
    throw core::InputError("Gaussian blob header records " + std::to_string(info.compressed_bytes) +
                           " compressed bytes, the blob holds " +
                           std::to_string(bytes - kGaussianBlobHeaderBytes));
  return info;
}

map::Gaussians decode_gaussian_blob(const std::uint8_t* data, std::size_t bytes) {
  const GaussianBlobInfo info = inspect_gaussian_blob(data, bytes);
  const std::size_t n = info.count;
  const std::size_t per = floats_per_gaussian(info.sh_degree);
  const std::vector<float> raw =
      decompress_floats(data + kGaussianBlobHeaderBytes, info.compressed_bytes, n * per);
  map::Gaussians g(info.sh_degree);
  g.resize(n);
  const std::size_t k = static_cast<std::size_t>(g.sh_coeffs()) * 3;
  if (n) {
    const float* p = raw.data();
    std::memcpy(g.means[0].data(), p, 3 * n * sizeof(float));
    p += 3 * n;
    std::memcpy(g.log_scales[0].data(), p, 3 * n * sizeof(float));
    p += 3 * n;
    std::memcpy(g.rotations[0].data(), p, 4 * n * sizeof(float));
    p += 4 * n;
    std::memcpy(g.opacity_logits.data(), p, n * sizeof(float));
    p += n;
    std::memcpy(g.sh.data(), p, k * n * sizeof(float));
  }
  try {
    check_finite(g);
  } catch (const std::invalid_argument& e) {
    throw core::InputError(e.what());
  }
  return g;
}

}  // namespace rmgs::storage
