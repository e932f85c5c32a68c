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

// Lane masks, M, for the pixel kernels' hot loops. AVX-512 keeps them in its mask
// registers (__mmask16) and blends and compresses under them directly (written with vector
// comparisons instead, GCC converts between vector and mask registers at nearly every
// use). AVX2 has no mask registers: there M is the comparison's vector (all ones or zero
// per lane). Float comparisons are ordered (false on NaN) unless named "not" (ngt:
// !(a > b), true on NaN).
#if RMGS_SIMD_WIDE
using M = __mmask16;
RMGS_SIMD_INLINE __m512 ps(F v) {
  return reinterpret_cast<__m512>(v);
}
RMGS_SIMD_INLINE __m512i si(I v) {
  return reinterpret_cast<__m512i>(v);
}
RMGS_SIMD_INLINE M m_lt(F a, F b) {
  return _mm512_cmp_ps_mask(ps(a), ps(b), _CMP_LT_OQ);
}
RMGS_SIMD_INLINE M m_ngt(F a, F b) {
  return _mm512_cmp_ps_mask(ps(a), ps(b), _CMP_NGT_UQ);
}
RMGS_SIMD_INLINE M m_nlt(F a, F b) {
  return _mm512_cmp_ps_mask(ps(a), ps(b), _CMP_NLT_UQ);
}
RMGS_SIMD_INLINE M m_lt(I a, I b) {
  return _mm512_cmplt_epi32_mask(si(a), si(b));
}
RMGS_SIMD_INLINE M m_ge(I a, I b) {
  return _mm512_cmpge_epi32_mask(si(a), si(b));
}
RMGS_SIMD_INLINE M m_gt(I a, I b) {
  return _mm512_cmpgt_epi32_mask(si(a), si(b));
}
RMGS_SIMD_INLINE M m_and(M a, M b) {
  return _kand_mask16(a, b);
}
RMGS_SIMD_INLINE M m_andnot(M a, M b) {
  return _kandn_mask16(a, b);
}  // ~a & b
RMGS_SIMD_INLINE M m_or(M a, M b) {
  return _kor_mask16(a, b);
}
RMGS_SIMD_INLINE unsigned m_bits(M m) {
  return _cvtmask16_u32(m);
}
RMGS_SIMD_INLINE bool m_any(M m) {
  return m != 0;
}
RMGS_SIMD_INLINE F m_sel(M m, F a, F b) {  // m ? a : b
  return reinterpret_cast<F>(_mm512_mask_blend_ps(m, ps(b), ps(a)));
}
RMGS_SIMD_INLINE I m_sel(M m, I a, I b) {
  return reinterpret_cast<I>(_mm512_mask_blend_epi32(m, si(b), si(a)));
}
RMGS_SIMD_INLINE F m_zero(M m, F a) {  // m ? a : 0
  return reinterpret_cast<F>(_mm512_maskz_mov_ps(m, ps(a)));
}
RMGS_SIMD_INLINE I m_inc(M m, I a) {  // m ? a + 1 : a
  return reinterpret_cast<I>(_mm512_mask_sub_epi32(si(a), m, si(a), _mm512_set1_epi32(-1)));
}
#else
using M = I;
RMGS_SIMD_INLINE M m_lt(F a, F b) {
  return a < b;
}
RMGS_SIMD_INLINE M m_ngt(F a, F b) {
  return ~(a > b);
}
RMGS_SIMD_INLINE M m_nlt(F a, F b) {
  return ~(a < b);
}
RMGS_SIMD_INLINE M m_lt(I a, I b) {
  return a < b;
}
RMGS_SIMD_INLINE M m_ge(I a, I b) {
  return a >= b;
}
RMGS_SIMD_INLINE M m_gt(I a, I b) {
  return a > b;
}
RMGS_SIMD_INLINE M m_and(M a, M b) {
  return a & b;
}
RMGS_SIMD_INLINE M m_andnot(M a, M b) {
  return ~a & b;
}
RMGS_SIMD_INLINE M m_or(M a, M b) {
  return a | b;
}
RMGS_SIMD_INLINE unsigned m_bits(M m) {
  return bits(m);
}
RMGS_SIMD_INLINE bool m_any(M m) {
  return any(m);
}
RMGS_SIMD_INLINE F m_sel(M m, F a, F b) {
  return m ? a : b;
}
RMGS_SIMD_INLINE I m_sel(M m, I a, I b) {
  return m ? a : b;
}
RMGS_SIMD_INLINE F m_zero(M m, F a) {
  return m ? a : F{};
}
RMGS_SIMD_INLINE I m_inc(M m, I a) {
  return a - m;
}
#endif

