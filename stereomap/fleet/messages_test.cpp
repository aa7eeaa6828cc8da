#include "stereomap/fleet/messages.h"

#include <gtest/gtest.h>

namespace stereomap::fleet {
namespace {

io::CdFrame two_object_frame() {
  io::CdFrame f;
  f.robot_x = 3;
  f.robot_y = -2;
  f.robot_theta_deg = 270;
  f.objects.push_back({1, 1133, {{4, 5, 0.7}, {4, 6, 1.0}}});
  f.objects.push_back({2, 1194, {{-1, 9, 0.8123}}});
  return f;
}

TEST(BrokerUrl, HostAndPortWithDefaults) {
  auto a = parse_broker_url("mqtt://127.0.0.1:18830");
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 18830);
  EXPECT_FALSE(a->tls);
  EXPECT_EQ(parse_broker_url("mqtt://broker.local")->port, 1883);
  auto t = parse_broker_url("mqtts://broker.local");
  EXPECT_TRUE(t->tls);
  EXPECT_EQ(t->port, 8883);
}

TEST(BrokerUrl, RefusesWhatIsNotOne) {
  for (const char* bad : {"tcp://x:1", "mqtt://", "mqtt://:1883", "mqtt://h:0", "mqtt://h:65536",
                          "mqtt://h:12x", "mqtt://user@h:1", "mqtt://h/path:1"}) {
    auto a = parse_broker_url(bad);
    EXPECT_FALSE(a.has_value()) << bad;
    if (!a) {
      EXPECT_NE(a.status().message().find(bad), std::string::npos) << a.status().message();
    }
  }
}

TEST(RobotId, LettersDigitsDashUnderscoreOnly) {
  EXPECT_TRUE(validate_robot_id("r1"));
  EXPECT_TRUE(validate_robot_id("pioneer_07-b"));
  for (const char* bad : {"", "a/b", "+", "#", "a b", "..", "r\n1"}) {
    EXPECT_FALSE(validate_robot_id(bad)) << bad;
  }
  EXPECT_FALSE(validate_robot_id(std::string(65, 'a')));
}

TEST(Topics, RoundTripAndForeignTopics) {
  EXPECT_EQ(frames_topic("r1"), "stereomap/robots/r1/frames");
  EXPECT_EQ(info_topic("r1"), "stereomap/robots/r1/info");
  EXPECT_EQ(parse_topic("stereomap/robots/r1/frames").kind, TopicParts::Kind::kFrames);
  EXPECT_EQ(parse_topic("stereomap/robots/r1/info").robot_id, "r1");
  EXPECT_EQ(parse_topic("stereomap/robots/r1/other").kind, TopicParts::Kind::kOther);
  EXPECT_EQ(parse_topic("stereomap/robots/r1").kind, TopicParts::Kind::kOther);
  EXPECT_EQ(parse_topic("other/robots/r1/frames").kind, TopicParts::Kind::kOther);
}

TEST(FramePayload, RoundTripKeepsTheRecordsExactly) {
  FrameMessage m;
  m.seq = 41;
  m.resolution_mm = 100;
  m.sent_us = 1765900000123456;
  m.frame = two_object_frame();
  const std::string payload = encode_frame(m);
  EXPECT_EQ(payload.substr(0, payload.find('\n')),
            "stereomap-frame 1 seq=41 resolution_mm=100 sent_us=1765900000123456");
  // After the first line: the bytes map.cd holds for this frame.
  EXPECT_EQ(payload.substr(payload.find('\n') + 1), io::format_cd_frame(m.frame));
  auto back = decode_frame(payload, "t");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_EQ(back->seq, 41);
  EXPECT_EQ(back->sent_us, m.sent_us);
  EXPECT_EQ(back->frame, m.frame);
}

TEST(FramePayload, AnEmptyFrameRoundTrips) {
  FrameMessage m;
  m.frame.robot_x = -7;
  auto back = decode_frame(encode_frame(m), "t");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_TRUE(back->frame.objects.empty());
  EXPECT_EQ(back->frame.robot_x, -7);
}

TEST(FramePayload, MalformedPayloadsNameTheTopicAndTheProblem) {
  FrameMessage m;
  m.frame = two_object_frame();
  const std::string good = encode_frame(m);
  const std::string body = good.substr(good.find('\n') + 1);
  struct Case {
    std::string payload, expect;
  };
  for (const Case& c : std::vector<Case>{
           {"", "not a stereomap frame"},
           {"hello\n", "not a stereomap frame"},
           {"stereomap-frame 1 seq=-1 resolution_mm=100\n" + body, "seq must be"},
           {"stereomap-frame 1 resolution_mm=100\n" + body, "seq must be"},
           {"stereomap-frame 1 seq=1 resolution_mm=5\n" + body, "resolution_mm must be"},
           {"stereomap-frame 1 seq=1 resolution_mm=100\n", "exactly one whole frame (it holds 0)"},
           {"stereomap-frame 1 seq=1 resolution_mm=100\n" + body + body, "(it holds 2)"},
           {"stereomap-frame 1 seq=1 resolution_mm=100\n" + body.substr(0, 20), "incomplete"},
           {"stereomap-frame 1 seq=1 resolution_mm=100\n1 2 3\n\n", "5 integers"},
       }) {
    auto r = decode_frame(c.payload, "stereomap/robots/r1/frames");
    ASSERT_FALSE(r.has_value()) << c.payload;
    EXPECT_NE(r.status().message().find("stereomap/robots/r1/frames"), std::string::npos);
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos) << r.status().message();
  }
}

