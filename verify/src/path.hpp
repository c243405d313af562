#pragma once
// The whole path against the scene: every row of trajectory.csv, and between rows at the
// step wherever the clearance at both ends does not already rule a collision out.

#include <chrono>
#include <cstdint>
#include <optional>
#include <ostream>
#include <set>
#include <vector>

#include "dmu/verify/verify.hpp"
#include "scene.hpp"

namespace dmu::verify {

struct Trajectory {
  std::vector<std::uint64_t> ticks;
  std::vector<Configuration> rows;
};

// Columns must be tick, every actor's DOFs as actor.dof in the scenario's order, contributors.
// No rows: the session ended before its first tick (no agent joined, stopped while held).
Trajectory read_trajectory(const std::filesystem::path& file, const Scenario& scenario);

// A collision or contact found at a row (t == 0) or on the way to the row of `tick` from the
// row before (t in (0, 1)).
struct PathEvent {
  std::uint64_t tick = 0;
  double t = 0.0;
  std::size_t pair = 0;   // into Scene::pairs
  double depth = 0.0;     // metres; 0 for a contact found by distance
  bool definite = false;  // deeper than the contact tolerance
};

struct PathRun {
  PathFindings findings;
  std::vector<PathEvent> events;
  std::vector<std::optional<double>> pair_min;  // per pair: the smallest distance measured
  // Ticks with a collision for certain at the row itself, with one for certain at the row or
  // on the way to it, and with anything (contacts too); optionally for one actor only.
  struct Ticks {
    std::set<std::uint64_t> rows, definite, any;
  };
  Ticks ticks(const Scene& scene, int actor = -1, std::uint64_t from = 0) const;
};

struct PathOptions {
  double step = 0.001;
  double tolerance = 1e-4;
  std::set<std::uint64_t> jumps;  // rows reached discontinuously
  bool rows_only = false;
  std::ostream* progress = nullptr;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
};

PathRun check_path(const Scene& scene, const Trajectory& trajectory, const PathOptions& options);

}  // namespace dmu::verify
