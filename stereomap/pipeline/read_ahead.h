#pragma once
// Reads frames ahead on a second thread so image decoding does not stall the pipeline. Frames
// (and per-frame read errors) come out in input order.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "stereomap/io/frame_source.h"

namespace stereomap::pipeline {

class ReadAheadSource final : public io::FrameSource {
 public:
  /// Takes over `source`; keeps at most `capacity` (>= 1) frames decoded ahead.
  ReadAheadSource(std::unique_ptr<io::FrameSource> source, std::size_t capacity);
  /// stop_reading(kLeaveAfter); a read still in progress after that is left to finish on its
  /// own (its thread detached, owning the source), so a hung read never hangs the caller.
  ~ReadAheadSource() override;
  ReadAheadSource(const ReadAheadSource&) = delete;
  ReadAheadSource& operator=(const ReadAheadSource&) = delete;

  /// How long the destructor waits for a read in progress.
  static constexpr std::chrono::milliseconds kLeaveAfter{200};
  /// How often next_unless() looks at its stop flag while it waits.
  static constexpr std::chrono::milliseconds kStopPoll{20};

  /// Waits for the next frame as long as it takes.
  Expected<std::optional<io::StereoFrame>> next() override;
  /// Like next(), but returns std::nullopt within kStopPoll of `*stop` becoming true (`stop` may
  /// be null): a read blocked in the kernel (a hung mount, a camera) cannot hold up a stop.
  /// While it waits it calls `idle` (when given) on the caller's thread every kStopPoll.
  std::optional<Expected<std::optional<io::StereoFrame>>> next_unless(
      const std::atomic<bool>* stop, const std::function<void()>& idle = {});
  /// Asks the reader to stop and waits up to `wait` for the read in progress, if any. True when
  /// the reader has finished; false when a read is still running (after the destructor that
  /// thread then still uses the source given to the constructor, and whatever that refers to).
  bool stop_reading(std::chrono::milliseconds wait);

  [[nodiscard]] long size() const override { return size_; }
  [[nodiscard]] double rate_hz() const override { return rate_hz_; }

 private:
  // Shared with the reader thread, which may outlive this object (see the destructor).
  struct State {
    std::unique_ptr<io::FrameSource> source;
    std::size_t capacity = 1;
    std::mutex mutex;
    std::condition_variable changed;
    std::deque<Expected<std::optional<io::StereoFrame>>> queue;
    bool stop = false;
    bool finished = false;  ///< the reader thread has returned
  };
  static void produce(const std::shared_ptr<State>& state);

  std::shared_ptr<State> state_;
  const long size_;
  const double rate_hz_;
  std::thread thread_;
};

}  // namespace stereomap::pipeline
