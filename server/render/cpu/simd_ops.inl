// Internal to the CPU rasterizer: the vector helpers of one instruction set (simd.hpp says
// how the kernels are built). Included inside a namespace that declares F (the float
// vector), I (the int32 vector of as many lanes) and kLanes, under `#pragma GCC target`
// for that instruction set. No include guard: included once per instruction set.

static_assert(sizeof(F) == sizeof(float) * kLanes && sizeof(I) == sizeof(F), "lane types");

template <class V, class S>
RMGS_SIMD_INLINE V load(const S* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class V, class S>
RMGS_SIMD_INLINE void store(S* p, V v) {
  std::memcpy(p, &v, sizeof v);
}
template <class V, class S>
RMGS_SIMD_INLINE V splat(S x) {
  return V{} + x;
}
// Lane indices 0, 1, ..., kLanes - 1.
RMGS_SIMD_INLINE I iotai() {
  static constexpr std::int32_t k[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  return load<I>(k);
}
RMGS_SIMD_INLINE F iota() {
  return __builtin_convertvector(iotai(), F);
}

// Lane-wise m ? a : b with m a comparison result (all ones or zero per lane).
template <class M, class V>
RMGS_SIMD_INLINE V sel(M m, V a, V b) {
  return m ? a : b;
}
template <class M, class V>
RMGS_SIMD_INLINE V and_zero(M m, V a) {
  return m ? a : V{};
}

// Bit l set where lane l of the comparison result m is set.
template <class M>
RMGS_SIMD_INLINE unsigned bits(M m) {
  if constexpr (sizeof(M) == 64) {
    const __m512i v = reinterpret_cast<__m512i>(m);
    return _mm512_test_epi32_mask(v, v);
  } else {
    return static_cast<unsigned>(_mm256_movemask_ps(reinterpret_cast<__m256>(m)));
  }
}
template <class M>
RMGS_SIMD_INLINE bool any(M m) {
  if constexpr (sizeof(M) == 64) {
    return bits(m) != 0;
  } else {
    const __m256i v = reinterpret_cast<__m256i>(m);
    return !_mm256_testz_si256(v, v);
  }
}

// Lane sum in a fixed (pairwise) order; 16 lanes fold their halves first.
template <class V>
RMGS_SIMD_INLINE float hsum(V v) {
  detail::simd::f8 s;
  if constexpr (sizeof(V) == 64) {
    detail::simd::f8 hi;
    std::memcpy(&s, &v, sizeof s);
    std::memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof s, sizeof hi);
    s += hi;
  } else {
    s = v;
  }
  return ((s[0] + s[4]) + (s[2] + s[6])) + ((s[1] + s[5]) + (s[3] + s[7]));
}

// Lane-wise detail::exp_fast(float): the same polynomial (evaluated with FMAs here).
RMGS_SIMD_INLINE F exp_v(F x) {
  x = sel(x < -87.f, splat<F>(-87.f), sel(x > 88.f, splat<F>(88.f), x));
  const F n = (x * 1.44269504f + 12582912.f) - 12582912.f;
  const F r = (x - n * 0.693359375f) + n * 2.12194440e-4f;
  F p = splat<F>(1.f / 720.f);
  p = p * r + 1.f / 120.f;
  p = p * r + 1.f / 24.f;
  p = p * r + 1.f / 6.f;
  p = p * r + 0.5f;
  p = p * r + 1.f;
  p = p * r + 1.f;
  const I pow2 = (__builtin_convertvector(n, I) + 127) << 23;
  F scale;
  std::memcpy(&scale, &pow2, sizeof scale);
  return p * scale;
}

// The falloff exponent of composite.hpp's power_at for the pixels dx of one row dy
// (ccdd = cc dy², as a scalar). Both passes use this one expression, so the forward and
// backward kernels agree bit for bit on which pixels a splat reaches.
RMGS_SIMD_INLINE F power_row(F ca, F cb, F dx, F dy, float ccdd) {
  return -0.5f * (ca * dx * dx + ccdd) - cb * dx * dy;
}

template <class V>
RMGS_SIMD_INLINE V sqrt_v(V x) {
  if constexpr (sizeof(V) == 64)
    // The masked forms: the plain ones read an "undefined" vector GCC 12 warns about.
    return reinterpret_cast<V>(
        _mm512_mask_sqrt_ps(reinterpret_cast<__m512>(x), 0xffff, reinterpret_cast<__m512>(x)));
  else
    return reinterpret_cast<V>(_mm256_sqrt_ps(reinterpret_cast<__m256>(x)));
}
template <class V>
RMGS_SIMD_INLINE V ceil_v(V x) {
  if constexpr (sizeof(V) == 64)
    return reinterpret_cast<V>(
        _mm512_mask_roundscale_ps(reinterpret_cast<__m512>(x), 0xffff, reinterpret_cast<__m512>(x),
                                  _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC));
  else
    return reinterpret_cast<V>(_mm256_ceil_ps(reinterpret_cast<__m256>(x)));
}
template <class V>
RMGS_SIMD_INLINE V min_v(V a, V b) {
  return sel(a < b, a, b);
}
template <class V>
RMGS_SIMD_INLINE V max_v(V a, V b) {
  return sel(a > b, a, b);
}

// Natural log for x > 0 (normal floats), relative error ~1e-7: x = m 2^e with m in
// [sqrt(1/2), sqrt(2)), then the Cephes polynomial in m - 1. Other x: unspecified.
RMGS_SIMD_INLINE F log_v(F x) {
  I b;
  std::memcpy(&b, &x, sizeof b);
  I e = ((b >> 23) & 0xff) - 126;
  b = (b & 0x007fffff) | 0x3f000000;  // mantissa in [0.5, 1)
  F m;
  std::memcpy(&m, &b, sizeof m);
  const I small = m < 0.70710678f;
  e = sel(small, e - 1, e);
  m = sel(small, m + m, m) - 1.f;
  const F fe = __builtin_convertvector(e, F);
  const F z = m * m;
  F p = splat<F>(7.0376836292e-2f);
  p = p * m - 1.1514610310e-1f;
  p = p * m + 1.1676998740e-1f;
  p = p * m - 1.2420140846e-1f;
  p = p * m + 1.4249322787e-1f;
  p = p * m - 1.6668057665e-1f;
  p = p * m + 2.0000714765e-1f;
  p = p * m - 2.4999993993e-1f;
  p = p * m + 3.3333331174e-1f;
  F y = p * m * z;
  y += fe * -2.12194440e-4f;
  y -= 0.5f * z;
  return m + y + fe * 0.693359375f;
}
