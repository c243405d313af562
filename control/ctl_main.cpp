// dmu-ctl: the control channel from a shell. Shows the blackboard's agent table (the master
// agent window of the paper's Fig. 13), pauses and resumes agents, changes rates and Δpos/Δor,
// places and removes intermediate targets, moves an actor, starts, stops and resets a session,
// and follows the events. Each command waits for the blackboard's answer.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <array>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dmu/common/signals.hpp"
#include "dmu/control/control_client.hpp"
#include "dmu/dds/cli.hpp"
#include "dmu/dds/dds_bus.hpp"

namespace {

// Exit codes (also in --help).
constexpr int kApplied = 0;
constexpr int kRefused = 1;
constexpr int kBadInput = 2;
constexpr int kNoBlackboard = 3;
constexpr int kNoAnswer = 4;

// Thrown for command-line input that cannot be sent: exit 2.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Thrown when no blackboard answers on the domain: exit 3.
struct NoBlackboard : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A whole string as a number: "1.5x" or "" is not one (std::stod would take "1.5").
std::optional<double> parse_double(const std::string& s) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  const char* begin = s.data();
  if (begin != end && *begin == '+') ++begin;  // from_chars refuses a leading '+'
  const auto r = std::from_chars(begin, end, v);
  if (r.ec != std::errc() || r.ptr != end) return std::nullopt;
  return v;
}

double finite_number(const std::string& s, const std::string& what) {
  const auto v = parse_double(s);
  if (!v) throw BadInput(what + " must be a number, not '" + s + "'");
  if (!std::isfinite(*v)) throw BadInput(what + " must be finite, not '" + s + "'");
  return *v;
}

std::optional<std::uint64_t> parse_unsigned(const std::string& s) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

// DOF=VALUE; VALUE in the DOF's unit (m or rad), or with a "deg" suffix in degrees: the
// control client does not know which DOFs are rotational, so the unit is written, not guessed.
std::pair<std::string, double> dof_value(const std::string& arg) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == arg.size())
    throw BadInput("expected DOF=VALUE (e.g. x=1.5 or theta=30deg), not '" + arg + "'");
  const std::string dof = arg.substr(0, eq);
  std::string text = arg.substr(eq + 1);
  double scale = 1.0;
  auto strip = [&](std::string_view suffix) {
    if (text.size() > suffix.size() && text.ends_with(suffix)) {
      text.resize(text.size() - suffix.size());
      return true;
    }
    return false;
  };
  if (strip("deg"))
    scale = std::numbers::pi / 180.0;
  else
    strip("rad");
  return {dof, finite_number(text, "the value of '" + dof + "'") * scale};
}

std::string issuer_name() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return "dmu-ctl@" + std::string(host) + ":" + std::to_string(getpid());
}

std::string seconds_text(double s) {
  std::ostringstream os;
  os << s;
  return os.str();
}

class Ctl {
 public:
  Ctl(dmu::dds::DdsOptions dds, double timeout)
      : dds_(std::move(dds)), timeout_(timeout), issuer_(issuer_name()) {}

  // Waits for a blackboard that hears us; NoBlackboard (exit 3) when none does in time.
  dmu::ControlBus& bus() {
    if (bus_) return *bus_;
    bus_ = std::make_unique<dmu::dds::DdsControlBus>(dds_);
    if (!bus_->connected(deadline()))
      throw NoBlackboard("no blackboard on DDS domain " + std::to_string(dds_.domain) +
                         " (is dmu-blackboard running? same --domain?)");
    return *bus_;
  }

  dmu::SessionStatusData status() {
    auto st = bus().status(deadline());
    if (!st)  // connected() needs a status, so this is a blackboard gone meanwhile
      throw NoBlackboard("the blackboard on DDS domain " + std::to_string(dds_.domain) +
                         " went away");
    return *st;
  }

  int send(dmu::ControlData c) {
    const dmu::SessionStatusData st = status();
    if (st.phase == dmu::SessionPhase::Stopped) {
      std::cerr << "refused: the session has ended (" << st.result << ")\n";
      return kRefused;
    }
    const auto answer = dmu::send_and_wait(bus(), std::move(c), timeout(), issuer_);
    if (!answer) {
      const dmu::SessionStatusData now = status();
      std::cerr << "dmu-ctl: no answer from the blackboard within " << seconds_text(timeout_)
                << " s (session " << to_string(now.phase) << " at tick " << now.tick
                << "; commands apply at its next tick)\n";
      return kNoAnswer;
    }
    if (answer->applied) {
      std::cout << "applied at tick " << answer->tick << ": " << answer->text << "\n";
      return kApplied;
    }
    std::cerr << "refused: " << answer->text << "\n";
    return kRefused;
  }

