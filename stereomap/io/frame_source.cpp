#include "stereomap/io/frame_source.h"

#include <utility>

namespace stereomap::io {

namespace {

class PrependedSource final : public FrameSource {
 public:
  PrependedSource(StereoFrame first, std::unique_ptr<FrameSource> rest)
      : first_(std::move(first)), rest_(std::move(rest)) {}
  Expected<std::optional<StereoFrame>> next() override {
    if (first_) {
      std::optional<StereoFrame> f = std::move(first_);
      first_.reset();
      return f;
    }
    return rest_->next();
  }
  [[nodiscard]] long size() const override { return rest_->size(); }
  [[nodiscard]] double rate_hz() const override { return rest_->rate_hz(); }

 private:
  std::optional<StereoFrame> first_;
  std::unique_ptr<FrameSource> rest_;
};

}  // namespace

std::unique_ptr<FrameSource> prepend_frame(StereoFrame first, std::unique_ptr<FrameSource> rest) {
  return std::make_unique<PrependedSource>(std::move(first), std::move(rest));
}

}  // namespace stereomap::io
