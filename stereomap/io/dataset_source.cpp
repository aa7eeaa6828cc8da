#include "stereomap/io/dataset_source.h"

#include <cstddef>
#include <map>
#include <utility>

namespace stereomap::io {

namespace {

class DatasetSource final : public FrameSource {
 public:
  DatasetSource(Dataset ds, GtDisparity gt_disparity)
      : ds_(std::move(ds)), gt_disparity_(gt_disparity) {
    for (std::size_t i = 0; i < ds_.sonar().size(); ++i) sonar_by_index_[ds_.sonar()[i].index] = i;
  }
  Expected<std::optional<StereoFrame>> next() override {
    if (next_ >= ds_.size()) return std::optional<StereoFrame>{};
    const int i = next_++;
    const DatasetFrame& meta = ds_.frames()[static_cast<std::size_t>(i)];
    StereoFrame f;
    f.index = meta.index;
    f.time_s = meta.time_s;
    f.odometry = meta.odometry;
    f.truth = meta.truth;
    f.name = "left/" + frame_stem(meta.index) + ".png";
    auto pair = ds_.read_pair(i);
    if (!pair) return pair.status();
    f.left = pair->left;
    f.right = pair->right;
    if (gt_disparity_ == GtDisparity::kRead) {
      auto gt = ds_.read_gt_disparity(i);
      if (!gt) return gt.status();
      f.gt_disparity = std::move(*gt);
    }
    if (auto it = sonar_by_index_.find(meta.index); it != sonar_by_index_.end()) {
      for (double r : ds_.sonar()[it->second].ranges_mm) {
        f.sonar_mm.push_back(r == kNoEcho ? 0.0 : r);  // the grids' "no echo" is 0
      }
    }
    return std::optional<StereoFrame>(std::move(f));
  }
  [[nodiscard]] long size() const override { return ds_.size(); }
  [[nodiscard]] double rate_hz() const override {
    const auto& fr = ds_.frames();
    if (fr.size() < 2) return 0.0;
    const double span = fr.back().time_s - fr.front().time_s;
    return span > 0 ? static_cast<double>(fr.size() - 1) / span : 0.0;
  }

 private:
  Dataset ds_;
  GtDisparity gt_disparity_;
  int next_ = 0;
  std::map<int, std::size_t> sonar_by_index_;  // frame number → its line of sonar.csv
};

}  // namespace

std::unique_ptr<FrameSource> make_dataset_source(Dataset dataset, GtDisparity gt_disparity) {
  return std::make_unique<DatasetSource>(std::move(dataset), gt_disparity);
}

}  // namespace stereomap::io
