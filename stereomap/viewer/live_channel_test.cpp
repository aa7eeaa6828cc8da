#include "stereomap/viewer/live_channel.h"

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include <gtest/gtest.h>

#include "stereomap/io/test_dir.h"
#include "stereomap/viewer/sse_test_util.h"

namespace stereomap::viewer {
namespace {

using std::chrono::milliseconds;

io::CdFrame frame_with_cell(int k) {
  io::CdFrame f;
  f.robot_x = k;
  f.robot_y = -k;
  f.robot_theta_deg = 90;
  f.objects.push_back({1, 1000 + k, {{k, 2 * k, 0.5}}});
  return f;
}

// What a stream's frame event for `frame` decodes to: the frame's .cd text without its last
// line end (the EventSource rule; the page puts it back).
std::string event_data_of(const io::CdFrame& frame) {
  std::string data = frame_event_data(frame, nullptr);
  data.pop_back();
  return data;
}

std::shared_ptr<LiveChannel> make_channel(LiveChannelOptions o = {}) {
  auto ch = LiveChannel::create(o);
  EXPECT_TRUE(ch) << ch.status().message();
  return *ch;
}

// Reads from `sub` until `pred(events)` holds or about two seconds passed.
template <typename Pred>
std::vector<SseEvent> read_until(LiveSubscription& sub, Pred pred) {
  std::string text;
  std::vector<SseEvent> events;
  for (int k = 0; k < 40 && !pred(events); ++k) {
    sub.next(milliseconds(50), text);
    events = parse_sse(text);
  }
  return events;
}

TEST(LiveChannelOptions, ValidateNamesFieldValueAndRule) {
  LiveChannelOptions o;
  EXPECT_TRUE(validate(o));
  o.max_buffered_frames = 3;
  EXPECT_EQ(validate(o).message(), "live.max_buffered_frames = 3: must be in [16, 1000000]");
  o = {};
  o.resolution_mm = 0;
  EXPECT_EQ(validate(o).message(), "live.resolution_mm = 0: must be in [1, 10000]");
  o = {};
  o.max_buffered_bytes = 10;
  EXPECT_FALSE(validate(o));
  o = {};
  o.keepalive_ms = 0;
  EXPECT_FALSE(validate(o));
  EXPECT_FALSE(LiveChannel::create(o));
}

class LiveFrameText : public io::testing::TempDirTest {
 protected:
  LiveFrameText() : TempDirTest("stereomap_live_") {}

