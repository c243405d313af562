// dmu-bench-planning: path planning on the OMPL.app rigid-body scenes (Easy, cubicles, Home,
// Twistycool, bugtrap), each imported as --from-ompl does (scenario_from_ompl_cfg), N runs of
//   rrtconnect  OMPL's RRTConnect alone on the same FCL models (plan_path's validity checker
//               and joint-space motion validator), no simplification, no clearance push;
//   guide       plan_path with its defaults (the guide agent's planner: default_planners(),
//               simplification, the clearance push);
// solved count, median and max seconds, the minimum clearance along the final path. Prints one
// line per run on stderr and a markdown table on stdout (or --out). One function per scene and
// variant (run_variant) returns the figures, so that more columns (a whole session with the
// agents following) can be added beside them.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "dmu/planning/planner.hpp"
#include "dmu/scenario/ompl_import.hpp"
#include "dmu/scenario/scenario.hpp"

namespace fs = std::filesystem;

namespace {

struct Problem {
  std::string name;
  dmu::Scenario scenario;
  std::vector<std::size_t> dofs;
  dmu::PlanGoal goal;
};

Problem load(const fs::path& dir, const std::string& name) {
  const fs::path cfg = dir / (name + ".cfg");
  Problem p{name, dmu::parse_scenario(dmu::scenario_from_ompl_cfg(cfg), cfg.string()), {}, {}};
  const dmu::Scenario& s = p.scenario;
  p.dofs = dmu::default_plan_dofs(s.model.actors[0]);
  const dmu::Target& t = s.model.targets.at(*s.model.target_index(s.goal->target));
  const auto rpy = t.orientation.value_or(std::array<double, 3>{0, 0, 0});
  p.goal.state = std::vector<double>{t.x, t.y, t.z, rpy[0], rpy[1], rpy[2]};
  return p;
}

struct Run {
  bool solved = false;
  double seconds = 0.0;
  double clearance = 0.0;  // along the final path (solved runs)
  std::string planner, message;
};

struct Figures {
  std::vector<Run> runs;
  std::size_t solved() const {
    return static_cast<std::size_t>(
        std::count_if(runs.begin(), runs.end(), [](const Run& r) { return r.solved; }));
  }
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

enum class Variant { RRTConnect, Guide };

// One run of a variant. RRTConnect's time is its planning time (the library's clearance
// measurement after it is not counted); the guide's is the whole plan_path.
Run run_once(const Problem& p, Variant v, double budget, std::uint32_t seed,
             const std::vector<std::string>& guide_planners) {
  dmu::PlanOptions o;
  o.time_budget = budget;
  o.seed = seed;
  o.resolution = p.scenario.path_resolution;
  if (v == Variant::RRTConnect) {
    o.planners = {"RRTConnect"};
    o.simplify = false;
    o.clearance = false;
  } else {
    o.planners = guide_planners;  // empty: the defaults
  }
  const dmu::PlanResult r =
      dmu::plan_path(p.scenario.model, 0, p.dofs, p.scenario.start, p.goal, o);
  Run out;
  out.solved = r.solved;
  out.seconds = v == Variant::RRTConnect ? r.planning_seconds : r.seconds;
  out.clearance = v == Variant::RRTConnect ? r.raw_min_clearance : r.min_clearance;
  out.planner = r.planner;
  out.message = r.message;
  return out;
}

Figures run_variant(const Problem& p, Variant v, int runs, double budget,
                    const std::vector<std::string>& guide_planners) {
  Figures f;
  for (int k = 0; k < runs; ++k) {
    f.runs.push_back(run_once(p, v, budget, static_cast<std::uint32_t>(1000 + k), guide_planners));
    const Run& r = f.runs.back();
    std::cerr << p.name << " " << (v == Variant::RRTConnect ? "rrtconnect" : "guide") << " #"
              << k + 1 << ": " << (r.solved ? "solved" : "not solved") << " in " << std::fixed
              << std::setprecision(3) << r.seconds << " s";
    if (r.solved) std::cerr << ", clearance " << r.clearance << ", planner " << r.planner;
    if (!r.solved) std::cerr << " (" << r.message << ")";
    std::cerr << std::endl;
  }
  return f;
}

std::string cell(const Figures& f, int runs) {
  std::vector<double> t, c;
  for (const auto& r : f.runs)
    if (r.solved) {
      t.push_back(r.seconds);
      c.push_back(r.clearance);
    }
  std::ostringstream os;
  os << std::fixed << std::setprecision(2);
  os << f.solved() << "/" << runs << " | ";
  if (t.empty()) {
    os << "– | – | –";
    return os.str();
  }
  os << median(t) << " | " << *std::max_element(t.begin(), t.end()) << " | ";
  os << std::setprecision(3) << median(c) << " (" << *std::min_element(c.begin(), c.end()) << ")";
  return os.str();
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string x; std::getline(in, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-bench-planning: OMPL RRTConnect alone against the guide's planner on the OMPL.app "
      "scenes"};
  std::string dir = DMU_OMPL_DIR, scenes = "Easy,cubicles,Home,Twistycool,bugtrap",
              variants = "rrtconnect,guide";
  std::string planners, out;
  int runs = 10;
  double rrt_budget = 30.0, guide_budget = 60.0;
  app.add_option("--dir", dir, "the OMPL.app scenes (.cfg and meshes)");
  app.add_option("--scenes", scenes, "comma-separated scene names");
  app.add_option("--variants", variants, "rrtconnect, guide (comma-separated)");
  app.add_option("--runs", runs, "runs per scene and variant")->check(CLI::PositiveNumber);
  app.add_option("--rrt-budget", rrt_budget, "seconds for RRTConnect alone");
  app.add_option("--guide-budget", guide_budget, "seconds for the guide's planner");
  app.add_option("--planners", planners,
                 "the guide variant's planners, comma-separated (default: the defaults)");
  app.add_option("--out", out, "write the markdown table here (default: stdout)");
  CLI11_PARSE(app, argc, argv);

  const auto guide_planners = split(planners);
  const auto vs = split(variants);
  const bool rrt = std::find(vs.begin(), vs.end(), "rrtconnect") != vs.end();
  const bool guide = std::find(vs.begin(), vs.end(), "guide") != vs.end();
  std::ostringstream table;
  table << "| scene | RRTConnect alone: solved | median s | max s | min clearance, median (min) "
        << "| guide's planner: solved | median s | max s | min clearance, median (min) |\n"
        << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  try {
    for (const auto& name : split(scenes)) {
      const Problem p = load(dir, name);
      const std::string a =
          rrt ? cell(run_variant(p, Variant::RRTConnect, runs, rrt_budget, {}), runs)
              : "– | – | – | –";
      const std::string b =
          guide ? cell(run_variant(p, Variant::Guide, runs, guide_budget, guide_planners), runs)
                : "– | – | – | –";
      table << "| " << name << " | " << a << " | " << b << " |\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "dmu-bench-planning: " << e.what() << "\n";
    return 1;
  }
  if (out.empty()) {
    std::cout << table.str();
  } else {
    std::ofstream(out) << table.str();
  }
  return 0;
}
