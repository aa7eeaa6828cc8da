#pragma once
// Reads frames ahead on a second thread so image decoding does not stall the pipeline. Frames
// (and per-frame read errors) come out in input order.

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include "stereomap/io/frame_source.h"

namespace stereomap::pipeline {

class ReadAheadSource final : public io::FrameSource {
 public:
  /// Takes over `source`; keeps at most `capacity` (>= 1) frames decoded ahead.
  ReadAheadSource(std::unique_ptr<io::FrameSource> source, std::size_t capacity);
  ~ReadAheadSource() override;
  ReadAheadSource(const ReadAheadSource&) = delete;
  ReadAheadSource& operator=(const ReadAheadSource&) = delete;

  Expected<std::optional<io::StereoFrame>> next() override;
  [[nodiscard]] long size() const override { return size_; }
  [[nodiscard]] double rate_hz() const override { return rate_hz_; }

 private:
  void produce();

  std::unique_ptr<io::FrameSource> source_;
  const std::size_t capacity_;
  const long size_;
  const double rate_hz_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Expected<std::optional<io::StereoFrame>>> queue_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace stereomap::pipeline
