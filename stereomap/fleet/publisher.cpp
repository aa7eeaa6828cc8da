#include "stereomap/fleet/publisher.h"

#include <mosquitto.h>

#include <algorithm>

namespace stereomap::fleet {

FramePublisher::FramePublisher(PublisherOptions options, RobotInfo info)
    : options_(std::move(options)), info_(std::move(info)) {
  frames_topic_ = frames_topic(info_.robot_id);
  info_payload_ = encode_info(info_);
}

Expected<std::unique_ptr<FramePublisher>> FramePublisher::start(const PublisherOptions& options,
                                                                const RobotInfo& info) {
  STEREOMAP_RETURN_IF_ERROR(validate_robot_id(info.robot_id).with_context("--robot-id"));
  if (options.queue_frames < 1 || options.queue_frames > 1000000) {
    return Status::error("publish.queue_frames = " + std::to_string(options.queue_frames) +
                         ": must be in [1, 1000000]");
  }
  std::unique_ptr<FramePublisher> p(new FramePublisher(options, info));
  if (p->options_.client.client_id.empty()) {
    p->options_.client.client_id = "stereomap-robot-" + info.robot_id;
  }
  auto client = make_client(p->options_.client, p.get());
  if (!client) return client.status();
  p->client_ = std::move(*client);
  mosquitto_connect_callback_set(p->client_.get(), &FramePublisher::on_connect);
  mosquitto_disconnect_callback_set(p->client_.get(), &FramePublisher::on_disconnect);
  mosquitto_publish_callback_set(p->client_.get(), &FramePublisher::on_publish);
  const BrokerAddress& b = p->options_.client.broker;
  // Our own thread calls mosquitto_loop(): libmosquitto's loop_start thread does not retry a
  // first connection that failed (a robot started before its broker would never connect).
  mosquitto_threaded_set(p->client_.get(), true);
  const int rc = mosquitto_connect_async(p->client_.get(), b.host.c_str(), b.port,
                                         p->options_.client.keepalive_s);
  if (rc == MOSQ_ERR_EAI || rc == MOSQ_ERR_INVAL) {
    return Status::error("--publish mqtt://" + broker_text(b) + ": " + mqtt_error_text(rc));
  }
  FramePublisher* self = p.get();
  p->thread_ = std::thread([self, connecting = rc != MOSQ_ERR_SUCCESS] { self->network_loop(connecting); });
  return p;
}

void FramePublisher::network_loop(bool connecting) {
  int delay_s = options_.client.reconnect_delay_s;
  auto pause = [&] {
    for (int i = 0; i < delay_s * 20 && !stop_.load(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    delay_s = std::min(delay_s * 2, 4);
  };
  while (!stop_.load()) {
    if (connecting) {
      if (mosquitto_reconnect(client_.get()) != MOSQ_ERR_SUCCESS) {
        pause();
        continue;
      }
      connecting = false;
    }
    const int rc = mosquitto_loop(client_.get(), 100, 1);
    // A first connection still being made (connect_async) is not a failure.
    if (rc != MOSQ_ERR_SUCCESS && rc != MOSQ_ERR_CONN_PENDING) {
      if (stop_.load()) break;
      connecting = true;
      pause();
    } else if (connected_flag()) {
      delay_s = options_.client.reconnect_delay_s;
    }
  }
}

FramePublisher::~FramePublisher() { (void)finish(std::chrono::milliseconds(0)); }

// With the lock held. A frame that libmosquitto refuses now (no connection) stays queued and
// goes out on the next connection.
void FramePublisher::send_locked(std::int64_t seq, const std::string& payload) {
  int mid = 0;
  const int rc = mosquitto_publish(client_.get(), &mid, frames_topic_.c_str(),
                                   static_cast<int>(payload.size()), payload.data(), 1, false);
  if (rc == MOSQ_ERR_SUCCESS) in_flight_[mid] = seq;
}

void FramePublisher::publish(std::int64_t seq, std::string payload) {
  std::lock_guard lock(mutex_);
  ++stats_.published;
  if (queue_.size() >= options_.queue_frames) {
    ++stats_.dropped;
    return;
  }
  if (!connected_) {
    ++stats_.waited_offline;
    queue_.emplace(seq, Pending{std::move(payload)});
    return;
  }
  auto [it, inserted] = queue_.emplace(seq, Pending{std::move(payload)});
  if (inserted) send_locked(seq, it->second.payload);
}

void FramePublisher::on_connect(struct mosquitto*, void* self, int rc) {
  auto* p = static_cast<FramePublisher*>(self);
  if (rc != 0) return;  // refused (bad credentials, say): the loop retries
  std::lock_guard lock(p->mutex_);
  p->connected_ = true;
  ++p->stats_.connects;
  mosquitto_publish(p->client_.get(), nullptr, info_topic(p->info_.robot_id).c_str(),
                    static_cast<int>(p->info_payload_.size()), p->info_payload_.data(), 1, true);
  // Everything not acknowledged goes again, oldest first: libmosquitto may resend its own copies
  // of what was in flight too, and the master drops the duplicates by sequence number.
  p->in_flight_.clear();
  for (const auto& [seq, pending] : p->queue_) p->send_locked(seq, pending.payload);
}

void FramePublisher::on_disconnect(struct mosquitto*, void* self, int) {
  auto* p = static_cast<FramePublisher*>(self);
  std::lock_guard lock(p->mutex_);
  p->connected_ = false;
}

void FramePublisher::on_publish(struct mosquitto*, void* self, int mid) {
  auto* p = static_cast<FramePublisher*>(self);
  std::lock_guard lock(p->mutex_);
  const auto it = p->in_flight_.find(mid);
  if (it == p->in_flight_.end()) return;  // the retained info, or a copy from before a reconnect
  if (p->queue_.erase(it->second) > 0) ++p->stats_.acknowledged;
  p->in_flight_.erase(it);
  if (p->queue_.empty()) p->acked_.notify_all();
}

PublisherStats FramePublisher::finish(std::chrono::milliseconds timeout) {
  {
    std::unique_lock lock(mutex_);
    acked_.wait_for(lock, timeout, [&] { return queue_.empty(); });
  }
  if (thread_.joinable()) {
    // The loop thread sends the DISCONNECT; its callback clears connected_ (bounded wait).
    if (mosquitto_disconnect(client_.get()) == MOSQ_ERR_SUCCESS) {
      for (int i = 0; i < 20 && connected_flag(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    stop_.store(true);
    thread_.join();
  }
  return stats();
}

bool FramePublisher::connected_flag() const {
  std::lock_guard lock(mutex_);
  return connected_;
}

PublisherStats FramePublisher::stats() const {
  std::lock_guard lock(mutex_);
  PublisherStats s = stats_;
  s.pending = static_cast<long>(queue_.size());
  return s;
}

}  // namespace stereomap::fleet