  int list(bool watch) {
    if (!watch) {
      std::cout << dmu::format_agent_table(status());
      return kApplied;
    }
    const std::atomic<bool>& stop = dmu::common::stop_on_signals();
    const bool tty = ::isatty(1) != 0;
    std::string shown;
    while (!stop.load()) {
      const auto st = bus().status(dmu::Clock::now());
      if (st) {
        const std::string text = dmu::format_agent_table(*st);
        if (text != shown) {
          shown = text;
          if (tty)
            std::cout << "\033[H\033[2J";  // a terminal: the table in place
          else
            std::cout << "--- " << clock_text() << "\n";
          std::cout << text << std::flush;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return kApplied;
  }

  int targets() {
    std::cout << dmu::format_waypoints(status().waypoints);
    return kApplied;
  }

  int events() {
    const std::atomic<bool>& stop = dmu::common::stop_on_signals();
    dmu::ControlBus& b = bus();
    while (!stop.load())
      if (auto e = b.next_event(dmu::Clock::now() + std::chrono::milliseconds(100)))
        std::cout << dmu::format_event(*e) << std::endl;
    return kApplied;
  }

 private:
  dmu::Clock::time_point deadline() const { return dmu::Clock::now() + timeout(); }
  dmu::Clock::duration timeout() const {
    return std::chrono::duration_cast<dmu::Clock::duration>(
        std::chrono::duration<double>(timeout_));
  }
  static std::string clock_text() {
    const std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof buf, "%H:%M:%S", std::localtime(&t));
    return buf;
  }

  dmu::dds::DdsOptions dds_;
  double timeout_;
  std::string issuer_;
  std::unique_ptr<dmu::dds::DdsControlBus> bus_;
};

dmu::ControlData command(dmu::ControlCommand c) {
  dmu::ControlData d;
  d.command = c;
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-ctl: the control channel of a dmu-agents session. Shows the blackboard's agent\n"
      "table and sends it commands; each command waits for the blackboard's answer, given at\n"
      "its next tick.\n\n"
      "Exit codes: 0 applied (or shown), 1 refused by the blackboard (the reason is printed),\n"
      "2 bad command line, 3 no blackboard on the DDS domain, 4 no answer within --timeout."};
  app.footer(
      "\nCommands:\n"
      "  list [--watch]                      the agent table; --watch: again on every change\n"
      "  pause ID | work ID                  stop scheduling an agent / schedule it again\n"
      "  rate ID N                           the agent acts every N-th tick (N >= 1)\n"
      "  deltas [--pos M] [--or DEG]         step lengths; the one not given is kept\n"
      "  target add (NAME | X Y [Z]) [--actor A] [--tolerance M] [--rpy R P Y]\n"
      "             [--orientation-tolerance DEG]   --rpy: roll pitch yaw in degrees\n"
      "  target remove (INDEX | all) [--actor A]\n"
      "  targets                             the intermediate targets\n"
      "  move [ACTOR] DOF=VALUE...           e.g. move mobile x=1.5 theta=30deg\n"
      "  start | stop | reset\n"
      "  events                              the events as they come, until Ctrl-C\n"
      "Run dmu-ctl COMMAND --help for a command's options.");
  app.require_subcommand(1);
  app.fallthrough();  // global options after the subcommand too: dmu-ctl list --domain 5

  dmu::dds::CliOptions dds_cli;
  double timeout = 5.0;
  dds_cli.add_to(app);
  app.add_option("--timeout", timeout,
                 "seconds to wait for the blackboard, then for its answer (default 5)")
      ->check(CLI::PositiveNumber);

  bool watch = false;
  auto* list =
      app.add_subcommand("list", "print the agent table (Fig. 13: the master agent window)");
  list->add_flag("-w,--watch", watch, "reprint it on every change until Ctrl-C");

  std::string agent_id;
  auto* pause = app.add_subcommand("pause", "pause an agent: it is no longer scheduled");
  pause->add_option("ID", agent_id, "agent id")->required();
  auto* work = app.add_subcommand("work", "let a paused agent work again");
  work->add_option("ID", agent_id, "agent id")->required();

  std::string rate_text;
  auto* rate = app.add_subcommand("rate", "set an agent's activity rate: it acts every N-th tick");
  rate->add_option("ID", agent_id, "agent id")->required();
  rate->add_option("N", rate_text, "period in ticks, an integer >= 1")->required();

  std::string pos_text, or_text;
  auto* deltas = app.add_subcommand(
      "deltas", "set the step lengths Δpos and Δor; the one not given keeps its value");
  deltas->add_option("--pos", pos_text, "Δpos in metres (> 0)");
  deltas->add_option("--or", or_text, "Δor in degrees (> 0)");

  std::string actor;
  std::string tolerance_text;
  std::vector<std::string> where;
  std::string which;
  auto* target = app.add_subcommand("target", "place or remove intermediate targets");
  target->require_subcommand(1);
  auto* target_add = target->add_subcommand(
      "add", "add an intermediate target: the actor's attraction goal until it gets there");
  target_add->add_option("WHERE", where, "a scenario target's NAME, or X Y [Z] in metres")
      ->required()
      ->expected(1, 3);
  target_add->add_option("--actor", actor, "the actor (default: the only one, or the goal's)");
  target_add->add_option("--tolerance", tolerance_text,
                         "metres within which it counts as reached (default: the goal's)");
  std::vector<std::string> rpy_text;
  std::string orientation_tolerance_text;
  target_add
      ->add_option("--rpy", rpy_text,
                   "roll pitch yaw in degrees (R = Rz(yaw) Ry(pitch) Rx(roll)): reached only "
                   "with the actor turned so (default: a NAME's orientation, else none)")
      ->expected(3);
  target_add->add_option("--orientation-tolerance", orientation_tolerance_text,
                         "degrees within which the orientation counts as reached (default: "
                         "the goal's, else 5)");
  auto* target_remove = target->add_subcommand("remove", "remove intermediate targets");
  target_remove->add_option("WHICH", which, "INDEX (as `targets` shows it) or all")->required();
  target_remove->add_option("--actor", actor, "only this actor's (default: every actor's)");
  auto* targets = app.add_subcommand("targets", "list the intermediate targets");

  std::vector<std::string> move_args;
  auto* move = app.add_subcommand(
      "move",
      "set an actor's DOFs (clamped to their limits): move [ACTOR] DOF=VALUE...\n"
      "VALUE in the DOF's unit (m, rad) or in degrees with a deg suffix: theta=30deg");
  move->add_option("ARGS", move_args, "[ACTOR] DOF=VALUE...")->required();

  auto* start =
      app.add_subcommand("start", "start a session held for a start (dmu-blackboard --hold)");
  auto* stop = app.add_subcommand("stop", "end the session now (its results are written)");
  auto* reset =
      app.add_subcommand("reset", "back to the start configuration, intermediate targets removed");
  auto* events =
      app.add_subcommand("events", "print the blackboard's events as they come, until Ctrl-C");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, or the error with a hint
    return code == 0 ? 0 : kBadInput;
  }

