// dmu-operator: the human operator as one more agent of a session (paper §III.B). Reads a
// SpaceMouse through spacenavd (libspnav), the keyboard of its terminal, or a recording; maps the
// deflection onto the DOFs the scenario gives the operator agent; publishes it as a contribution
// the blackboard normalises like any other; buttons (keys) place intermediate targets.

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <iostream>
#include <thread>

#include "dmu/agents/agent_runtime.hpp"
#include "dmu/agents/operator.hpp"
#include "dmu/common/signals.hpp"
#include "dmu/dds/cli.hpp"
#include "dmu/dds/dds_bus.hpp"
#include "spnav_device.hpp"

namespace {

// The SpaceMouse: reconnects to spacenavd until stopped. A lost connection zeroes the input
// at once (the deadman) and says so; the agent keeps answering, with nothing to do.
void read_spacemouse(dmu::LiveInput& input, const std::atomic<bool>& stop, bool quiet) {
  dmu::SpnavDevice device;
  std::vector<dmu::InputEvent> events;
  std::string said;
  std::string lost;  // why the last connection ended, kept in the status while reconnecting
  while (!stop.load()) {
    if (!device.is_open()) {
      std::string why;
      if (!device.open(why)) {
        if (why != said) {
          std::cerr << "dmu-operator: " << why << " (retrying every second)\n";
          said = why;
        }
        input.set_status(lost.empty() ? "no SpaceMouse: " + why : lost + "; " + why);
        for (int i = 0; i < 10 && !stop.load(); ++i)
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      said.clear();
      lost.clear();
      const std::string name = device.device_name().empty() ? "a device" : device.device_name();
      if (!quiet)
        std::cerr << "dmu-operator: reading " << name << " through spacenavd at "
                  << device.socket_path() << " (protocol " << device.protocol() << ")\n";
      input.set_status("SpaceMouse: " + name);
    }
    events.clear();
    const bool alive = device.poll(events, std::chrono::milliseconds(100));
    for (const auto& e : events) input.push(e);
    // An unplugged SpaceMouse (spacenavd still there): its zero motion is in `events`.
    while (auto news = device.take_device_news()) {
      std::cerr << "dmu-operator: " << *news << "\n";
      input.set_status(*news);
    }
    if (!alive) {
      lost = "spacenavd lost (" + device.last_error() + "): input zeroed";
      std::cerr << "dmu-operator: " << lost << "; reconnecting\n";
      input.lost(lost);
      device.close();
      // Give the loss a moment in the status before the first retry's news replaces it.
      for (int i = 0; i < 5 && !stop.load(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
}

// The terminal's keyboard: a key deflects its axis fully for `hold` seconds (the terminal's
// auto-repeat keeps it held), space stops everything, p and n are the two buttons.
struct KeyAxis {
  char key;
  int axis;
  double sign;
};
constexpr KeyAxis kKeys[] = {
    {'d', 0, 1},  {'a', 0, -1},  // x: right / left
    {'w', 2, -1}, {'s', 2, 1},   // y: forward / back (spacenavd's z points at the user)
    {'r', 1, 1},  {'f', 1, -1},  // z: up / down
    {'q', 4, 1},  {'e', 4, -1},  // yaw: turn left / right
    {'j', 3, 1},  {'l', 3, -1},  // roll
    {'i', 5, 1},  {'k', 5, -1},  // pitch
};
constexpr const char* kKeyHelp =
    "keys: w/s forward/back, a/d left/right, q/e turn left/right, r/f up/down, j/l roll,\n"
    "      i/k pitch, space stop, p intermediate target here, n next intermediate target";

class RawTerminal {
 public:
  RawTerminal() {
    if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));  // ISIG stays: Ctrl-C still stops
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (active_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

 private:
  termios saved_{};
  bool active_ = false;
};

void read_keyboard(dmu::LiveInput& input, const std::atomic<bool>& stop, double hold,
                   const std::atomic<int>& place_button, const std::atomic<int>& next_button) {
  using Clock = std::chrono::steady_clock;
  std::array<double, 6> axes{};
  std::array<Clock::time_point, 6> until{};
  input.set_status("keyboard");
  while (!stop.load()) {
    pollfd p{STDIN_FILENO, POLLIN, 0};
    const int n = ::poll(&p, 1, 20);
    bool changed = false;
    if (n > 0 && (p.revents & (POLLIN | POLLHUP))) {
      char buf[64];
      const ssize_t got = ::read(STDIN_FILENO, buf, sizeof buf);
      if (got < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (got <= 0) {
        input.lost("keyboard input closed: input zeroed");
        return;
      }
      for (ssize_t i = 0; i < got; ++i) {
        const char c = buf[i];
        if (c == ' ') {
          axes = {};
          changed = true;
        } else if (c == 'p' || c == 'n') {
          const int b = c == 'p' ? place_button.load() : next_button.load();
          input.push(dmu::InputEvent{dmu::InputKind::Press, {}, b});
          input.push(dmu::InputEvent{dmu::InputKind::Release, {}, b});
        }
        for (const auto& k : kKeys)
          if (c == k.key) {
            const auto a = static_cast<std::size_t>(k.axis);
            changed = changed || axes[a] != k.sign * dmu::kFullDeflection;
            axes[a] = k.sign * dmu::kFullDeflection;
            until[a] = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(hold));
          }
      }
    }
    for (std::size_t a = 0; a < 6; ++a)
      if (axes[a] != 0.0 && Clock::now() >= until[a]) {
        axes[a] = 0.0;
        changed = true;
      }
    if (changed) input.push(dmu::InputEvent{dmu::InputKind::Motion, axes, 0});
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-operator: the human operator agent of dmu-agents. Joins a session as the agent the\n"
      "scenario declares with kind 'operator', reads a SpaceMouse (spacenavd through libspnav;\n"
      "SPNAV_SOCKET names another socket), the terminal's keyboard, or a recording, and\n"
      "contributes the deflection on the DOFs the scenario lets the operator drive. The\n"
      "blackboard normalises it like any agent's: the deflection gives a direction, Δpos and Δor\n"
      "the step. Button 0 (key p) places an intermediate target where the actor stands, button 1\n"
      "(key n) the next one of the agent's params.targets list.\n\n"
      "Axis map (--map, or params.map in the scenario): AXIS:DOF entries, comma separated, axes\n"
      "tx ty tz rx ry rz in spacenavd's frame (x right, y up, z toward you), an optional sign or\n"
      "weight before the axis. Default: tx:x,-tz:y,ty:z,rx:roll,-rz:pitch,ry:yaw (or theta), for\n"
      "the DOFs the operator agent drives.\n\n"
      "Record a session with --record FILE; replay it with --replay FILE (by tick: the same\n"
      "contributions at the same ticks, so a lockstep run repeats exactly)."};
  std::string id = "operator";
  std::string input_kind = "spacemouse";
  std::string replay;
  std::string clock = "ticks";
  std::string record;
  std::string map;
  double dead_zone = -1;
  double sensitivity = -1;
  double crosstalk = -1;
  double key_hold = 0.5;
  dmu::dds::CliOptions dds_cli;
  bool linger = false;
  bool quiet = false;
  app.add_option("--id", id, "agent id, as in the scenario (default: operator)");
  app.add_option("--input", input_kind, "spacemouse (default) or keyboard")
      ->check(CLI::IsMember({"spacemouse", "keyboard"}));
  app.add_option("--replay", replay, "replay a recording instead of reading a device")
      ->check(CLI::ExistingFile);
  app.add_option("--clock", clock,
                 "replay by ticks (default: deterministic) or by time (as it was recorded)")
      ->check(CLI::IsMember({"ticks", "time"}));
  app.add_option("--record", record, "write every input event applied, with its tick, to FILE");
  app.add_option("--map", map, "axis map, e.g. 'tx:x,-tz:y,ry:theta' (default: the scenario's)");
  app.add_option("--dead-zone", dead_zone,
                 "device units below which a deflection counts as none (default: the "
                 "scenario's, else 20 of about 350)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--sensitivity", sensitivity, "scales the device's values before the dead zone")
      ->check(CLI::Range(1e-6, 1e6));
  app.add_option("--crosstalk", crosstalk,
                 "drop translation or rotation when it is below this fraction of the other "
                 "(a SpaceMouse's crosstalk; default the scenario's, else 0.3; 0 keeps both)")
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--key-hold", key_hold,
                 "keyboard: seconds a key press holds its axis (auto-repeat extends it)")
      ->check(CLI::Range(0.05, 10.0));
  dds_cli.add_to(app);
  app.add_flag("--linger", linger, "stay for the next session instead of exiting when one ends");
  app.add_flag("-q,--quiet", quiet, "print errors only");
  CLI11_PARSE(app, argc, argv);

  if (linger && (!replay.empty() || !record.empty())) {
    std::cerr << "dmu-operator: --linger cannot go with --replay or --record: a recording is of "
                 "one session (its ticks start at 0)\n";
    return 2;
  }
  std::vector<dmu::AxisBinding> bindings;
  try {
    if (!map.empty()) bindings = dmu::parse_bindings(map);
  } catch (const std::invalid_argument& e) {
    std::cerr << "dmu-operator: --map: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<dmu::InputSource> source;
  dmu::LiveInput* live = nullptr;
  try {
    if (!replay.empty()) {
      auto events = dmu::load_recording(replay);
      if (!quiet)
        std::cerr << "dmu-operator: replaying " << events.size() << " events of " << replay
                  << " by " << clock << "\n";
      source = std::make_unique<dmu::ReplayInput>(
          std::move(events),
          clock == "ticks" ? dmu::ReplayInput::Clock::Ticks : dmu::ReplayInput::Clock::Time);
    } else {
      auto l = std::make_unique<dmu::LiveInput>();
      live = l.get();
      source = std::move(l);
    }
  } catch (const dmu::InputFileError& e) {
    std::cerr << "dmu-operator: " << e.what() << "\n";
    return 2;
  }
  std::ofstream record_file;
  if (!record.empty()) {
    record_file.open(record, std::ios::trunc);
    if (!record_file) {
      std::cerr << "dmu-operator: cannot write the recording " << record << "\n";
      return 2;
    }
    dmu::write_recording_header(record_file);
  }

  const std::atomic<bool>& stop = dmu::common::stop_on_signals();
  // libspnav writes to its socket with write(2): a spacenavd that dies mid-request must not
  // kill the bridge.
  dmu::common::ignore_broken_pipes();
  // Set when the session's params are known, read by the keyboard thread.
  std::atomic<int> place_button{0}, next_button{1};
  std::unique_ptr<RawTerminal> terminal;
  std::thread reader;
  std::atomic<bool> reader_stop{false};
  int code = 0;
  try {
    dmu::dds::DdsOptions options = dds_cli.options();
    dmu::dds::DdsAgentBus bus(options, id);
    dmu::AgentOptions ao = dmu::dds::agent_process_options(id, "operator", linger, quiet);
    ao.make = [&](const dmu::SessionDescription& d,
                  std::size_t index) -> std::unique_ptr<dmu::AgentAlgorithm> {
      dmu::OperatorParams p = dmu::operator_params(d, index);
      if (!bindings.empty()) p.mapping.axes = bindings;
      if (dead_zone >= 0) p.mapping.dead_zone = dead_zone;
      if (sensitivity > 0) p.mapping.sensitivity = sensitivity;
      if (crosstalk >= 0) p.mapping.crosstalk = crosstalk;
      place_button = p.mapping.place_button.value_or(0);
      next_button = p.mapping.next_button.value_or(1);
      if (!quiet) {
        std::string mapping;
        for (const auto& b : p.mapping.axes)
          mapping += (mapping.empty() ? "" : ",") + std::string(b.weight < 0 ? "-" : "") +
                     (std::abs(b.weight) != 1.0 ? std::to_string(std::abs(b.weight)) : "") +
                     dmu::axis_names()[static_cast<std::size_t>(b.axis)] + ":" + b.dof;
        std::cerr << "dmu-operator: driving '" << d.model.actors[p.actor].name << "' with "
                  << mapping << " (dead zone " << p.mapping.dead_zone << ")\n";
      }
      return std::make_unique<dmu::OperatorAgent>(d, index, std::move(p), *source,
                                                  record.empty() ? nullptr : &record_file);
    };
    if (live) {
      if (input_kind == "keyboard") {
        terminal = std::make_unique<RawTerminal>();
        if (!quiet) std::cerr << "dmu-operator: " << kKeyHelp << "\n";
        reader = std::thread(
            [&] { read_keyboard(*live, reader_stop, key_hold, place_button, next_button); });
      } else {
        reader = std::thread([&] { read_spacemouse(*live, reader_stop, quiet); });
      }
    }
    code = dmu::run_agent(bus, ao, stop);
  } catch (const std::exception& e) {
    std::cerr << "dmu-operator " << id << ": " << e.what() << "\n";
    code = 1;
  }
  reader_stop.store(true);
  if (reader.joinable()) reader.join();
  return code;
}
