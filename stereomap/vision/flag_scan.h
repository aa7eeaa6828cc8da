#pragma once
// Internal helper of the strip-wise stages: a vectorisable loop marks columns in a byte array,
// and only the marked ones get the scalar work.

#include <bit>
#include <cstdint>
#include <cstring>

namespace stereomap::vision::detail {

/// Calls f(i) for every i in [0, n) with flags[i] != 0, in increasing order. The flags are read
/// eight at a time, so a row of a strip with no or few marks costs a few instructions.
template <typename F>
inline void for_each_flag(const std::uint8_t* flags, int n, F&& f) {
  int base = 0;
  if constexpr (std::endian::native == std::endian::little) {
    for (; base + 8 <= n; base += 8) {
      std::uint64_t word;
      std::memcpy(&word, flags + base, 8);
      while (word != 0) {
        const int byte = std::countr_zero(word) / 8;
        f(base + byte);
        word &= ~(std::uint64_t{0xFF} << (8 * byte));
      }
    }
  }
  for (int i = base; i < n; ++i) {
    if (flags[i] != 0) f(i);
  }
}

}  // namespace stereomap::vision::detail
