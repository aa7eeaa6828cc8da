#pragma once
// Zero-copy bridges between cv::Mat and ImageView at the library's boundary.

#include <opencv2/core.hpp>

#include "stereomap/core/image.h"

namespace stereomap {

template <typename T>
constexpr int cv_type_of();
template <> constexpr int cv_type_of<std::uint8_t>() { return CV_8UC1; }
template <> constexpr int cv_type_of<std::uint16_t>() { return CV_16UC1; }
template <> constexpr int cv_type_of<std::int16_t>() { return CV_16SC1; }
template <> constexpr int cv_type_of<std::int32_t>() { return CV_32SC1; }
template <> constexpr int cv_type_of<float>() { return CV_32FC1; }

/// A view of a single-channel cv::Mat of matching depth (asserted in debug builds).
template <typename T>
ImageView<T> as_view(cv::Mat& m) {
  CV_DbgAssert(m.type() == cv_type_of<T>());
  return {m.ptr<T>(), m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step1())};
}
template <typename T>
ImageView<const T> as_view(const cv::Mat& m) {
  CV_DbgAssert(m.type() == cv_type_of<T>());
  return {m.ptr<T>(), m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step1())};
}

/// A cv::Mat header over a view's pixels (no copy; the view must outlive it).
template <typename T>
cv::Mat as_mat(ImageView<T> v) {
  using U = std::remove_const_t<T>;
  return cv::Mat(v.height(), v.width(), cv_type_of<U>(), const_cast<U*>(v.data()),
                 static_cast<std::size_t>(v.stride()) * sizeof(U));
}
template <typename T>
cv::Mat as_mat(Image<T>& img) { return as_mat(img.view()); }
template <typename T>
cv::Mat as_mat(const Image<T>& img) { return as_mat(img.view()); }

}  // namespace stereomap
