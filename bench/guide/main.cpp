// dmu-bench-guide: the guide agent in whole sessions. For each OMPL.app rigid-body scene (Easy,
// cubicles, Home, Twistycool, bugtrap; imported as --from-ompl does, so the session's agents are
// attraction, repulsion and the guide the scenario gets, on_stall) and for the two shipped
// variants whose straight way is blocked (scenarios/trap-visibility-wall.yaml,
// scenarios/bottle-trap-blocked.yaml), N runs of
//   rrtconnect  OMPL's RRTConnect alone on the same collision model (plan_path with RRTConnect,
//               no simplification, no clearance push), 30 s: no agents, no verdict;
//   session     the whole session, lockstep, every agent on a thread of this process over the
//               in-process bus (the real session loop and agent runtime; no DDS), the guide's
//               seed the run's number: the time from the session's start to its verdict, whether
//               it is a success (the target reached along a collision-free, supported path) and
//               the minimum clearance along the recorded trajectory (the session's own path
//               judge).
// The two alternate within a scene, so that both see the same machine. Prints one line per run
// on stderr and a markdown table on stdout (or --out).

#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "dmu/agents/agent_runtime.hpp"
#include "dmu/planning/planner.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/scenario/ompl_import.hpp"
#include "dmu/scenario/scenario.hpp"
#include "dmu/session/session.hpp"

namespace fs = std::filesystem;