// Writes the lanes of v that m selects, in lane order, to dst[0, count) and returns count.
// Writes all kLanes values: dst must have room for them (those past count are garbage).
#if RMGS_SIMD_WIDE
RMGS_SIMD_INLINE int compress_store(std::int32_t* dst, I v, M m) {
  // The register form: compressing straight to memory is microcoded and slow on Zen 4.
  _mm512_storeu_si512(dst, _mm512_maskz_compress_epi32(m, si(v)));
  return __builtin_popcount(m);
}
#else
// For each 8-bit selection, the permutation that moves the selected lanes to the front.
struct CompressTable {
  std::int32_t index[256][8];
  constexpr CompressTable() : index{} {
    for (int bits = 0; bits < 256; ++bits)
      for (int l = 0, n = 0; l < 8; ++l)
        if (bits >> l & 1) index[bits][n++] = l;
  }
};
inline constexpr CompressTable kCompressTable{};
RMGS_SIMD_INLINE int compress_store(std::int32_t* dst, I v, M m) {
  const unsigned bits = m_bits(m);
  const __m256i index =
      _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kCompressTable.index[bits]));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst),
                      _mm256_permutevar8x32_epi32(reinterpret_cast<__m256i>(v), index));
  return __builtin_popcount(bits);
}
#endif

template <class V>
RMGS_SIMD_INLINE V min_v(V a, V b) {
  return sel(a < b, a, b);
}
template <class V>
RMGS_SIMD_INLINE V max_v(V a, V b) {
  return sel(a > b, a, b);
}

// e^x for x in [-87, 88], built for a short dependency chain, which is what bounds the
// pixel loops: one fused reduction step (x - n ln 2 rounds once, so its error is n times
// that of the float ln 2, < 3e-7 relative at |n| = 127) and Cephes' degree-5 polynomial
// by Estrin's scheme; relative error < 4e-7. (detail::exp_fast is the scalar loops'.)
template <class V = F>  // a template only so that `if constexpr` drops the other branch
RMGS_SIMD_INLINE V exp_core(V x) {
  static_assert(sizeof(V) == sizeof(F), "lane type");
  const F t = x * 1.44269504f + 12582912.f;  // 1.5 2^23 + n, n = round(x / ln 2)
  const F n = t - 12582912.f;
  const F r = x - n * 0.693147181f;
  const F r2 = r * r;
  const F a = r * 1.6666665459e-1f + 5.0000001201e-1f;
  const F b = r * 8.3334519073e-3f + 4.1665795894e-2f;
  const F c = r * 1.9875691500e-4f + 1.3981999507e-3f;
  const F q = a + r2 * (b + r2 * c);
  const F e = (r + 1.f) + r2 * q;
  if constexpr (sizeof(V) == 64) {
    const __m512 v = reinterpret_cast<__m512>(e);
    return reinterpret_cast<V>(_mm512_mask_scalef_ps(v, 0xffff, v, reinterpret_cast<__m512>(n)));
  } else {
    I bits;
    std::memcpy(&bits, &t, sizeof bits);  // the low mantissa bits of t hold n
    const I pow2 = (bits + (127 - 0x4B400000)) << 23;
    F scale;
    std::memcpy(&scale, &pow2, sizeof scale);
    return e * scale;
  }
}
// e^x lane-wise, clamped to [-87, 88] like detail::exp_fast.
RMGS_SIMD_INLINE F exp_v(F x) {
  return exp_core(min_v(max_v(x, splat<F>(-87.f)), splat<F>(88.f)));
}
// The same for the pixel kernels' falloff exponents, which are used only where <= 0: one
// clamp instead of two (lanes above 88 give garbage that the kernels mask out).
RMGS_SIMD_INLINE F exp_nonpositive(F x) {
  return exp_core(max_v(x, splat<F>(-87.f)));
}