  // The bytes io::PlaneDataWriter appends to a fresh map.cd for `frames` (with their misses),
  // frame by frame: what the file grew by at each write.
  std::vector<std::string> written(const std::vector<io::CdFrame>& frames,
                                   const std::vector<const std::vector<mapping::CellIndex>*>& misses) {
    const auto path = dir_ / "map.cd";
    auto w = io::PlaneDataWriter::create(path, 100);
    EXPECT_TRUE(w) << w.status().message();
    std::vector<std::string> out;
    std::size_t size = slurp(path).size();
    for (std::size_t k = 0; k < frames.size(); ++k) {
      EXPECT_TRUE(w->write(frames[k], misses[k]));
      const std::string all = slurp(path);
      out.push_back(all.substr(size));
      size = all.size();
    }
    return out;
  }
};

// The rule: a page is sent the bytes map.cd holds for each frame, records and #free line.
TEST_F(LiveFrameText, AFramesEventCarriesTheBytesMapCdHoldsForIt) {
  io::CdFrame seen;
  seen.robot_x = -3;
  seen.robot_y = 12;
  seen.robot_theta_deg = 270;
  seen.objects.push_back({1, 2450, {{-1, 5, 0.81234}, {0, 5, 1.0}}});
  seen.objects.push_back({2, 900, {{4, 4, 0.5}}});
  const io::CdFrame empty{1, 2, 45, {}};
  const std::vector<mapping::CellIndex> misses{{0, 4}, {1, 4}, {2, 4}, {-2, 5}, {7, 4}};
  const std::vector<mapping::CellIndex> none;
  const auto bytes = written({seen, empty, seen, empty}, {&misses, &none, nullptr, nullptr});
  EXPECT_EQ(frame_event_data(seen, &misses), bytes[0]);
  EXPECT_EQ(frame_event_data(empty, &none), bytes[1]);
  EXPECT_EQ(frame_event_data(seen, nullptr), bytes[2]);
  EXPECT_EQ(frame_event_data(empty, nullptr), bytes[3]);
  // Spelled out once, so that a change to both the writer and the channel is seen here too.
  EXPECT_EQ(bytes[0],
            "-3 12 270 1 2450\n-1 5 0.8123;0 5 1.0000;\n\n-3 12 270 2 900\n4 4 0.5000;\n\n"
            "#free 4 0 3 7 1;5 -2 1\n");
  EXPECT_EQ(bytes[1], "1 2 45 -1 -1\n\n#free\n");

  // Through the channel and a stream, as a browser decodes it, plus the line end it drops.
  auto ch = LiveChannel::create({}).value();
  ch->push_frame(seen, &misses);
  ch->push_frame(empty, &none);
  ch->close();
  auto sub = ch->subscribe(0);
  std::string text;
  while (sub->next(milliseconds(10), text) != LiveSubscription::Next::kFinished) {}
  const auto events = parse_sse(text);
  ASSERT_EQ(events.size(), 4u);  // hello, 2 frames, end
  EXPECT_EQ(events[1].event, "frame");
  EXPECT_EQ(events[1].id, "0");
  EXPECT_EQ(events[1].data + "\n", bytes[0]);
  EXPECT_EQ(events[2].id, "1");
  EXPECT_EQ(events[2].data + "\n", bytes[1]);
}

TEST(FrameEventData, AMastersFrameIsHeadedByItsRobotAndItsIndexInTheRobotsMapCd) {
  io::CdFrame cd;
  cd.robot_x = 4;
  cd.robot_y = -1;
  cd.robot_theta_deg = 180;
  cd.objects.push_back({1, 1500, {{7, 8, 0.5}, {7, 9, 1.0}}});
  const LiveRobotFrame robot{"sim-01_a", 17};
  const std::string data = frame_event_data(cd, nullptr, &robot);
  EXPECT_EQ(data, "#robot sim-01_a 17\n4 -1 180 1 1500\n7 8 0.5000;7 9 1.0000;\n\n");
  EXPECT_EQ(data.substr(data.find('\n') + 1), io::format_cd_frame(cd));
  // A .cd reader takes the whole data as a body, the #robot line as a comment.
  auto file = io::parse_plane_data(io::cd_header_line(100) + data, "event");
  ASSERT_TRUE(file) << file.status().message();
  ASSERT_EQ(file->frames.size(), 1u);
  EXPECT_EQ(file->frames[0], cd);
  EXPECT_FALSE(file->truncated);

  auto ch = LiveChannel::create({}).value();
  EXPECT_EQ(ch->push_robot_frame(robot, cd), 0);
  auto sub = ch->subscribe(0);
  std::string text;
  sub->next(milliseconds(10), text);
  const auto events = parse_sse(text);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1].id, "0");
  EXPECT_EQ(events[1].data + "\n", data);
}

// The writer puts 1.0000 for a probability that is not finite (io::format_cd_frame; the overlay
// never gives one): the channel sends those same bytes, and counts the cells.
TEST_F(LiveFrameText, NonFiniteProbabilitiesAreSentAsMapCdHasThemAndCounted) {
  io::CdFrame f;
  f.robot_theta_deg = 5;
  f.objects.push_back({1, 100, {{1, 1, std::numeric_limits<double>::quiet_NaN()},
                                {2, 2, 0.25},
                                {3, 3, -std::numeric_limits<double>::infinity()},
                                {4, 4, 1.5}}});
  const auto bytes = written({f}, {nullptr});
  EXPECT_EQ(bytes[0], "0 0 5 1 100\n1 1 1.0000;2 2 0.2500;3 3 1.0000;4 4 1.0000;\n\n");
  EXPECT_EQ(frame_event_data(f, nullptr), bytes[0]);
  auto ch = LiveChannel::create({}).value();
  ch->push_frame(f);
  ch->push_frame(frame_with_cell(1));
  EXPECT_EQ(ch->stats().cells_nonfinite, 2);
  EXPECT_EQ(ch->stats().frames_pushed, 2);
}