TEST(RobotInfoPayload, RoundTripAndRefusals) {
  RobotInfo info;
  info.robot_id = "r2";
  info.resolution_mm = 100;
  info.fleet_pose = {1500, -250, deg_to_rad(90)};
  info.settings = {{"preset", "default"}};
  auto back = decode_info(encode_info(info), "t");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_EQ(back->robot_id, "r2");
  EXPECT_DOUBLE_EQ(back->fleet_pose.x_mm, 1500);
  EXPECT_NEAR(back->fleet_pose.theta_rad, deg_to_rad(90), 1e-12);
  EXPECT_EQ(back->settings["preset"], "default");
  for (const char* bad : {"", "[]", "{\"format\":\"x\"}",
                          "{\"format\":\"stereomap-robot/1\",\"robot_id\":\"a/b\"}",
                          "{\"format\":\"stereomap-robot/1\",\"robot_id\":\"a\",\"resolution_mm\":100}",
                          "{\"format\":\"stereomap-robot/1\",\"robot_id\":\"a\",\"resolution_mm\":100,"
                          "\"fleet_pose\":{\"x_mm\":1e300,\"y_mm\":0,\"theta_deg\":0}}"}) {
    EXPECT_FALSE(decode_info(bad, "t").has_value()) << bad;
  }
}

TEST(FleetPose, ParsesThreeNumbers) {
  auto p = parse_fleet_pose("1000,-2500.5,90");
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ(p->x_mm, 1000);
  EXPECT_DOUBLE_EQ(p->y_mm, -2500.5);
  EXPECT_NEAR(p->theta_rad, deg_to_rad(90), 1e-12);
  for (const char* bad : {"", "1,2", "1,2,3,4", "a,2,3", "1,,3", "1e300,0,0", "nan,0,0"}) {
    auto r = parse_fleet_pose(bad);
    EXPECT_FALSE(r.has_value()) << bad;
  }
}

TEST(FleetCell, WholeCellShiftsAndQuarterTurnsAreExact) {
  const mapping::GridGeometry g{100};
  EXPECT_EQ(to_fleet_cell({3, -2}, {}, g), (mapping::CellIndex{3, -2}));
  EXPECT_EQ(to_fleet_cell({3, -2}, {1000, -500, 0}, g), (mapping::CellIndex{13, -7}));
  // A quarter turn counter-clockwise: cell (3, -2), centre (350, -150) → (150, 350).
  EXPECT_EQ(to_fleet_cell({3, -2}, {0, 0, deg_to_rad(90)}, g), (mapping::CellIndex{1, 3}));
  EXPECT_EQ(to_fleet_cell({0, 0}, {0, 0, deg_to_rad(180)}, g), (mapping::CellIndex{-1, -1}));
}

}  // namespace
}  // namespace stereomap::fleet
