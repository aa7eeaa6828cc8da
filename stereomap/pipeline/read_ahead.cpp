#include "stereomap/pipeline/read_ahead.h"

namespace stereomap::pipeline {

ReadAheadSource::ReadAheadSource(std::unique_ptr<io::FrameSource> source, std::size_t capacity)
    : source_(std::move(source)), capacity_(capacity < 1 ? 1 : capacity),
      size_(source_->size()), rate_hz_(source_->rate_hz()) {
  thread_ = std::thread([this] { produce(); });
}

ReadAheadSource::~ReadAheadSource() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void ReadAheadSource::produce() {
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return stop_ || queue_.size() < capacity_; });
      if (stop_) return;
    }
    // Read outside the lock: this is the slow part the consumer must not wait for.
    auto item = source_->next();
    const bool end = item.has_value() && !item->has_value();
    {
      std::lock_guard lock(mutex_);
      queue_.push_back(std::move(item));
    }
    changed_.notify_all();
    if (end) return;
  }
}

Expected<std::optional<io::StereoFrame>> ReadAheadSource::next() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return !queue_.empty(); });
  // The end marker stays queued so that later calls see the end too.
  if (queue_.front().has_value() && !queue_.front()->has_value()) {
    return std::optional<io::StereoFrame>{};
  }
  auto item = std::move(queue_.front());
  queue_.pop_front();
  lock.unlock();
  changed_.notify_all();
  return item;
}

}  // namespace stereomap::pipeline