TEST(SseDataLines, EachLineIsADataLineAndABrowserGetsTheTextBackWithoutItsLastLineEnd) {
  EXPECT_EQ(sse_data_lines("{\"a\":1}"), "data: {\"a\":1}\n");
  EXPECT_EQ(sse_data_lines("1 2 3 -1 -1\n\n"), "data: 1 2 3 -1 -1\ndata: \n");
  EXPECT_EQ(sse_data_lines(""), "data: \n");
  for (const std::string text : {"a\n", "a\n\n", "a\nb\n\n#free\n", " x\n"}) {
    const auto events = parse_sse("event: frame\n" + sse_data_lines(text) + "\n");
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].data + "\n", text);
  }
}

TEST(LiveChannel, StreamStartsWithHelloThenFramesInOrder) {
  auto ch = make_channel();
  EXPECT_EQ(ch->push_frame(frame_with_cell(0)), 0);
  EXPECT_EQ(ch->push_frame(frame_with_cell(1)), 1);
  auto sub = ch->subscribe(std::nullopt);
  EXPECT_EQ(ch->stats().subscribers, 1);
  ch->push_frame(frame_with_cell(2));
  const auto events = read_until(*sub, [](const auto& e) { return e.size() >= 4; });
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].event, "hello");
  EXPECT_NE(events[0].data.find("\"resolution_mm\":100"), std::string::npos);
  EXPECT_NE(events[0].data.find("\"oldest_seq\":0"), std::string::npos);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(events[1 + k].event, "frame");
    EXPECT_EQ(events[1 + k].id, std::to_string(k));
    EXPECT_EQ(events[1 + k].data, event_data_of(frame_with_cell(k)));
  }
  sub.reset();
  EXPECT_EQ(ch->stats().subscribers, 0);
}

TEST(LiveChannel, SubscribeFromAFrameSkipsTheOnesBefore) {
  auto ch = make_channel();
  for (int k = 0; k < 5; ++k) ch->push_frame(frame_with_cell(k));
  auto sub = ch->subscribe(3);
  const auto events = read_until(*sub, [](const auto& e) { return e.size() >= 3; });
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[1].id, "3");
  EXPECT_EQ(events[2].id, "4");
  // A page ahead of the stream (map.cd written before the push) waits for its frame.
  auto ahead = ch->subscribe(7);
  std::string text;
  ahead->next(milliseconds(10), text);  // hello
  text.clear();
  ch->push_frame(frame_with_cell(5));
  ch->push_frame(frame_with_cell(6));
  EXPECT_EQ(ahead->next(milliseconds(10), text), LiveSubscription::Next::kIdle);
  ch->push_frame(frame_with_cell(7));
  EXPECT_EQ(ahead->next(milliseconds(10), text), LiveSubscription::Next::kData);
  const auto late = parse_sse(text);
  ASSERT_EQ(late.size(), 1u);
  EXPECT_EQ(late[0].id, "7");
}

TEST(LiveChannel, RingIsBoundedInFramesAndASlowStreamIsToldToResync) {
  LiveChannelOptions o;
  o.max_buffered_frames = 16;
  auto ch = make_channel(o);
  auto slow = ch->subscribe(0);
  for (int k = 0; k < 100; ++k) ch->push_frame(frame_with_cell(k));
  const LiveStats s = ch->stats();
  EXPECT_EQ(s.frames_pushed, 100);
  EXPECT_EQ(s.frames_evicted, 84);
  const auto events = read_until(*slow, [](const auto& e) { return e.size() >= 18; });
  ASSERT_EQ(events.size(), 18u);  // hello, resync, frames 84..99
  EXPECT_EQ(events[1].event, "resync");
  EXPECT_EQ(events[1].data, "{\"oldest_seq\":84,\"next_seq\":100}");
  EXPECT_EQ(events[2].id, "84");
  EXPECT_EQ(events[17].id, "99");
  EXPECT_EQ(ch->stats().resyncs, 1);
}

