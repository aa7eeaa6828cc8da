#include "stereomap/fleet/publisher.h"

#include <gtest/gtest.h>

#include <string>

namespace stereomap::fleet {
namespace {

// A publisher's options with its broker at 127.0.0.1:port (mqtts when `tls`).
PublisherOptions loopback(int port, bool tls = false) {
  PublisherOptions o;
  o.client.broker = {"127.0.0.1", port, tls};
  return o;
}

RobotInfo robot(const std::string& id) {
  RobotInfo info;
  info.robot_id = id;
  return info;
}

// No broker listens on port 1 of the loopback: every frame waits in the queue, and the queue's
// bound decides what is kept. (With a broker: tests/fleet.)
TEST(FramePublisher, WithoutABrokerFramesWaitUpToTheBoundAndTheRestAreCounted) {
  PublisherOptions o = loopback(1);
  o.queue_frames = 5;
  auto p = FramePublisher::start(o, robot("r1"));
  ASSERT_TRUE(p.has_value()) << p.status().message();
  for (int seq = 0; seq < 8; ++seq) (*p)->publish(seq, "frame " + std::to_string(seq));
  const PublisherStats s = (*p)->finish(std::chrono::milliseconds(50));
  EXPECT_EQ(s.published, 8);
  EXPECT_EQ(s.waited_offline, 5);
  EXPECT_EQ(s.dropped, 3);
  EXPECT_EQ(s.pending, 5);
  EXPECT_EQ(s.acknowledged, 0);
  EXPECT_EQ(s.connects, 0);
}

TEST(FramePublisher, RefusesABadIdAndAQueueOutOfRange) {
  PublisherOptions o = loopback(1);
  auto bad_id = FramePublisher::start(o, robot("a/b"));
  ASSERT_FALSE(bad_id.has_value());
  EXPECT_NE(bad_id.status().message().find("robot id 'a/b'"), std::string::npos);
  o.queue_frames = 0;
  auto bad_queue = FramePublisher::start(o, robot("r1"));
  ASSERT_FALSE(bad_queue.has_value());
  EXPECT_EQ(bad_queue.status().message(), "publish.queue_frames = 0: must be in [1, 1000000]");
}

TEST(FramePublisher, TlsWithoutACaFileIsRefused) {
  auto p = FramePublisher::start(loopback(8883, true), robot("r1"));
  ASSERT_FALSE(p.has_value());
  EXPECT_EQ(p.status().message(), "mqtts://127.0.0.1:8883: TLS needs --cafile");
}

}  // namespace
}  // namespace stereomap::fleet
