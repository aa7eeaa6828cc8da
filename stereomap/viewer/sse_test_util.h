#pragma once
// Test helper: splits Server-Sent-Event text into events (id, event name, data), the way a
// browser's EventSource does for the fields stereomap sends: an event's `data:` lines joined by
// '\n', without the last one's. Comments (": ...") are dropped.

#include <string>
#include <string_view>
#include <vector>

namespace stereomap::viewer {

struct SseEvent {
  std::string id;
  std::string event = "message";
  std::string data;
};

inline std::vector<SseEvent> parse_sse(std::string_view text) {
  std::vector<SseEvent> events;
  SseEvent current;
  bool any = false;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) break;  // an incomplete line: not an event yet
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    if (line.empty()) {
      // The data buffer's last line end is dropped (the EventSource dispatch rule).
      if (current.data.ends_with('\n')) current.data.pop_back();
      if (any) events.push_back(current);
      current = SseEvent{};
      any = false;
      continue;
    }
    if (line.front() == ':') continue;
    const std::size_t colon = line.find(':');
    const std::string_view field = line.substr(0, colon);
    std::string_view value = colon == std::string_view::npos ? "" : line.substr(colon + 1);
    if (!value.empty() && value.front() == ' ') value.remove_prefix(1);
    if (field == "id") current.id = value;
    else if (field == "event") current.event = value;
    else if (field == "data") current.data.append(value).push_back('\n');  // lines joined by '\n'
    else continue;  // retry: and unknown fields do not make an event
    any = true;
  }
  return events;
}

}  // namespace stereomap::viewer