namespace {

struct Run {
  bool solved = false;
  double seconds = 0.0;
  double clearance = 0.0;  // minimum along the path (solved runs)
  std::string why;
};

struct Figures {
  std::vector<Run> runs;
  std::size_t solved() const {
    return static_cast<std::size_t>(
        std::count_if(runs.begin(), runs.end(), [](const Run& r) { return r.solved; }));
  }
  std::vector<double> of_solved(double Run::*field) const {
    std::vector<double> v;
    for (const auto& r : runs)
      if (r.solved) v.push_back(r.*field);
    std::sort(v.begin(), v.end());
    return v;
  }
  double median_seconds() const {
    const auto v = of_solved(&Run::seconds);
    if (v.empty()) return std::nan("");
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  }
  double max_seconds() const {
    const auto v = of_solved(&Run::seconds);
    return v.empty() ? std::nan("") : v.back();
  }
  double min_clearance() const {
    const auto v = of_solved(&Run::clearance);
    return v.empty() ? std::nan("") : v.front();
  }
};

struct Scene {
  std::string name;
  dmu::Scenario scenario;
  bool ompl = false;  // an OMPL.app problem: RRTConnect alone is measured beside
};

// The session with the guide's seed set to `seed` (and its planners, when given).
dmu::Scenario with_seed(dmu::Scenario s, std::uint32_t seed,
                        const std::vector<std::string>& planners) {
  for (auto& a : s.agents)
    if (a.kind == "guide") {
      YAML::Node p = YAML::Load(a.params);
      p["seed"] = seed;
      if (!planners.empty()) {
        p["planners"] = YAML::Node(YAML::NodeType::Sequence);
        for (const auto& n : planners) p["planners"].push_back(n);
        s.guide.planners = planners;
      }
      YAML::Emitter out;
      out.SetDoublePrecision(12);
      out << YAML::Flow << p;
      a.params = out.c_str();
    }
  return s;
}

Run run_session(const dmu::Scenario& s, const std::string& id) {
  dmu::InProcessBus bus;
  dmu::InProcessBus::Server server(bus);
  dmu::SessionOptions o;
  o.session_id = id;
  dmu::Session session(s, server, o);
  struct Agent {
    dmu::InProcessBus::Agent bus;
    std::atomic<bool> stop{false};
    std::thread thread;
    Agent(dmu::InProcessBus& b, const dmu::AgentSpec& spec) : bus(b) {
      thread = std::thread([this, spec] {
        dmu::AgentOptions ao;
        ao.id = spec.id;
        ao.kind = spec.kind;
        ao.host = "bench";
        dmu::run_agent(bus, ao, stop);
      });
    }
    ~Agent() {
      stop = true;
      thread.join();
    }
  };
  std::vector<std::unique_ptr<Agent>> agents;
  for (const auto& a : s.agents) agents.push_back(std::make_unique<Agent>(bus, a));
  std::atomic<bool> stop{false};
  const dmu::SessionResult r = session.run(stop);
  Run out;
  out.solved = dmu::succeeded(s, r);
  out.seconds = r.wall_seconds;
  out.clearance = r.path.min_clearance.value_or(std::nan(""));
  out.why = dmu::result_text(r) + "; " + dmu::path_text(r.path);
  return out;
}

Run run_rrtconnect(const dmu::Scenario& s, std::uint32_t seed) {
  const dmu::Actor& actor = s.model.actors[0];
  const auto dofs = dmu::default_plan_dofs(actor);
  const dmu::Target& t = s.model.targets.at(*s.model.target_index(s.goal->target));
  const auto rpy = t.orientation.value_or(std::array<double, 3>{0, 0, 0});
  dmu::PlanGoal goal;
  goal.state = std::vector<double>{t.x, t.y, t.z, rpy[0], rpy[1], rpy[2]};
  dmu::PlanOptions o;
  o.planners = {"RRTConnect"};
  o.time_budget = 30.0;
  o.seed = seed;
  o.simplify = false;
  o.clearance = false;
  o.resolution = s.path_resolution;
  const auto r = dmu::plan_path(s.model, 0, dofs, s.start, goal, o);
  Run out;
  out.solved = r.solved;
  out.seconds = r.seconds;
  out.clearance = r.raw_min_clearance;
  out.why = r.solved ? r.planner : r.message;
  return out;
}

std::string num(double v, int precision) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream os;
  os << std::fixed << std::setprecision(precision) << v;
  return os.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-bench-guide: whole sessions with the guide agent on the OMPL.app scenes and the "
      "blocked variants, beside OMPL's RRTConnect alone"};
  int runs = 10;
  std::string ompl_dir = DMU_OMPL_DIR, scenarios_dir = DMU_SCENARIOS_DIR, out_file;
  std::vector<std::string> only, planners;
  app.add_option("--runs", runs, "runs per scene and column")->check(CLI::PositiveNumber);
  app.add_option("--ompl", ompl_dir, "the OMPL.app scenes' folder");
  app.add_option("--scenarios", scenarios_dir, "the shipped scenarios' folder");
  app.add_option("--only", only, "scenes to run (default all)");
  app.add_option("--out", out_file, "write the markdown table here (default stdout)");
  app.add_option("--planners", planners,
                 "the guide's planners in the sessions (default the scenario's: in lockstep "
                 "RRTConnect alone)")
      ->delimiter(',');
  CLI11_PARSE(app, argc, argv);

  std::vector<Scene> scenes;
  auto wanted = [&](const std::string& n) {
    return only.empty() || std::find(only.begin(), only.end(), n) != only.end();
  };
  try {
    for (const std::string n : {"Easy", "cubicles", "Home", "Twistycool", "bugtrap"}) {
      if (!wanted(n)) continue;
      const fs::path cfg = fs::path(ompl_dir) / (n + std::string(".cfg"));
      scenes.push_back(
          {n, dmu::parse_scenario(dmu::scenario_from_ompl_cfg(cfg), cfg.string()), true});
    }
    for (const std::string n : {"trap-visibility-wall", "bottle-trap-blocked"})
      if (wanted(n))
        scenes.push_back({n, dmu::load_scenario(fs::path(scenarios_dir) / (n + ".yaml")), false});
  } catch (const std::exception& e) {
    std::cerr << "dmu-bench-guide: " << e.what() << "\n";
    return 1;
  }

  std::ostringstream table;
  table << "| scene | RRTConnect alone: solved | median s | max s | min clearance | session: "
           "solved | "
           "median s to verdict | max s | min clearance | median ratio session / RRTConnect |\n"
        << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& scene : scenes) {
    Figures alone, whole;
    for (int k = 1; k <= runs; ++k) {
      const auto seed = static_cast<std::uint32_t>(k);
      if (scene.ompl) {
        alone.runs.push_back(run_rrtconnect(scene.scenario, seed));
        const Run& r = alone.runs.back();
        std::cerr << scene.name << " rrtconnect " << k << ": "
                  << (r.solved ? "solved" : "not solved") << " in " << num(r.seconds, 3)
                  << " s, clearance " << num(r.clearance, 4) << " (" << r.why << ")\n";
      }
      whole.runs.push_back(run_session(with_seed(scene.scenario, seed, planners),
                                       scene.name + "-" + std::to_string(k)));
      const Run& r = whole.runs.back();
      std::cerr << scene.name << " session " << k << ": " << (r.solved ? "success" : "no success")
                << " in " << num(r.seconds, 2) << " s, clearance " << num(r.clearance, 4) << " ("
                << r.why << ")\n";
    }
    const int n = runs;
    table << "| " << scene.name << " | "
          << (scene.ompl ? std::to_string(alone.solved()) + "/" + std::to_string(n) : "–") << " | "
          << num(alone.median_seconds(), 2) << " | " << num(alone.max_seconds(), 2) << " | "
          << num(alone.min_clearance(), 4) << " | " << whole.solved() << "/" << n << " | "
          << num(whole.median_seconds(), 2) << " | " << num(whole.max_seconds(), 2) << " | "
          << num(whole.min_clearance(), 4) << " | "
          << num(whole.median_seconds() / alone.median_seconds(), 1) << " |\n";
  }
  if (out_file.empty()) {
    std::cout << table.str();
  } else {
    std::ofstream(out_file) << table.str();
  }
  return 0;
}
