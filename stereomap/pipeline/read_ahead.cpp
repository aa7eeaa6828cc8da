#include "stereomap/pipeline/read_ahead.h"

namespace stereomap::pipeline {

ReadAheadSource::ReadAheadSource(std::unique_ptr<io::FrameSource> source, std::size_t capacity)
    : state_(std::make_shared<State>()), size_(source->size()), rate_hz_(source->rate_hz()) {
  state_->source = std::move(source);
  state_->capacity = capacity < 1 ? 1 : capacity;
  thread_ = std::thread([state = state_] { produce(state); });
}

ReadAheadSource::~ReadAheadSource() {
  if (stop_reading(kLeaveAfter)) {
    thread_.join();
  } else {
    thread_.detach();  // it holds `state_` (and the source) until its read returns
  }
}

bool ReadAheadSource::stop_reading(std::chrono::milliseconds wait) {
  std::unique_lock lock(state_->mutex);
  state_->stop = true;
  state_->changed.notify_all();
  return state_->changed.wait_for(lock, wait, [&] { return state_->finished; });
}

void ReadAheadSource::produce(const std::shared_ptr<State>& state) {
  State& s = *state;
  auto finish = [&] {
    std::lock_guard lock(s.mutex);
    s.finished = true;
    s.changed.notify_all();
  };
  for (;;) {
    {
      std::unique_lock lock(s.mutex);
      s.changed.wait(lock, [&] { return s.stop || s.queue.size() < s.capacity; });
      if (s.stop) break;
    }
    // Read outside the lock: this is the slow part the consumer must not wait for.
    auto item = s.source->next();
    const bool end = item.has_value() && !item->has_value();
    {
      std::lock_guard lock(s.mutex);
      s.queue.push_back(std::move(item));
    }
    s.changed.notify_all();
    if (end) break;
  }
  finish();
}

Expected<std::optional<io::StereoFrame>> ReadAheadSource::next() {
  return *next_unless(nullptr);
}

std::optional<Expected<std::optional<io::StereoFrame>>> ReadAheadSource::next_unless(
    const std::atomic<bool>* stop, const std::function<void()>& idle) {
  State& s = *state_;
  std::unique_lock lock(s.mutex);
  for (;;) {
    if (!s.queue.empty()) break;
    if (stop == nullptr && !idle) {
      s.changed.wait(lock, [&] { return !s.queue.empty(); });
    } else {
      // The flag is set by a signal handler, which cannot notify: poll it.
      if (stop != nullptr && stop->load()) return std::nullopt;
      if (!s.changed.wait_for(lock, kStopPoll, [&] { return !s.queue.empty(); }) && idle) {
        lock.unlock();
        idle();
        lock.lock();
      }
    }
  }
  // The end marker stays queued so that later calls see the end too.
  if (s.queue.front().has_value() && !s.queue.front()->has_value()) {
    return Expected<std::optional<io::StereoFrame>>(std::optional<io::StereoFrame>{});
  }
  auto item = std::move(s.queue.front());
  s.queue.pop_front();
  lock.unlock();
  s.changed.notify_all();
  return item;
}

}  // namespace stereomap::pipeline
