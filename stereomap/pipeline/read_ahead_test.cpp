#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "stereomap/pipeline/read_ahead.h"
#include "stereomap/pipeline/timing.h"

namespace stereomap::pipeline {
namespace {

// Produces `n` frames; frame `bad` fails to read. Counts how far it has been read.
class CountingSource final : public io::FrameSource {
 public:
  CountingSource(long n, long bad, std::atomic<long>* read) : n_(n), bad_(bad), read_(read) {}
  Expected<std::optional<io::StereoFrame>> next() override {
    if (i_ >= n_) return std::optional<io::StereoFrame>{};
    const long i = i_++;
    read_->store(i_);
    if (i == bad_) return Status::error("frame " + std::to_string(i) + ": unreadable");
    io::StereoFrame f;
    f.index = i;
    return std::optional<io::StereoFrame>(std::move(f));
  }
  [[nodiscard]] long size() const override { return n_; }

 private:
  long n_, bad_, i_ = 0;
  std::atomic<long>* read_;
};

TEST(ReadAhead, KeepsOrderAndPassesErrorsThrough) {
  std::atomic<long> read{0};
  ReadAheadSource src(std::make_unique<CountingSource>(50, 17, &read), 4);
  EXPECT_EQ(src.size(), 50);
  for (long i = 0; i < 50; ++i) {
    auto f = src.next();
    if (i == 17) {
      ASSERT_FALSE(f.has_value());
      EXPECT_EQ(f.status().message(), "frame 17: unreadable");
      continue;
    }
    ASSERT_TRUE(f.has_value());
    ASSERT_TRUE(f->has_value());
    EXPECT_EQ((*f)->index, i);
  }
  EXPECT_FALSE(src.next()->has_value());
  EXPECT_FALSE(src.next()->has_value());  // the end stays the end
}

TEST(ReadAhead, ReadsAtMostCapacityAhead) {
  std::atomic<long> read{0};
  ReadAheadSource src(std::make_unique<CountingSource>(100, -1, &read), 3);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_LE(read.load(), 4);  // 3 queued plus possibly one being read
  EXPECT_GE(read.load(), 1);
}

TEST(ReadAhead, DestroyingEarlyStopsTheThread) {
  std::atomic<long> read{0};
  { ReadAheadSource src(std::make_unique<CountingSource>(1000000, -1, &read), 2); }
  EXPECT_LT(read.load(), 1000000);
}

TEST(Timing, NearestRankPercentiles) {
  EXPECT_DOUBLE_EQ(percentile({}, 50), 0.0);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 3}, 50), 3.0);
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_DOUBLE_EQ(percentile(v, 99), 99.0);
  EXPECT_DOUBLE_EQ(percentile(v, 100), 100.0);
  StageTimings t;
  t.add("match", 2.0);
  t.add("match", 4.0);
  auto s = t.summarize();
  EXPECT_DOUBLE_EQ(s["match"].mean_ms, 3.0);
  EXPECT_EQ(s["match"].count, 2);
}

}  // namespace
}  // namespace stereomap::pipeline
