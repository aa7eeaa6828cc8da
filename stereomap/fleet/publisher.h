#pragma once
// A robot's side of the fleet: its frames, in order, at QoS 1 on stereomap/robots/ID/frames
// and its description, retained, on …/info (docs/fleet.md). publish() never waits on the
// network: frames wait in a bounded queue until the broker has acknowledged them, are sent
// again after a lost link, and a frame that finds the queue full is dropped and counted.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>

#include "stereomap/core/status.h"
#include "stereomap/fleet/client.h"
#include "stereomap/fleet/messages.h"

namespace stereomap::fleet {

struct PublisherOptions {
  ClientOptions client;       ///< client_id defaults to `stereomap-robot-ID`
  std::size_t queue_frames = 3000;  ///< frames not yet acknowledged; [1, 1000000]; 5 min at 10 Hz
};

struct PublisherStats {
  long published = 0;        ///< frames given to publish()
  long acknowledged = 0;     ///< frames the broker has acknowledged (PUBACK)
  long waited_offline = 0;   ///< frames published while the link was down (sent later)
  long dropped = 0;          ///< frames that found the queue full (never sent)
  long pending = 0;          ///< frames queued, not acknowledged yet
  long connects = 0;         ///< successful connections (1 + reconnections)
};

class FramePublisher {
 public:
  /// Starts connecting to the broker on a thread of its own (a broker that is down now is
  /// retried every 1, 2, 4, 4 … s until it is up) and publishes `info`, retained, on every
  /// connection. Fails at once only on what no retry mends (a host name that does not resolve).
  [[nodiscard]] static Expected<std::unique_ptr<FramePublisher>> start(
      const PublisherOptions& options, const RobotInfo& info);
  ~FramePublisher();
  FramePublisher(const FramePublisher&) = delete;
  FramePublisher& operator=(const FramePublisher&) = delete;

  /// Queues one frame's payload (encode_frame) under its sequence number; returns at once.
  void publish(std::int64_t seq, std::string payload);
  /// Waits until every queued frame is acknowledged or `timeout` has passed, then disconnects.
  PublisherStats finish(std::chrono::milliseconds timeout);
  [[nodiscard]] PublisherStats stats() const;

 private:
  struct Pending {
    std::string payload;
  };
  explicit FramePublisher(PublisherOptions options, RobotInfo info);
  void send_locked(std::int64_t seq, const std::string& payload);
  static void on_connect(struct mosquitto*, void* self, int rc);
  static void on_disconnect(struct mosquitto*, void* self, int rc);
  static void on_publish(struct mosquitto*, void* self, int mid);

  PublisherOptions options_;
  RobotInfo info_;
  std::string frames_topic_;
  std::string info_payload_;
  void network_loop(bool connecting);
  bool connected_flag() const;

  MosquittoPtr client_;
  std::thread thread_;               // the network: connects, reconnects, sends, reads acks
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::condition_variable acked_;
  std::map<std::int64_t, Pending> queue_;          // by sequence number
  std::unordered_map<int, std::int64_t> in_flight_;  // libmosquitto message id → seq
  bool connected_ = false;
  PublisherStats stats_;
};

}  // namespace stereomap::fleet
