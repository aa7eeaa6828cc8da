#include "stereomap/viewer/live_channel.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <thread>

namespace stereomap::viewer {
namespace {

void append_int(std::string& out, std::int64_t value) {
  char buf[24];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  (void)ec;  // 24 chars always hold an int64
  out.append(buf, end);
}

// Four decimals, as the .cd format writes its numbers.
void append_fixed4(std::string& out, double value) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::fixed, 4);
  (void)ec;  // value is in [0, 1] or a finite setting: 32 chars always suffice
  out.append(buf, end);
}

std::string fov_json(const std::optional<CameraFov>& fov) {
  if (!fov) return "null";
  std::string out = "{\"mount_yaw_deg\":";
  append_fixed4(out, fov->mount_yaw_deg);
  out += ",\"hfov_deg\":";
  append_fixed4(out, fov->hfov_deg);
  out += ",\"range_mm\":";
  append_fixed4(out, fov->range_mm);
  out += '}';
  return out;
}

// An event whose data is already in `data: ` lines (sse_data_lines).
void append_event_lines(std::string& out, std::string_view name, std::string_view lines) {
  out += "event: ";
  out += name;
  out += '\n';
  out += lines;
  out += '\n';
}

void append_event(std::string& out, std::string_view name, std::string_view data) {
  append_event_lines(out, name, sse_data_lines(data));
}

}  // namespace

std::string json_quoted(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\u00";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += c;
    }
  }
  out += '"';
  return out;
}

Status validate(const LiveChannelOptions& o) {
  if (o.resolution_mm < 1 || o.resolution_mm > 10000) {
    return Status::error("live.resolution_mm = " + std::to_string(o.resolution_mm) +
                         ": must be in [1, 10000]");
  }
  if (o.max_buffered_bytes < (64u << 10) || o.max_buffered_bytes > (std::size_t{1} << 30)) {
    return Status::error("live.max_buffered_bytes = " + std::to_string(o.max_buffered_bytes) +
                         ": must be in [65536, 1073741824]");
  }
  if (o.max_buffered_frames < 16 || o.max_buffered_frames > 1000000) {
    return Status::error("live.max_buffered_frames = " + std::to_string(o.max_buffered_frames) +
                         ": must be in [16, 1000000]");
  }
  if (o.keepalive_ms < 100 || o.keepalive_ms > 60000) {
    return Status::error("live.keepalive_ms = " + std::to_string(o.keepalive_ms) +
                         ": must be in [100, 60000]");
  }
  return Status::ok();
}

std::string frame_event_data(const io::CdFrame& frame,
                             const std::vector<mapping::CellIndex>* misses,
                             const LiveRobotFrame* robot) {
  if (robot == nullptr) return io::format_cd_frame(frame, misses);
  // The id's characters are the fleet's ([A-Za-z0-9_-]): nothing in it can end the line.
  assert(!robot->robot_id.empty() &&
         robot->robot_id.find_first_of(" \t\r\n") == std::string::npos && robot->index >= 0);
  std::string out = "#robot " + robot->robot_id + ' ';
  append_int(out, robot->index);
  out += '\n';
  out += io::format_cd_frame(frame, misses);
  return out;
}

std::string sse_data_lines(std::string_view data) {
  if (data.ends_with('\n')) data.remove_suffix(1);
  std::string out;
  out.reserve(data.size() + 16 + data.size() / 8);
  for (;;) {
    const std::size_t nl = data.find('\n');
    out += "data: ";
    out += data.substr(0, nl);
    out += '\n';
    if (nl == std::string_view::npos) return out;
    data.remove_prefix(nl + 1);
  }
}

Expected<std::shared_ptr<LiveChannel>> LiveChannel::create(const LiveChannelOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  return std::shared_ptr<LiveChannel>(new LiveChannel(options));
}

