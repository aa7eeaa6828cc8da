// The vector path step of the semi-global matcher, included by semi_global.cpp inside a
// namespace compiled for AVX2 (namespace avx2) and again, with STEREOMAP_SGM_STEPS_512 defined,
// for AVX-512BW (namespace avx512): there 32 levels a 512-bit vector while 32 are left, then the
// AVX2 step for the last 16 (n is a multiple of 16, so no masks), with 32 vector registers, so
// that the four paths' minima, jumps and running minima stay in registers. Not a header: it has
// no include guard, and it uses PathInput, SumMode and kPad from the including file.

// path_steps with AVX2 intrinsics, 16 levels a vector (n is a multiple of 16): the same
// arithmetic on the same 16-bit wrap-around values, so the same vectors, minima and sums. Unlike
// the compiler's version it needs no run-time alias checks, and reduces each minimum with one
// PHMINPOSUW.
[[gnu::always_inline]] inline __m256i load(const std::uint16_t* q) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(q));
}

[[gnu::always_inline]] inline __m256i load(const std::uint8_t* q) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(q));
}

[[gnu::always_inline]] inline __m256i bytes(int v) {
  return _mm256_set1_epi8(static_cast<char>(v));
}

// The smallest of 16 unsigned 16-bit lanes.
[[gnu::always_inline]] inline std::uint16_t smallest(__m256i x) {
  const __m128i half = _mm_min_epu16(_mm256_castsi256_si128(x), _mm256_extracti128_si256(x, 1));
  return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(half)) & 0xffff);
}

template <SumMode kSum, int K>
[[gnu::always_inline]] inline void path_steps(const std::uint8_t* c, const PathInput* in,
                                              std::uint16_t p1, std::uint16_t* sum,
                                              const std::uint16_t* base, int n,
                                              std::uint16_t* mins) {
  const __m256i vp1 = _mm256_set1_epi16(static_cast<short>(p1));
  __m256i vmin[K], vjump[K], lowest[K];
  for (int k = 0; k < K; ++k) {
    vmin[k] = _mm256_set1_epi16(static_cast<short>(in[k].prev_min));
    vjump[k] = _mm256_set1_epi16(static_cast<short>(in[k].prev_min + in[k].p2));
    lowest[k] = _mm256_set1_epi16(static_cast<short>(kPad));
  }
  int d = 0;
#if defined(STEREOMAP_SGM_STEPS_512)
  {
    const __m512i wp1 = _mm512_set1_epi16(static_cast<short>(p1));
    __m512i wmin[K], wjump[K], wlow[K];
    for (int k = 0; k < K; ++k) {
      wmin[k] = _mm512_set1_epi16(static_cast<short>(in[k].prev_min));
      wjump[k] = _mm512_set1_epi16(static_cast<short>(in[k].prev_min + in[k].p2));
      wlow[k] = _mm512_set1_epi16(static_cast<short>(kPad));
    }
    for (; d + 32 <= n; d += 32) {
      const __m512i cost = _mm512_cvtepu8_epi16(load(c + d));
      __m512i total = _mm512_setzero_si512();
      for (int k = 0; k < K; ++k) {
        const std::uint16_t* prev = in[k].prev + d;
        const __m512i slope = _mm512_add_epi16(
            _mm512_min_epu16(_mm512_loadu_si512(prev - 1), _mm512_loadu_si512(prev + 1)), wp1);
        const __m512i best =
            _mm512_min_epu16(_mm512_min_epu16(_mm512_loadu_si512(prev), wjump[k]), slope);
        const __m512i v = _mm512_sub_epi16(_mm512_add_epi16(cost, best), wmin[k]);
        _mm512_storeu_si512(in[k].cur + d, v);
        wlow[k] = _mm512_min_epu16(wlow[k], v);
        total = _mm512_add_epi16(total, v);
      }
      if constexpr (kSum == SumMode::kStore) _mm512_storeu_si512(sum + d, total);
      if constexpr (kSum == SumMode::kStream) {
        _mm256_stream_si256(reinterpret_cast<__m256i*>(sum + d),
                            _mm512_maskz_extracti64x4_epi64(0xff, total, 0));
        _mm256_stream_si256(reinterpret_cast<__m256i*>(sum + d + 16),
                            _mm512_maskz_extracti64x4_epi64(0xff, total, 1));
      }
      if constexpr (kSum == SumMode::kAddFrom) {
        _mm512_storeu_si512(sum + d, _mm512_add_epi16(_mm512_loadu_si512(base + d), total));
      }
    }
    // (Zero-masked extracts: GCC 12's plain ones and its cast trip -Wmaybe-uninitialized.)
    for (int k = 0; k < K; ++k) {
      lowest[k] = _mm256_min_epu16(_mm512_maskz_extracti64x4_epi64(0xff, wlow[k], 0),
                                   _mm512_maskz_extracti64x4_epi64(0xff, wlow[k], 1));
    }
  }
#endif
  for (; d < n; d += 16) {
    const __m256i cost =
        _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(c + d)));
    __m256i total = _mm256_setzero_si256();
    for (int k = 0; k < K; ++k) {
      const std::uint16_t* prev = in[k].prev + d;
      const __m256i slope = _mm256_add_epi16(_mm256_min_epu16(load(prev - 1), load(prev + 1)), vp1);
      const __m256i best = _mm256_min_epu16(_mm256_min_epu16(load(prev), vjump[k]), slope);
      const __m256i v = _mm256_sub_epi16(_mm256_add_epi16(cost, best), vmin[k]);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(in[k].cur + d), v);
      lowest[k] = _mm256_min_epu16(lowest[k], v);
      total = _mm256_add_epi16(total, v);
    }
    auto* out = reinterpret_cast<__m256i*>(sum + d);
    if constexpr (kSum == SumMode::kStore) _mm256_storeu_si256(out, total);
    if constexpr (kSum == SumMode::kStream) _mm256_stream_si256(out, total);
    if constexpr (kSum == SumMode::kAddFrom) {
      _mm256_storeu_si256(out, _mm256_add_epi16(load(base + d), total));
    }
  }
  for (int k = 0; k < K; ++k) mins[k] = smallest(lowest[k]);
}