TEST(LiveChannel, RingIsBoundedInBytes) {
  LiveChannelOptions o;
  o.max_buffered_bytes = 64u << 10;
  auto ch = make_channel(o);
  io::CdFrame big;
  big.objects.push_back({1, 1000, {}});
  for (int k = 0; k < 1000; ++k) big.objects[0].cells.push_back({k, k, 0.5});  // ~14 KB
  for (int k = 0; k < 50; ++k) {
    ch->push_frame(big);
    EXPECT_LE(ch->stats().buffered_bytes, o.max_buffered_bytes);
  }
  EXPECT_GT(ch->stats().frames_evicted, 40);
  // One frame larger than the whole budget is still kept (the newest is never dropped).
  io::CdFrame huge;
  huge.objects.push_back({1, 1000, {}});
  for (int k = 0; k < 10000; ++k) huge.objects[0].cells.push_back({k, k, 0.5});
  ch->push_frame(huge);
  EXPECT_GT(ch->stats().buffered_bytes, o.max_buffered_bytes);
  ch->push_frame(frame_with_cell(1));
  EXPECT_LE(ch->stats().buffered_bytes, o.max_buffered_bytes);
}

TEST(LiveChannel, ImageUpdatesAreMergedIntoOneEventWithTheLatestVersion) {
  auto ch = make_channel();
  auto sub = ch->subscribe(std::nullopt);
  std::string text;
  sub->next(milliseconds(10), text);  // hello
  text.clear();
  ch->set_left_image_png("png-1");
  ch->set_disparity_png("disp-1");
  ch->set_left_image_png("png-2");
  EXPECT_EQ(sub->next(milliseconds(10), text), LiveSubscription::Next::kData);
  const auto events = parse_sse(text);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].event, "images");
  EXPECT_EQ(events[0].data, "{\"images\":3}");
  EXPECT_EQ(*ch->left_image_png(), "png-2");
  EXPECT_EQ(*ch->disparity_png(), "disp-1");
  EXPECT_EQ(ch->stats().image_updates, 3);
}

TEST(LiveChannel, FovIsSentInHelloAndWhenItChanges) {
  auto ch = make_channel();
  ch->set_camera_fov({270.0, 60.0, 3000.0});
  auto sub = ch->subscribe(std::nullopt);
  std::string text;
  sub->next(milliseconds(10), text);
  auto events = parse_sse(text);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].data.find(
                "\"fov\":{\"mount_yaw_deg\":270.0000,\"hfov_deg\":60.0000,\"range_mm\":3000.0000}"),
            std::string::npos)
      << events[0].data;
  text.clear();
  ch->set_camera_fov({0.0, 45.0, 2000.0});
  sub->next(milliseconds(10), text);
  events = parse_sse(text);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].event, "fov");
  EXPECT_EQ(events[0].data, "{\"mount_yaw_deg\":0.0000,\"hfov_deg\":45.0000,\"range_mm\":2000.0000}");
}