namespace {

std::int64_t nonfinite_cells(const io::CdFrame& frame) {
  std::int64_t n = 0;
  for (const io::CdObject& o : frame.objects) {
    for (const io::CdCell& c : o.cells) n += std::isfinite(c.probability) ? 0 : 1;
  }
  return n;
}

}  // namespace

std::int64_t LiveChannel::push_frame(const io::CdFrame& frame,
                                     const std::vector<mapping::CellIndex>* misses) {
  return push_text(frame_event_data(frame, misses), nonfinite_cells(frame));
}

std::int64_t LiveChannel::push_robot_frame(const LiveRobotFrame& robot, const io::CdFrame& frame) {
  return push_text(frame_event_data(frame, nullptr, &robot), nonfinite_cells(frame));
}

std::int64_t LiveChannel::push_text(const std::string& data, std::int64_t nonfinite) {
  // The text is formatted before taking the lock, so a page never holds up the producer for
  // longer than a deque append; the sequence number goes into the `id:` line under the lock.
  const std::string lines = sse_data_lines(data);
  std::string text;
  text.reserve(lines.size() + 48);
  std::int64_t seq = 0;
  {
    std::lock_guard lock(mutex_);
    if (closed_) return -1;
    seq = next_seq_++;
    text += "id: ";
    append_int(text, seq);
    text += '\n';
    append_event_lines(text, "frame", lines);
    ring_bytes_ += text.size();
    ring_.push_back(Event{seq, std::make_shared<const std::string>(std::move(text))});
    // Keep at least the newest frame, even when it alone is over the byte budget.
    while (ring_.size() > 1 &&
           (ring_.size() > static_cast<std::size_t>(options_.max_buffered_frames) ||
            ring_bytes_ > options_.max_buffered_bytes)) {
      ring_bytes_ -= ring_.front().text->size();
      ring_.pop_front();
      ++oldest_seq_;
      ++stats_.frames_evicted;
    }
    ++stats_.frames_pushed;
    stats_.cells_nonfinite += nonfinite;
  }
  changed_.notify_all();
  return seq;
}

void LiveChannel::set_left_image_png(std::string png) {
  auto shared = std::make_shared<const std::string>(std::move(png));
  {
    std::lock_guard lock(mutex_);
    left_png_ = std::move(shared);
    ++images_version_;
    ++stats_.image_updates;
  }
  changed_.notify_all();
}

void LiveChannel::set_disparity_png(std::string png) {
  auto shared = std::make_shared<const std::string>(std::move(png));
  {
    std::lock_guard lock(mutex_);
    disparity_png_ = std::move(shared);
    ++images_version_;
    ++stats_.image_updates;
  }
  changed_.notify_all();
}

void LiveChannel::set_camera_fov(const CameraFov& fov) {
  {
    std::lock_guard lock(mutex_);
    fov_ = fov;
    ++fov_version_;
  }
  changed_.notify_all();
}

void LiveChannel::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

std::shared_ptr<const std::string> LiveChannel::left_image_png() const {
  std::lock_guard lock(mutex_);
  return left_png_;
}

std::shared_ptr<const std::string> LiveChannel::disparity_png() const {
  std::lock_guard lock(mutex_);
  return disparity_png_;
}

LiveStats LiveChannel::stats() const {
  std::lock_guard lock(mutex_);
  LiveStats s = stats_;
  s.buffered_bytes = ring_bytes_;
  return s;
}

std::unique_ptr<LiveSubscription> LiveChannel::subscribe(std::optional<std::int64_t> first_seq) {
  std::lock_guard lock(mutex_);
  ++stats_.subscribers;
  const std::int64_t start = first_seq ? std::max<std::int64_t>(*first_seq, 0) : oldest_seq_;
  return std::unique_ptr<LiveSubscription>(new LiveSubscription(shared_from_this(), start));
}

