// dmu-journal: what a session's journal holds (results/.../journal.db), as text or CSV — the
// session, its ticks, the trajectory, the contributions, controls and events by tick range.

#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>

#include "dmu/common/number_text.hpp"
#include "dmu/session/journal.hpp"

namespace {

// CSV: a field with a comma, quote or line break in quotes, quotes doubled.
std::string csv(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-journal: read a dmu-agents session journal (results/<scenario>-<date>-<session>/"
      "journal.db,\nwritten by dmu-blackboard) — to export and analyse a session, or to see "
      "where a killed one\nwould resume. Every command prints to standard output."};
  app.require_subcommand(1);
  std::string file;
  std::uint64_t from = 0, to = std::numeric_limits<std::uint64_t>::max();
  auto add_range = [&](CLI::App* c) {
    c->add_option("journal", file, "the journal file")->required()->check(CLI::ExistingFile);
    c->add_option("--from", from, "first tick (default: the first)");
    c->add_option("--to", to, "last tick (default: the last)");
  };
  auto* info = app.add_subcommand("info", "the session: scenario, mode, ticks, how it ended");
  info->add_option("journal", file, "the journal file")->required()->check(CLI::ExistingFile);
  auto* trajectory = app.add_subcommand(
      "trajectory",
      "the trajectory as CSV, as results/.../trajectory.csv (tick, DOFs, contributors)");
  trajectory->add_option("journal", file, "the journal file")->required()->check(CLI::ExistingFile);
  auto* contributions = app.add_subcommand(
      "contributions", "the contributions applied, as CSV (tick, agent, dof, delta)");
  add_range(contributions);
  auto* controls = app.add_subcommand("controls", "the control commands and their answers, as CSV");
  add_range(controls);
  auto* events = app.add_subcommand("events", "the events, as CSV (tick, kind, agent, text)");
  add_range(events);
  CLI11_PARSE(app, argc, argv);

  try {
    const dmu::JournalReader journal(file);
    const dmu::JournalSession& s = journal.session();
    const auto last = journal.last_tick();
    if (to > last.value_or(0)) to = last.value_or(0);
    if (*info) {
      std::cout << "session:   " << s.session_id << "\n"
                << "scenario:  " << s.scenario_name << " (" << s.scenario_source << ")\n"
                << "mode:      " << (s.mode == dmu::Mode::Lockstep ? "lockstep" : "realtime")
                << (s.hold_for_start ? ", held for a start" : "") << "\n"
                << "agents:    ";
      for (std::size_t i = 0; i < s.agents.size(); ++i)
        std::cout << (i ? ", " : "") << s.agents[i].id << " (" << s.agents[i].kind << ")";
      std::cout << "\nticks:     " << journal.tick_count();
      if (last) std::cout << " (" << journal.first_tick().value_or(0) << " to " << *last << ")";
      std::cout << "\n";
      if (const auto end = journal.end())
        std::cout << "ended:     " << end->result << " (exit " << end->exit_code << ")\n";
      else if (last)
        std::cout << "ended:     not yet (running, or killed: dmu-blackboard --resume " << file
                  << " goes on at tick " << *last << ")\n";
    } else if (*trajectory) {
      journal.export_trajectory(std::cout);
    } else if (*contributions) {
      std::cout << "tick,agent,actor,dof,delta,weight\n";
      for (const auto& c : journal.contributions(from, to))
        for (const auto& [dof, delta] : c.deltas)
          std::cout << c.tick << ',' << csv(c.agent_id) << ',' << csv(c.actor) << ',' << csv(dof)
                    << ',' << dmu::common::shortest(delta) << ',' << dmu::common::shortest(c.weight)
                    << '\n';
    } else if (*controls) {
      std::cout << "tick,issuer,command_id,command,agent,applied,answer\n";
      for (const auto& c : journal.controls(from, to))
        std::cout << c.tick << ',' << csv(c.control.issuer) << ',' << c.control.command_id << ','
                  << dmu::to_string(c.control.command) << ',' << csv(c.control.agent_id) << ','
                  << (c.applied ? "yes" : "no") << ',' << csv(c.answer) << '\n';
    } else if (*events) {
      std::cout << "tick,kind,agent,text\n";
      for (const auto& e : journal.events(from, to))
        std::cout << e.tick << ',' << dmu::to_string(e.kind) << ',' << csv(e.agent_id) << ','
                  << csv(e.text) << '\n';
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "dmu-journal: " << e.what() << "\n";
    return 1;
  }
}