// The falloff exponent of composite.hpp's power_at for pixels dx, dy (ccdd = cc dy²).
// Both passes use this one expression, so the forward and backward kernels agree bit for
// bit on which pixels a splat reaches.
RMGS_SIMD_INLINE F power_row(F ca, F cb, F dx, F dy, F ccdd) {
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

// Vectors of two half-vectors at p + o0 and p + o1 (lanes [0, kLanes/2) and the rest):
// the pixel blocks of two half rows. Contiguous (o1 = o0 + kLanes/2) they are one vector.
template <class V, class S>
RMGS_SIMD_INLINE V load_halves(const S* p, int o0, int o1) {
#if RMGS_SIMD_WIDE
  // Two masked loads, the second shifted so its lanes 8-15 read p[o1, o1 + 8) (o1 >= 8).
  const __m512i lo = _mm512_maskz_loadu_epi32(0x00ff, p + o0);
  return reinterpret_cast<V>(_mm512_mask_loadu_epi32(lo, 0xff00, p + o1 - kLanes / 2));
#else
  (void)o1;
  return load<V>(p + o0);
#endif
}
template <class V, class S>
RMGS_SIMD_INLINE void store_halves(S* p, int o0, int o1, V v) {
#if RMGS_SIMD_WIDE
  const __m512i w = reinterpret_cast<__m512i>(v);
  _mm512_mask_storeu_epi32(p + o0, 0x00ff, w);
  _mm512_mask_storeu_epi32(p + o1 - kLanes / 2, 0xff00, w);
#else
  (void)o1;
  store(p + o0, v);
#endif
}

// A block's vector: two halves (load_halves) when Paired, else one at p + o0.
template <bool Paired, class V, class S>
RMGS_SIMD_INLINE V load_block(const S* p, int o0, int o1) {
  if constexpr (Paired)
    return load_halves<V>(p, o0, o1);
  else
    return load<V>(p + o0);
}
template <bool Paired, class V, class S>
RMGS_SIMD_INLINE void store_block(S* p, int o0, int o1, V v) {
  if constexpr (Paired)
    store_halves(p, o0, o1, v);
  else
    store(p + o0, v);
}

// dst[k] = the lane sum of acc[k], k < 10, by a shuffle tree over all ten at once (about a
// fifth of the instructions of ten separate sums); a fixed order on every call.
template <class V>
RMGS_SIMD_INLINE void hsum10(const V (&acc)[10], float* dst) {
  const V zero{};
  const auto fold = [](V a, V b, I lo, I hi) RMGS_SIMD_LAMBDA {
    return __builtin_shuffle(a, b, lo) + __builtin_shuffle(a, b, hi);
  };
  alignas(64) float out[32];
  if constexpr (sizeof(V) == 64) {
    // 16 partials per sum → 8 → 4 → 2 → 1; each step packs two vectors into one.
    const I lo1 = {0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23};
    const I hi1 = {8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31};
    const I lo2 = {0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27};
    const I hi2 = {4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23, 28, 29, 30, 31};
    const I lo3 = {0, 1, 4, 5, 8, 9, 12, 13, 16, 17, 20, 21, 24, 25, 28, 29};
    const I hi3 = {2, 3, 6, 7, 10, 11, 14, 15, 18, 19, 22, 23, 26, 27, 30, 31};
    const I lo4 = {0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30};
    const I hi4 = {1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31};
    V t[5];
    for (int p = 0; p < 5; ++p)
      t[p] = fold(acc[2 * p], acc[2 * p + 1], lo1, hi1);
    const V u0 = fold(t[0], t[1], lo2, hi2), u1 = fold(t[2], t[3], lo2, hi2),
            u2 = fold(t[4], zero, lo2, hi2);
    const V v0 = fold(u0, u1, lo3, hi3), v1 = fold(u2, zero, lo3, hi3);
    store(out, fold(v0, v1, lo4, hi4));
  } else {
    // 8 partials per sum → 4 → 2 → 1: sums 0-7 in one vector, 8-9 in a second.
    const I lo1 = {0, 1, 2, 3, 8, 9, 10, 11}, hi1 = {4, 5, 6, 7, 12, 13, 14, 15};
    const I lo2 = {0, 1, 4, 5, 8, 9, 12, 13}, hi2 = {2, 3, 6, 7, 10, 11, 14, 15};
    const I lo3 = {0, 2, 4, 6, 8, 10, 12, 14}, hi3 = {1, 3, 5, 7, 9, 11, 13, 15};
    V t[5];
    for (int p = 0; p < 5; ++p)
      t[p] = fold(acc[2 * p], acc[2 * p + 1], lo1, hi1);
    const V u0 = fold(t[0], t[1], lo2, hi2), u1 = fold(t[2], t[3], lo2, hi2),
            u2 = fold(t[4], zero, lo2, hi2);
    store(out, fold(u0, u1, lo3, hi3));
    store(out + 8, fold(u2, zero, lo3, hi3));
  }
  std::memcpy(dst, out, 10 * sizeof(float));
}
