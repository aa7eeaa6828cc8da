#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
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

// Blocks in next() until released, as a read from a hung mount or a silent camera does.
class BlockedSource final : public io::FrameSource {
 public:
  struct Gate {
    std::mutex mutex;
    std::condition_variable changed;
    bool open = false;
    bool entered = false;
  };
  explicit BlockedSource(std::shared_ptr<Gate> gate) : gate_(std::move(gate)) {}
  Expected<std::optional<io::StereoFrame>> next() override {
    std::unique_lock lock(gate_->mutex);
    gate_->entered = true;
    gate_->changed.notify_all();
    gate_->changed.wait(lock, [&] { return gate_->open; });
    return std::optional<io::StereoFrame>{};
  }
  [[nodiscard]] long size() const override { return -1; }

 private:
  std::shared_ptr<Gate> gate_;
};

TEST(ReadAhead, AStopEndsTheWaitForAReadThatNeverReturns) {
  using Ms = std::chrono::milliseconds;
  auto gate = std::make_shared<BlockedSource::Gate>();
  std::atomic<bool> stop{false};
  auto elapsed_ms = [](auto since) {
    return std::chrono::duration_cast<Ms>(std::chrono::steady_clock::now() - since).count();
  };
  {
    ReadAheadSource src(std::make_unique<BlockedSource>(gate), 2);
    {
      std::unique_lock lock(gate->mutex);
      gate->changed.wait(lock, [&] { return gate->entered; });
    }
    std::thread stopper([&] {
      std::this_thread::sleep_for(Ms(100));
      stop.store(true);
    });
    const auto t0 = std::chrono::steady_clock::now();
    auto f = src.next_unless(&stop);
    const auto waited = elapsed_ms(t0);
    stopper.join();
    EXPECT_FALSE(f.has_value());  // stopped, not a frame and not the end
    EXPECT_GE(waited, 90);
    EXPECT_LE(waited, 100 + 4 * ReadAheadSource::kStopPoll.count());
    EXPECT_FALSE(src.stop_reading(Ms(10)));  // the read is still blocked
  }  // the destructor leaves the blocked read behind instead of joining it
  {
    // Measured separately: leaving takes kLeaveAfter, not for ever.
    auto gate2 = std::make_shared<BlockedSource::Gate>();
    const auto t0 = std::chrono::steady_clock::now();
    { ReadAheadSource src(std::make_unique<BlockedSource>(gate2), 2); }
    EXPECT_LE(elapsed_ms(t0), ReadAheadSource::kLeaveAfter.count() + 300);
    std::lock_guard lock(gate2->mutex);
    gate2->open = true;
    gate2->changed.notify_all();
  }
  // Release the first read: its detached thread finishes with the state it owns.
  std::lock_guard lock(gate->mutex);
  gate->open = true;
  gate->changed.notify_all();
}

TEST(ReadAhead, NextUnlessGivesFramesWhileNotStopped) {
  std::atomic<long> read{0};
  std::atomic<bool> stop{false};
  ReadAheadSource src(std::make_unique<CountingSource>(3, -1, &read), 2);
  for (long i = 0; i < 3; ++i) {
    auto f = src.next_unless(&stop);
    ASSERT_TRUE(f.has_value());
    ASSERT_TRUE(f->has_value());
    ASSERT_TRUE((*f)->has_value());
    EXPECT_EQ((**f)->index, i);
  }
  auto end = src.next_unless(&stop);
  ASSERT_TRUE(end.has_value());
  EXPECT_FALSE((*end)->has_value());
  EXPECT_TRUE(src.stop_reading(std::chrono::milliseconds(1000)));  // it ended by itself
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
  EXPECT_NEAR(s["match"].p50_ms, 2.0, 0.01);  // within half a 1 % bin
  EXPECT_NEAR(s["match"].p99_ms, 4.0, 0.02);
}

}  // namespace
}  // namespace stereomap::pipeline
