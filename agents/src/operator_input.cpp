#include "dmu/agents/operator_input.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>

#include "dmu/common/number_text.hpp"

namespace dmu {

std::vector<RecordedEvent> parse_recording(std::istream& in, const std::string& source) {
  std::vector<RecordedEvent> events;
  std::string line;
  std::size_t number = 0;
  auto fail = [&](const std::string& why) {
    throw InputFileError(source + ":" + std::to_string(number) + ": " + why + " (line: '" + line +
                         "'; expected 'TICK TIME motion TX TY TZ RX RY RZ', 'TICK TIME press N' "
                         "or 'TICK TIME release N')");
  };
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    std::istringstream words(line.substr(0, hash));
    std::string first;
    if (!(words >> first)) continue;  // blank or comment
    RecordedEvent e;
    {
      const auto r = std::from_chars(first.data(), first.data() + first.size(), e.tick);
      if (r.ec != std::errc{} || r.ptr != first.data() + first.size())
        fail("the tick must be a whole number >= 0");
    }
    std::string kind;
    if (!(words >> e.time) || !std::isfinite(e.time) || e.time < 0)
      fail("the time must be a finite number of seconds >= 0");
    if (!(words >> kind)) fail("no event kind");
    if (kind == "motion") {
      e.event.kind = InputKind::Motion;
      for (auto& a : e.event.axes)
        if (!(words >> a) || !std::isfinite(a) || std::abs(a) > kMaxAxisValue)
          fail("motion needs six finite axis values within +-" +
               std::to_string(static_cast<int>(kMaxAxisValue)));
    } else if (kind == "press" || kind == "release") {
      e.event.kind = kind == "press" ? InputKind::Press : InputKind::Release;
      if (!(words >> e.event.button) || e.event.button < 0 || e.event.button > 63)
        fail("a button number in 0..63 is needed");
    } else {
      fail("unknown event kind '" + kind + "'");
    }
    std::string extra;
    if (words >> extra) fail("unexpected '" + extra + "' after the event");
    if (!events.empty()) {
      if (e.tick < events.back().tick) fail("ticks must not decrease");
      if (e.time < events.back().time) fail("times must not decrease");
    }
    events.push_back(e);
  }
  if (in.bad()) throw InputFileError(source + ": read error");
  return events;
}

std::vector<RecordedEvent> load_recording(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputFileError("cannot open the input recording " + path);
  return parse_recording(in, path);
}

void write_recording_header(std::ostream& out) {
  out << "# dmu-operator input recording: TICK TIME_S motion TX TY TZ RX RY RZ | press N | "
         "release N\n";
}

void write_recorded_event(std::ostream& out, const RecordedEvent& e) {
  char time[32];
  std::snprintf(time, sizeof time, "%.3f", e.time);
  out << e.tick << ' ' << time << ' ';
  switch (e.event.kind) {
    case InputKind::Motion:
      out << "motion";
      for (double a : e.event.axes) out << ' ' << common::shortest(a);
      break;
    case InputKind::Press:
      out << "press " << e.event.button;
      break;
    case InputKind::Release:
      out << "release " << e.event.button;
      break;
  }
  out << '\n';
}

}  // namespace dmu