// The regression behind it: `run --serve` and `master --serve` stopped the server right after
// close(), and a page could miss the `end` event.
TEST(LiveChannel, WaitForStreamsReturnsWhenTheLastStreamEndedOrAtTheTimeout) {
  auto ch = make_channel();
  auto sub = ch->subscribe(std::nullopt);
  ch->push_frame(frame_with_cell(0));
  ch->close();
  std::thread page([&] {
    std::this_thread::sleep_for(milliseconds(100));
    std::string text;
    while (sub->next(milliseconds(10), text) != LiveSubscription::Next::kFinished) {}
    sub.reset();  // the server drops a finished stream
  });
  const auto t0 = std::chrono::steady_clock::now();
  ch->wait_for_streams(milliseconds(5000));
  const auto waited = std::chrono::steady_clock::now() - t0;
  page.join();
  EXPECT_EQ(ch->stats().subscribers, 0);
  EXPECT_GE(waited, milliseconds(100));
  EXPECT_LT(waited, milliseconds(4000));
  // A stream that never ends: the wait gives up at its timeout.
  auto stuck = ch->subscribe(std::nullopt);
  const auto t1 = std::chrono::steady_clock::now();
  ch->wait_for_streams(milliseconds(200));
  EXPECT_GE(std::chrono::steady_clock::now() - t1, milliseconds(200));
  EXPECT_EQ(ch->stats().subscribers, 1);
}

TEST(LiveChannel, CloseSendsWhatIsLeftThenEnd) {
  auto ch = make_channel();
  auto sub = ch->subscribe(std::nullopt);
  ch->push_frame(frame_with_cell(0));
  ch->push_frame(frame_with_cell(1));
  ch->close();
  EXPECT_EQ(ch->push_frame(frame_with_cell(2)), -1);
  std::string text;
  EXPECT_EQ(sub->next(milliseconds(10), text), LiveSubscription::Next::kFinished);
  const auto events = parse_sse(text);
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[1].id, "0");
  EXPECT_EQ(events[2].id, "1");
  EXPECT_EQ(events[3].event, "end");
  EXPECT_EQ(events[3].data, "{\"frames\":2}");
  EXPECT_EQ(sub->next(milliseconds(10), text), LiveSubscription::Next::kFinished);
}

TEST(LiveChannel, IdleStreamsGetAKeepAliveComment) {
  LiveChannelOptions o;
  o.keepalive_ms = 100;
  auto ch = make_channel(o);
  auto sub = ch->subscribe(std::nullopt);
  std::string text;
  sub->next(milliseconds(1), text);  // hello
  text.clear();
  EXPECT_EQ(sub->next(milliseconds(1), text), LiveSubscription::Next::kIdle);
  EXPECT_TRUE(text.empty());
  std::this_thread::sleep_for(milliseconds(120));
  EXPECT_EQ(sub->next(milliseconds(1), text), LiveSubscription::Next::kData);
  EXPECT_EQ(text, ": keep-alive\n\n");
}

TEST(LiveChannel, ConcurrentProducerAndStreamsSeeEveryFrameInOrder) {
  LiveChannelOptions o;
  o.max_buffered_frames = 100000;
  o.max_buffered_bytes = 256u << 20;
  auto ch = make_channel(o);
  constexpr int kFrames = 3000;
  constexpr int kStreams = 3;
  std::vector<std::unique_ptr<LiveSubscription>> subs;
  for (int s = 0; s < kStreams; ++s) subs.push_back(ch->subscribe(0));
  std::vector<int> received(kStreams, 0);
  std::vector<bool> in_order(kStreams, true);
  std::vector<std::thread> readers;
  for (int s = 0; s < kStreams; ++s) {
    readers.emplace_back([&, s] {
      std::string text;
      for (;;) {
        text.clear();
        const auto next = subs[s]->next(milliseconds(20), text, 4096);
        for (const auto& e : parse_sse(text)) {
          if (e.event != "frame") continue;
          if (e.id != std::to_string(received[s])) in_order[s] = false;
          ++received[s];
        }
        if (next == LiveSubscription::Next::kFinished) return;
      }
    });
  }
  for (int k = 0; k < kFrames; ++k) ch->push_frame(frame_with_cell(k));
  ch->close();
  for (auto& t : readers) t.join();
  for (int s = 0; s < kStreams; ++s) {
    EXPECT_EQ(received[s], kFrames) << "stream " << s;
    EXPECT_TRUE(in_order[s]) << "stream " << s;
  }
  EXPECT_EQ(ch->stats().resyncs, 0);
}

}  // namespace
}  // namespace stereomap::viewer
