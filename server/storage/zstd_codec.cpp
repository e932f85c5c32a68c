#include "storage/zstd_codec.hpp"

#include <zstd.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "core/error.hpp"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "zstd_codec.cpp stores float32 in host order and assumes a little-endian host"
#endif

namespace rmgs::storage {

std::vector<std::uint8_t> zstd_compress(const void* data, std::size_t bytes, int level) {
  if (level < ZSTD_minCLevel() || level > ZSTD_maxCLevel())
    throw std::invalid_argument("zstd level " + std::to_string(level) + " outside [" +
                                std::to_string(ZSTD_minCLevel()) + ", " +
                                std::to_string(ZSTD_maxCLevel()) + "]");
  std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> ctx(ZSTD_createCCtx(), ZSTD_freeCCtx);
  if (!ctx) throw std::runtime_error("zstd: cannot create a compression context");
  ZSTD_CCtx_setParameter(ctx.get(), ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(ctx.get(), ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(ctx.get(), ZSTD_c_contentSizeFlag, 1);
  std::vector<std::uint8_t> out(ZSTD_compressBound(bytes));
  const std::size_t n = ZSTD_compress2(ctx.get(), out.data(), out.size(), data, bytes);
  if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

std::vector<std::uint8_t> zstd_decompress(const std::uint8_t* data, std::size_t bytes,
                                          std::size_t expected_bytes) {
  const unsigned long long size = ZSTD_getFrameContentSize(data, bytes);
  if (size == ZSTD_CONTENTSIZE_ERROR) throw core::InputError("not a zstd frame");
  if (size == ZSTD_CONTENTSIZE_UNKNOWN)
    throw core::InputError("zstd frame does not record its size");
  if (size != expected_bytes)
    throw core::InputError("zstd frame holds " + std::to_string(size) + " bytes, expected " +
                           std::to_string(expected_bytes));
  const std::size_t frame = ZSTD_findFrameCompressedSize(data, bytes);
  if (ZSTD_isError(frame))
    throw core::InputError(std::string("damaged zstd frame: ") + ZSTD_getErrorName(frame));
  if (frame != bytes)
    throw core::InputError(std::to_string(bytes - frame) + " stray bytes after the zstd frame");
  std::vector<std::uint8_t> out(expected_bytes);
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), data, bytes);
  if (ZSTD_isError(n))
    throw core::InputError(std::string("damaged zstd data: ") + ZSTD_getErrorName(n));
  if (n != expected_bytes)
    throw core::InputError("zstd data decompressed to " + std::to_string(n) + " bytes, expected " +
                           std::to_string(expected_bytes));
  return out;
}

void shuffle_bytes(const std::uint8_t* in, std::size_t count, std::size_t width,
                   std::uint8_t* out) {
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t b = 0; b < width; ++b)
      out[b * count + i] = in[i * width + b];
}

void unshuffle_bytes(const std::uint8_t* in, std::size_t count, std::size_t width,
                     std::uint8_t* out) {
  for (std::size_t b = 0; b < width; ++b)
    for (std::size_t i = 0; i < count; ++i)
      out[i * width + b] = in[b * count + i];
}

std::vector<std::uint8_t> compress_floats(const float* values, std::size_t count, int level) {
  std::vector<std::uint8_t> shuffled(count * sizeof(float));
  shuffle_bytes(reinterpret_cast<const std::uint8_t*>(values), count, sizeof(float),
                shuffled.data());
  return zstd_compress(shuffled.data(), shuffled.size(), level);
}

std::vector<float> decompress_floats(const std::uint8_t* data, std::size_t bytes,
                                     std::size_t count) {
  const std::vector<std::uint8_t> shuffled = zstd_decompress(data, bytes, count * sizeof(float));
  std::vector<float> out(count);
  unshuffle_bytes(shuffled.data(), count, sizeof(float),
                  reinterpret_cast<std::uint8_t*>(out.data()));
  return out;
}

}  // namespace rmgs::storage
