#include "stereomap/io/rectifying_source.h"

#include <utility>

namespace stereomap::io {

namespace {

class RectifyingSource final : public FrameSource {
 public:
  RectifyingSource(std::unique_ptr<FrameSource> inner, stereo::Rectifier rectifier)
      : inner_(std::move(inner)), rectifier_(std::move(rectifier)) {}
  Expected<std::optional<StereoFrame>> next() override {
    auto f = inner_->next();
    if (!f || !f->has_value()) return f;
    StereoFrame& frame = **f;
    stereo::RectifiedPair out;
    Status st = rectifier_.rectify(frame.left, frame.right, out);
    if (!st) return st.with_context(frame.name);
    frame.left = out.left;
    frame.right = out.right;
    return f;
  }
  [[nodiscard]] long size() const override { return inner_->size(); }
  [[nodiscard]] double rate_hz() const override { return inner_->rate_hz(); }

 private:
  std::unique_ptr<FrameSource> inner_;
  stereo::Rectifier rectifier_;
};

}  // namespace

std::unique_ptr<FrameSource> make_rectifying_source(std::unique_ptr<FrameSource> inner,
                                                    stereo::Rectifier rectifier) {
  return std::make_unique<RectifyingSource>(std::move(inner), std::move(rectifier));
}

}  // namespace stereomap::io
