// dmu-blackboard: the master agent. Reads a scenario, owns the scene database, schedules the
// agents by activity rate, arbitrates their contributions and publishes the state over DDS.

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>

#include "dmu/agents/registry.hpp"
#include "dmu/common/signals.hpp"
#include "dmu/dds/cli.hpp"
#include "dmu/dds/dds_bus.hpp"
#include "dmu/report/report.hpp"
#include "dmu/report/summary.hpp"
#include "dmu/scenario/ompl_import.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/session/journal.hpp"
#include "dmu/session/session.hpp"
#include "dmu/verify/verify.hpp"

namespace {

std::string new_session_id() {
  std::random_device rd;
  std::uniform_int_distribution<std::uint32_t> dist;
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", dist(rd));
  return buf;
}

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-blackboard: the blackboard server of dmu-agents. Loads a scenario (YAML), publishes\n"
      "the scene over DDS, runs the agents' contributions through arbitration tick by tick and\n"
      "stops on target reached, max ticks or stall. Without a scenario file it runs the\n"
      "built-in trap-visibility scenario (--builtin names another).\n\n"
      "Exit codes: 0 target reached, 1 error, 2 stall (local minimum), 3 max ticks without\n"
      "reaching the goal, 4 no agent joined, 5 stopped by request, 6 target reached but\n"
      "along a path that collided (at a tick or between ticks) or stood on nothing: no success\n"
      "(the scenario's allow_path_collisions keeps the paper's criterion), 7 the independent\n"
      "re-check of the results (dmu-verify, run at the end unless --no-verify) disagrees with\n"
      "the verdict."};
  std::string scenario_file;
  dmu::dds::CliOptions dds_cli;
  std::string results;
  std::string session_id;
  std::string mode;
  bool print_agents = false;
  bool print_scenario = false;
  std::string from_ompl;
  bool check_only = false;
  bool quiet = false;
  double progress = 1.0;
  double tick_period = 0.0;
  std::string builtin;
  bool hold = false;
  bool no_journal = false;
  bool no_verify = false;
  std::string resume;
  app.add_option("scenario", scenario_file, "scenario file (default: the built-in scenario)");
  app.add_option("--builtin", builtin,
                 "run a built-in scenario: trap-visibility (the default) or planar-mobile");
  dds_cli.add_to(app);
  app.add_option("--results", results,
                 "results folder (default: results/<scenario>-<date>-<session>)");
  app.add_option("--session-id", session_id, "session id (default: random)");
  app.add_option("--mode", mode, "override the scenario's mode")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_flag("--print-agents", print_agents,
               "print 'KIND ID' for each agent of the scenario and exit (for launch scripts)");
  app.add_flag("--check", check_only, "validate the scenario and exit");
  app.add_option(
         "--from-ompl", from_ompl,
         "build the scenario from an OMPL.app problem (.cfg with robot, world, start, goal)")
      ->check(CLI::ExistingFile);
  app.add_flag("--print-scenario", print_scenario,
               "print the scenario as YAML and exit (with --from-ompl: to save and edit it)");
  app.add_flag("-q,--quiet", quiet, "print only the summary");
  app.add_flag("--hold", hold,
               "once the agents are there, wait for a start command (dmu-ctl start) before "
               "the first tick");
  app.add_option("--tick-period", tick_period, "override the scenario's realtime tick period (s)")
      ->check(CLI::Range(1e-4, 60.0));
  app.add_option("--progress", progress, "seconds between progress lines")
      ->check(CLI::Range(0.01, 3600.0));
  app.add_flag("--no-journal", no_journal,
               "do not journal the session (results/.../journal.db: every tick, contribution, "
               "command and event, in SQLite; what --resume goes on from)");
  app.add_flag("--no-verify", no_verify,
               "do not re-check the results at the end (dmu-verify: the path at every tick and "
               "between ticks, the sight line, against the verdict; verification.json)");
  app.add_option("--resume", resume,
                 "go on with the session of this journal (a blackboard that was killed) from its "
                 "last committed tick: the scenario, session id and options are the journal's; "
                 "the agents rejoin by themselves")
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);
  if (!resume.empty() &&
      (!scenario_file.empty() || !builtin.empty() || !from_ompl.empty() || !session_id.empty() ||
       !mode.empty() || tick_period > 0 || hold || no_journal)) {
    std::cerr << "dmu-blackboard: --resume takes the scenario, session id, mode, tick period and "
                 "--hold from the journal: give none of them (nor --no-journal) with it\n";
    return 1;
  }

  dmu::Scenario scenario;
  std::string text;                      // the scenario as read, for the journal
  std::filesystem::path base_dir = ".";  // what its file names are relative to
  try {
    if (!resume.empty()) {
      const dmu::JournalReader journal(resume);
      const dmu::JournalSession& js = journal.session();
      if (journal.end())
        throw dmu::JournalError("the session of " + resume + " has ended (" +
                                journal.end()->result + "): nothing to resume");
      constexpr std::string_view kBuiltin = "<built-in ";
      if (js.scenario_source.starts_with(kBuiltin) && js.scenario_source.ends_with(">"))
        scenario = dmu::builtin_scenario(
            std::string_view(js.scenario_source)
                .substr(kBuiltin.size(), js.scenario_source.size() - kBuiltin.size() - 1));
      else
        scenario = dmu::parse_scenario(js.scenario_text, js.scenario_source, js.scenario_base_dir);
      text = js.scenario_text;
      base_dir = js.scenario_base_dir;
      session_id = js.session_id;
      scenario.mode = js.mode;
      scenario.timing.tick_period = js.tick_period;
      hold = js.hold_for_start;
      if (results.empty()) results = std::filesystem::path(resume).parent_path().string();
    }
  } catch (const std::exception& e) {
    std::cerr << "dmu-blackboard: --resume: " << e.what() << "\n";
    return 1;
  }
  try {
    if (int(!from_ompl.empty()) + int(!scenario_file.empty()) + int(!builtin.empty()) > 1) {
      std::cerr << "dmu-blackboard: give one of a scenario file, --from-ompl or --builtin\n";
      return 1;
    }
    if (!resume.empty()) {
      // The journal's scenario, read above.
    } else if (!from_ompl.empty()) {
      text = dmu::scenario_from_ompl_cfg(from_ompl);
      scenario = dmu::parse_scenario(text, from_ompl);
      base_dir = std::filesystem::current_path();
    } else if (scenario_file.empty()) {
      if (builtin.empty()) builtin = dmu::kDefaultScenario;
      scenario = dmu::builtin_scenario(builtin);
      text = dmu::builtin_scenarios().at(builtin);
    } else {
      std::ifstream in(scenario_file);
      text.assign(std::istreambuf_iterator<char>(in), {});
      scenario = dmu::load_scenario(scenario_file);
      base_dir = std::filesystem::absolute(scenario_file).parent_path();
    }
    if (print_scenario) {
      std::cout << text;
      return 0;
    }
  } catch (const dmu::ScenarioError& e) {
    std::cerr << "dmu-blackboard: " << e.what() << "\n";
    return 1;
  }
  if (!mode.empty()) scenario.mode = mode == "lockstep" ? dmu::Mode::Lockstep : dmu::Mode::Realtime;
  if (tick_period > 0) scenario.timing.tick_period = tick_period;
  if (print_agents) {
    for (const auto& a : scenario.agents) std::cout << a.kind << ' ' << a.id << '\n';
    return 0;
  }
  if (session_id.empty()) session_id = new_session_id();
  if (results.empty()) results = "results/" + scenario.name + "-" + timestamp() + "-" + session_id;

  const std::atomic<bool>& stop = dmu::common::stop_on_signals();
  try {
    if (check_only) {
      dmu::Blackboard check(scenario.model, scenario.start, scenario.agents, {});
      // What only the scene can tell (a target's name, an eye link, a DOF's kind): every
      // agent is built as its process would build it, before any process starts.
      const dmu::SessionDescription d = dmu::describe(scenario, session_id);
      for (std::size_t i = 0; i < d.agents.size(); ++i) {
        const dmu::AgentKind* kind = dmu::find_agent_kind(d.agents[i].kind);
        try {
          if (kind && kind->make)
            (void)kind->make(d, d.agents[i]);
          else if (kind && kind->check)
            kind->check(d, i);
        } catch (const dmu::AgentConfigError& e) {
          std::cerr << "dmu-blackboard: " << scenario.source << ": " << e.what() << "\n";
          return 1;
        }
      }
      std::cout << scenario.source << ": ok (" << scenario.agents.size() << " agents, "
                << scenario.model.dof_count() << " DOF)\n";
      return 0;
    }
    dmu::dds::DdsOptions options = dds_cli.options();
    options.participant_name = "dmu-blackboard";
    dmu::dds::DdsServerBus bus(options);
    dmu::SessionOptions so;
    so.session_id = session_id;
    so.results_dir = results;
    so.log = quiet ? nullptr : &std::cout;
    so.progress_interval = progress;
    so.hold_for_start = hold;
    so.write_report = dmu::write_task_report;
    if (!no_journal) {
      so.journal = resume.empty() ? std::filesystem::path(results) / "journal.db"
                                  : std::filesystem::path(resume);
      so.resume = !resume.empty();
      so.scenario_text = text;
      so.scenario_base_dir = base_dir.string();
    }
    dmu::Session session(scenario, bus, so);
    const dmu::SessionResult result = session.run(stop);
    dmu::print_summary(std::cout, scenario, result, session_id, results);
    const int code = dmu::exit_code(scenario, result);
    if (no_verify) return code;
    dmu::verify::Options verify_options;
    verify_options.progress = quiet ? nullptr : &std::cout;
    return dmu::verify::verify_session(results, scenario, code, std::cout, std::cerr,
                                       verify_options);
  } catch (const std::exception& e) {
    std::cerr << "dmu-blackboard: " << e.what() << "\n";
    return 1;
  }
}
