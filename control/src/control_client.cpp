#include "dmu/control/control_client.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <sstream>

namespace dmu {

std::uint64_t new_command_id() {
  // A random base per process and a counter: unique within the process by construction,
  // across processes by chance of 2^-64. The clock is mixed in because random_device may be
  // deterministic on some platforms.
  static const std::uint64_t base = [] {
    std::random_device rd;
    std::uint64_t b = (std::uint64_t{rd()} << 32) ^ rd();
    b ^= static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
    return b;
  }();
  static std::atomic<std::uint64_t> counter{0};
  // splitmix64 of base + n: consecutive ids look unrelated, which keeps them distinct from
  // another process's ids even when the two bases are close.
  std::uint64_t z = base + 0x9E3779B97F4A7C15ull * (counter.fetch_add(1) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return z == 0 ? 1 : z;
}

std::optional<ControlAnswer> wait_answer(ControlBus& bus, std::string_view issuer,
                                         std::uint64_t command_id, Clock::duration timeout,
                                         std::vector<EventData>* others) {
  const auto deadline = Clock::now() + timeout;
  while (auto e = bus.next_event(deadline)) {
    const bool answer =
        e->kind == EventKind::ControlApplied || e->kind == EventKind::ControlRefused;
    if (answer && e->command_id == command_id && e->issuer == issuer)
      return ControlAnswer{e->kind == EventKind::ControlApplied, e->text, e->tick};
    if (e->kind == EventKind::SessionStopped)
      return ControlAnswer{false, "the session stopped (" + e->text + ") before applying it",
                           e->tick};
    if (others) others->push_back(std::move(*e));
  }
  return std::nullopt;
}

std::optional<ControlAnswer> send_and_wait(ControlBus& bus, ControlData command,
                                           Clock::duration timeout, std::string_view default_issuer,
                                           std::vector<EventData>* others) {
  if (command.issuer.empty()) command.issuer = std::string(default_issuer);
  if (command.command_id == 0) command.command_id = new_command_id();
  // What came before the send cannot be about it; a SessionStopped among it is an earlier
  // session's, or this one's, which the caller sees in the status.
  const auto now = Clock::now();
  while (auto e = bus.next_event(now))
    if (others) others->push_back(std::move(*e));
  bus.send(command);
  return wait_answer(bus, command.issuer, command.command_id, timeout, others);
}

namespace {

// Columns padded to their widest cell; the last column is not padded (it is free text).
class Table {
 public:
  explicit Table(std::vector<std::string> header, std::vector<bool> right = {})
      : right_(std::move(right)) {
    right_.resize(header.size(), false);
    rows_.push_back(std::move(header));
  }
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  std::string str(const std::string& indent = "") const {
    std::vector<std::size_t> width(rows_.front().size(), 0);
    for (const auto& r : rows_)
      for (std::size_t c = 0; c < r.size() && c < width.size(); ++c)
        width[c] = std::max(width[c], display_width(r[c]));
    std::string out;
    for (const auto& r : rows_) {
      std::string line = indent;
      for (std::size_t c = 0; c < r.size(); ++c) {
        const std::size_t pad = width[c] - display_width(r[c]);
        const bool last = c + 1 == r.size();
        if (right_[c]) line.append(pad, ' ');
        line += r[c];
        if (!right_[c] && !last) line.append(pad, ' ');
        if (!last) line += "  ";
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      out += line + '\n';
    }
    return out;
  }

 private:
  // UTF-8 code points, so that an id or host with a non-ASCII letter keeps the columns.
  static std::size_t display_width(const std::string& s) {
    std::size_t n = 0;
    for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
    return n;
  }
  std::vector<bool> right_;
  std::vector<std::vector<std::string>> rows_;
};

std::string number(double v, int significant = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}

std::string alive_cell(const AgentRow& a) {
  if (a.alive) return "alive";
  // The host is known once the agent has announced itself: before that it has not come yet.
  return a.host.empty() ? "absent" : "LOST";
}

}  // namespace

std::string format_waypoints(const std::vector<Waypoint>& waypoints) {
  if (waypoints.empty()) return "no intermediate targets\n";
  // The orientation columns only when some target has one: most have none.
  const bool oriented = std::any_of(waypoints.begin(), waypoints.end(),
                                    [](const Waypoint& w) { return w.orientation.has_value(); });
  Table t = oriented
                ? Table({"#", "ACTOR", "X", "Y", "Z", "TOL", "RPY(DEG)", "OTOL", "LABEL", "ARMED"},
                        {true, false, true, true, true, true, false, true, false, false})
                : Table({"#", "ACTOR", "X", "Y", "Z", "TOL", "LABEL", "ARMED"},
                        {true, false, true, true, true, true, false, false});
  // The index is the one `target remove INDEX --actor A` takes: counted per actor.
  std::vector<std::pair<std::string, int>> per_actor;
  for (const auto& w : waypoints) {
    int index = 0;
    bool found = false;
    for (auto& [actor, n] : per_actor)
      if (actor == w.actor) {
        index = n++;
        found = true;
      }
    if (!found) per_actor.emplace_back(w.actor, 1);
    constexpr double deg = 180.0 / std::numbers::pi;
    const std::string rpy = w.orientation ? number((*w.orientation)[0] * deg) + "/" +
                                                number((*w.orientation)[1] * deg) + "/" +
                                                number((*w.orientation)[2] * deg)
                                          : "-";
    std::vector<std::string> row = {std::to_string(index), w.actor,     number(w.x),
                                    number(w.y),           number(w.z), number(w.tolerance)};
    if (oriented) {
      row.push_back(rpy);
      row.push_back(w.orientation ? number(w.orientation_tolerance * deg) : "-");
    }
    row.push_back(w.label.empty() ? "-" : w.label);
    row.push_back(w.armed ? "yes" : "no");
    t.add(std::move(row));
  }
  return "intermediate targets (the first of an actor is its active one):\n" + t.str("  ");
}

std::string format_agent_table(const SessionStatusData& st) {
  std::ostringstream os;
  os << "session " << (st.session_id.empty() ? "?" : st.session_id);
  if (!st.scenario.empty()) os << " (" << st.scenario << ")";
  os << "\n";
  Table t({"ID", "KIND", "ACTOR", "HOST", "RATE", "STATE", "ALIVE", "CONTRIB", "LAST", "SIZE",
           "LATE", "MESSAGE"},
          {false, false, false, false, true, false, false, true, true, true, true, false});
  for (const auto& a : st.agents)
    t.add({a.id, a.kind, a.actor, a.host.empty() ? "-" : a.host, std::to_string(a.rate),
           a.paused ? "Pause" : "Work", alive_cell(a), std::to_string(a.contributions),
           a.contributions ? std::to_string(a.last_tick) : "-",
           a.contributions ? number(a.last_size, 3) : "-", std::to_string(a.late), a.message});
  if (st.agents.empty())
    os << "no agents\n";
  else
    os << t.str();
  os << "Δpos " << number(st.delta_pos) << " m   Δor "
     << number(st.delta_or * 180 / std::numbers::pi) << " deg   phase " << to_string(st.phase)
     << "   tick " << st.tick << "\n";
  if (!st.result.empty()) os << "result: " << st.result << "\n";
  os << format_waypoints(st.waypoints);
  return os.str();
}

std::string format_event(const EventData& e) {
  std::ostringstream os;
  os << "tick " << e.tick << "  " << to_string(e.kind);
  if (!e.agent_id.empty()) os << "  [" << e.agent_id << "]";
  os << "  " << e.text;
  if (e.command_id != 0 || !e.issuer.empty())
    os << "  (" << e.issuer << " #" << e.command_id << ")";
  return os.str();
}

}  // namespace dmu