void LiveChannel::wait_for_streams(std::chrono::milliseconds timeout) const {
  // A stream ends on its own thread within one wait of its next() (the server's 250 ms poll);
  // polling here keeps the streams' path free of a second condition.
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (stats().subscribers > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

LiveSubscription::~LiveSubscription() {
  std::lock_guard lock(channel_->mutex_);
  --channel_->stats_.subscribers;
}

LiveSubscription::Next LiveSubscription::next(std::chrono::milliseconds wait, std::string& out,
                                              std::size_t max_bytes) {
  if (finished_) return Next::kFinished;
  LiveChannel& ch = *channel_;
  std::vector<std::shared_ptr<const std::string>> frames;
  std::string control;  // hello / resync / images / fov: small, formatted under the lock
  std::string trailer;  // `end`, written after the frames so that it is the last thing read
  bool finished = false;
  {
    std::unique_lock lock(ch.mutex_);
    auto has_news = [&] {
      return !hello_sent_ || cursor_ < ch.next_seq_ || images_seen_ != ch.images_version_ ||
             fov_seen_ != ch.fov_version_ || ch.closed_;
    };
    ch.changed_.wait_for(lock, wait, has_news);
    if (!hello_sent_) {
      std::string data = "{\"resolution_mm\":";
      append_int(data, ch.options_.resolution_mm);
      data += ",\"next_seq\":";
      append_int(data, ch.next_seq_);
      data += ",\"oldest_seq\":";
      append_int(data, ch.oldest_seq_);
      data += ",\"closed\":";
      data += ch.closed_ ? "true" : "false";
      data += ",\"fov\":" + fov_json(ch.fov_);
      data += ",\"images\":";
      append_int(data, static_cast<std::int64_t>(ch.images_version_));
      data += '}';
      // retry: how long a browser waits before reconnecting a dropped stream, ms.
      control += "retry: 1000\n";
      append_event(control, "hello", data);
      hello_sent_ = true;
      images_seen_ = ch.images_version_;
      fov_seen_ = ch.fov_version_;
    }
    if (cursor_ < ch.oldest_seq_) {
      // This stream wanted frames the ring no longer holds: the page reloads map.cd and
      // reconnects; meanwhile it goes on from the oldest frame held.
      std::string data = "{\"oldest_seq\":";
      append_int(data, ch.oldest_seq_);
      data += ",\"next_seq\":";
      append_int(data, ch.next_seq_);
      data += '}';
      append_event(control, "resync", data);
      cursor_ = ch.oldest_seq_;
      ++ch.stats_.resyncs;
    }
    std::size_t bytes = 0;
    while (cursor_ < ch.next_seq_ && bytes < max_bytes) {
      const auto& event = ch.ring_[static_cast<std::size_t>(cursor_ - ch.oldest_seq_)];
      bytes += event.text->size();
      frames.push_back(event.text);
      ++cursor_;
    }
    if (images_seen_ != ch.images_version_) {
      images_seen_ = ch.images_version_;
      std::string data = "{\"images\":";
      append_int(data, static_cast<std::int64_t>(images_seen_));
      data += '}';
      append_event(control, "images", data);
    }
    if (fov_seen_ != ch.fov_version_) {
      fov_seen_ = ch.fov_version_;
      append_event(control, "fov", fov_json(ch.fov_));
    }
    if (ch.closed_ && cursor_ >= ch.next_seq_) {
      std::string data = "{\"frames\":";
      append_int(data, ch.next_seq_);
      data += '}';
      append_event(trailer, "end", data);
      finished = true;
    }
  }
  const std::size_t before = out.size();
  out += control;
  for (const auto& text : frames) out += *text;
  out += trailer;
  const auto now = std::chrono::steady_clock::now();
  if (out.size() == before && now - last_write_ >= std::chrono::milliseconds(ch.options_.keepalive_ms)) {
    out += ": keep-alive\n\n";
  }
  if (out.size() != before) last_write_ = now;
  if (finished) {
    finished_ = true;
    return Next::kFinished;
  }
  return out.size() != before ? Next::kData : Next::kIdle;
}

}  // namespace stereomap::viewer
