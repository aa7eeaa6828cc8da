#pragma once
// Splits one fuzz input into several files' bytes by the rule of libFuzzer's
// FuzzedDataProvider::ConsumeRandomLengthString, so that the seeds written for it keep their
// meaning: a backslash followed by any byte other than a backslash ends a part (both bytes are
// used up), `\\` stands for one backslash, and the end of the input ends the last part. Written
// here, rather than including <fuzzer/FuzzedDataProvider.h>, so that the harnesses build with
// GCC too (the replay driver in the sanitizer build, fuzz/replay_main.cpp).

#include <cstddef>
#include <cstdint>
#include <string>

namespace stereomap::fuzz {

class InputParts {
 public:
  InputParts(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  /// The next part: bytes up to the first `\` + other byte, or to the end.
  std::string next() {
    std::string part;
    while (pos_ < size_) {
      char c = static_cast<char>(data_[pos_++]);
      if (c == '\\' && pos_ < size_) {
        c = static_cast<char>(data_[pos_++]);
        if (c != '\\') break;
      }
      part += c;
    }
    return part;
  }

  /// Everything not yet used, as it is (no escapes).
  std::string rest() {
    std::string part(reinterpret_cast<const char*>(data_) + pos_, size_ - pos_);
    pos_ = size_;
    return part;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace stereomap::fuzz