  try {
    Ctl ctl(dds_cli.options("dmu-ctl"), timeout);
    if (*list) return ctl.list(watch);
    if (*targets) return ctl.targets();
    if (*events) return ctl.events();
    if (*pause || *work) {
      auto c = command(*pause ? dmu::ControlCommand::PauseAgent : dmu::ControlCommand::WorkAgent);
      c.agent_id = agent_id;
      return ctl.send(c);
    }
    if (*rate) {
      // 0 is a number: the blackboard refuses it with its own reason. What is not an
      // unsigned integer cannot even be sent.
      const auto n = parse_unsigned(rate_text);
      if (!n || *n > std::numeric_limits<std::uint32_t>::max())
        throw BadInput("a rate is an integer >= 1 (a period in ticks), not '" + rate_text + "'");
      auto c = command(dmu::ControlCommand::SetRate);
      c.agent_id = agent_id;
      c.rate = static_cast<std::uint32_t>(*n);
      return ctl.send(c);
    }
    if (*deltas) {
      if (pos_text.empty() && or_text.empty()) throw BadInput("give --pos M and/or --or DEG");
      std::optional<double> pos, orient;
      if (!pos_text.empty()) pos = finite_number(pos_text, "--pos");
      if (!or_text.empty()) orient = finite_number(or_text, "--or") * std::numbers::pi / 180.0;
      auto c = command(dmu::ControlCommand::SetDeltas);
      if (!pos || !orient) {
        const auto st = ctl.status();
        c.delta_pos = pos.value_or(st.delta_pos);
        c.delta_or = orient.value_or(st.delta_or);
      } else {
        c.delta_pos = *pos;
        c.delta_or = *orient;
      }
      return ctl.send(c);
    }
    if (*target_add) {
      auto c = command(dmu::ControlCommand::AddWaypoint);
      c.actor = actor;
      const bool name = where.size() == 1 && !parse_double(where[0]);
      if (name) {
        c.target = where[0];
      } else {
        if (where.size() < 2)
          throw BadInput("target add takes a target NAME or X Y [Z], not the number '" + where[0] +
                         "' alone");
        for (std::size_t i = 0; i < where.size(); ++i)
          c.values.push_back(finite_number(where[i], std::string(1, "XYZ"[i])));
      }
      if (!tolerance_text.empty()) {
        c.tolerance = finite_number(tolerance_text, "--tolerance");
        if (c.tolerance == 0.0)
          throw BadInput("--tolerance must be > 0 (leave it out for the goal's tolerance)");
      }
      if (!rpy_text.empty()) {
        std::array<double, 3> rpy{};
        for (std::size_t k = 0; k < 3; ++k)
          rpy[k] = finite_number(rpy_text[k], std::string("--rpy ") + "RPY"[k]) * std::numbers::pi /
                   180.0;
        c.orientation = rpy;
      }
      if (!orientation_tolerance_text.empty()) {
        c.orientation_tolerance =
            finite_number(orientation_tolerance_text, "--orientation-tolerance") *
            std::numbers::pi / 180.0;
        if (c.orientation_tolerance == 0.0)
          throw BadInput(
              "--orientation-tolerance must be > 0 (leave it out for the goal's tolerance)");
      }
      return ctl.send(c);
    }
    if (*target_remove) {
      auto c = command(dmu::ControlCommand::RemoveWaypoint);
      c.actor = actor;
      if (which == "all") {
        c.index = -1;
      } else {
        const auto i = parse_unsigned(which);
        if (!i || *i > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))
          throw BadInput(
              "target remove takes an INDEX (0, 1, ... as `targets` shows) or all, not '" + which +
              "'");
        c.index = static_cast<std::int32_t>(*i);
        if (actor.empty()) {
          // The blackboard counts an index without an actor over every actor's targets;
          // `targets` numbers them per actor. Only with one actor are the two the same.
          std::string first;
          for (const auto& w : ctl.status().waypoints) {
            if (first.empty()) first = w.actor;
            if (w.actor != first)
              throw BadInput("several actors have intermediate targets: name one with --actor");
          }
        }
      }
      return ctl.send(c);
    }
    if (*move) {
      auto c = command(dmu::ControlCommand::MoveActor);
      std::size_t k = 0;
      if (move_args[0].find('=') == std::string::npos) c.actor = move_args[k++];
      if (k == move_args.size()) throw BadInput("move needs at least one DOF=VALUE");
      for (; k < move_args.size(); ++k) {
        auto [dof, value] = dof_value(move_args[k]);
        c.dofs.push_back(dof);
        c.values.push_back(value);
      }
      return ctl.send(c);
    }
    if (*start) return ctl.send(command(dmu::ControlCommand::Start));
    if (*stop) return ctl.send(command(dmu::ControlCommand::Stop));
    if (*reset) return ctl.send(command(dmu::ControlCommand::Reset));
  } catch (const BadInput& e) {
    std::cerr << "dmu-ctl: " << e.what() << "\n";
    return kBadInput;
  } catch (const NoBlackboard& e) {
    std::cerr << "dmu-ctl: " << e.what() << "\n";
    return kNoBlackboard;
  } catch (const std::exception& e) {  // DDS could not start (domain, transport)
    std::cerr << "dmu-ctl: " << e.what() << "\n";
    return kNoBlackboard;
  }
  return kBadInput;
}
