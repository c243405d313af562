// dmu-verify: re-checks a finished session independently of the agents' code and says whether
// its verdict holds (verification.json in the results folder).

#include <CLI/CLI.hpp>
#include <iostream>

#include "dmu/verify/verify.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-verify: an independent re-check of a session's results folder. Re-poses every actor\n"
      "from trajectory.csv with its own forward kinematics, re-judges collision at every tick\n"
      "and between ticks (no point moving more than --step between checked states) with FCL,\n"
      "the sight line, the cone, the field of view, the distance and the reach at the end with\n"
      "its own ray casting, and compares with summary.yaml. Writes RESULTS_DIR/verification.json\n"
      "and adds the outcome to report.html and report.json.\n\n"
      "Exit codes: 0 the verdict holds, 1 a disagreement (each printed), 2 bad input (the\n"
      "message names the file)."};
  std::string dir;
  std::string scenario_file;
  bool json_only = false;
  double step = 0.0;
  app.add_option("results", dir, "the session's results folder")->required();
  app.add_option("--scenario", scenario_file,
                 "the scenario the session ran (default: the one its journal.db keeps)");
  app.add_flag("--json-only", json_only,
               "write verification.json only: leave report.html and report.json as they are");
  app.add_option("--step", step,
                 "metres: the most any point of a body moves between two checked states "
                 "(default 0.001, or a tenth of the scenario's delta_pos when that is more)")
      ->check(CLI::Range(1e-6, 1.0));
  CLI11_PARSE(app, argc, argv);
  dmu::verify::Verification v;
  try {
    const dmu::Scenario scenario = dmu::verify::scenario_for(dir, scenario_file);
    dmu::verify::Options options;
    if (step > 0.0) options.step = step;
    options.progress = &std::cerr;
    v = dmu::verify::verify(dir, scenario, options);
  } catch (const dmu::verify::InputError& e) {
    std::cerr << "dmu-verify: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dmu-verify: " << dir << ": " << e.what() << "\n";
    return 2;
  }
  try {
    dmu::verify::write_verification(dir, v);
    if (!json_only) dmu::verify::annotate_report(dir, v);
  } catch (const std::exception& e) {
    std::cerr << "dmu-verify: " << e.what() << "\n";
    return 2;
  }
  std::cout << dmu::verify::summary_text(v) << "\n";
  return v.verified ? 0 : 1;
}
