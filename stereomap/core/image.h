#pragma once
// Plain 2D images for the hot loops: an owning Image<T> and a non-owning ImageView<T>, both
// row-major with a stride in elements, so a cv::Mat (see cv_interop.h) is wrapped without a copy.

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace stereomap {

/// A non-owning view of a 2D array of T; rows are `stride` elements apart (stride >= width).
template <typename T>
class ImageView {
 public:
  ImageView() = default;
  ImageView(T* data, int width, int height, std::ptrdiff_t stride)
      : data_(data), width_(width), height_(height), stride_(stride) {
    assert(width >= 0 && height >= 0 && stride >= width);
  }
  ImageView(T* data, int width, int height) : ImageView(data, width, height, width) {}

  /// A view of T const over the same pixels.
  operator ImageView<const T>() const { return {data_, width_, height_, stride_}; }

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] std::ptrdiff_t stride() const { return stride_; }
  [[nodiscard]] bool empty() const { return width_ == 0 || height_ == 0; }
  [[nodiscard]] T* data() const { return data_; }

  /// Pointer to the first pixel of row y.
  [[nodiscard]] T* row(int y) const {
    assert(y >= 0 && y < height_);
    return data_ + y * stride_;
  }
  [[nodiscard]] T& operator()(int x, int y) const {
    assert(x >= 0 && x < width_);
    return row(y)[x];
  }
  [[nodiscard]] bool contains(int x, int y) const {
    return x >= 0 && y >= 0 && x < width_ && y < height_;
  }

 private:
  T* data_ = nullptr;
  int width_ = 0;
  int height_ = 0;
  std::ptrdiff_t stride_ = 0;
};

/// An owning, contiguous image (stride == width).
template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, T fill = T{})
      : width_(width), height_(height),
        pixels_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill) {
    assert(width >= 0 && height >= 0);
  }
  /// A deep copy of a view.
  static Image copy_of(ImageView<const T> src) {
    Image img(src.width(), src.height());
    for (int y = 0; y < src.height(); ++y) {
      const T* s = src.row(y);
      T* d = img.view().row(y);
      for (int x = 0; x < src.width(); ++x) d[x] = s[x];
    }
    return img;
  }

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] bool empty() const { return pixels_.empty(); }
  [[nodiscard]] T* data() { return pixels_.data(); }
  [[nodiscard]] const T* data() const { return pixels_.data(); }
  [[nodiscard]] T* row(int y) { return view().row(y); }
  [[nodiscard]] const T* row(int y) const { return view().row(y); }
  [[nodiscard]] T& operator()(int x, int y) { return view()(x, y); }
  [[nodiscard]] const T& operator()(int x, int y) const { return view()(x, y); }
  [[nodiscard]] ImageView<T> view() { return {pixels_.data(), width_, height_}; }
  [[nodiscard]] ImageView<const T> view() const { return {pixels_.data(), width_, height_}; }
  operator ImageView<T>() { return view(); }
  operator ImageView<const T>() const { return view(); }

  /// Resizes to width×height; contents are unspecified afterwards unless `fill` is used.
  /// Growing, holds exactly the new size (a vector's resize may take up to twice what it needs).
  void resize(int width, int height) {
    width_ = width;
    height_ = height;
    const std::size_t count = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    pixels_.reserve(count);
    pixels_.resize(count);
  }
  void fill(T value) { pixels_.assign(pixels_.size(), value); }
  /// Bytes of pixel memory held: a resize to fewer pixels keeps the memory of the larger size.
  [[nodiscard]] std::size_t capacity_bytes() const { return pixels_.capacity() * sizeof(T); }

  friend bool operator==(const Image& a, const Image& b) {
    return a.width_ == b.width_ && a.height_ == b.height_ && a.pixels_ == b.pixels_;
  }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<T> pixels_;
};

/// A disparity image: integer levels 0..D per pixel, 0 = no estimate (the thesis's array A).
using Disparity = Image<std::uint8_t>;
using DisparityView = ImageView<std::uint8_t>;
using ConstDisparityView = ImageView<const std::uint8_t>;
using GrayView = ImageView<const std::uint8_t>;

}  // namespace stereomap
