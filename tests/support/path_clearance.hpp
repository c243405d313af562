#pragma once
// A recorded trajectory (results/…/trajectory.csv) judged tick by tick, for tests and for
// measuring: every actor with geometry against the scene (ActorClearance for the clearance,
// ActorCollision for the collision line) at each row and at sub-steps between rows (linear in
// the DOFs, continuous rotations the short way round).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "dmu/model/scene_clearance.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu::test {

struct PathJudgement {
  std::size_t rows = 0;
  double min_clearance = std::numeric_limits<double>::infinity();  // at rows and sub-steps
  std::uint64_t min_tick = 0;                                      // row at (or after) it
  std::string min_pair;                                            // "body × body"
  // Rows (or sub-steps between them) where a pair intersects (fcl::collide) or the collision
  // line is positive.
  std::size_t colliding_rows = 0, colliding_substeps = 0, line_rows = 0;
  std::uint64_t first_colliding = 0;
  std::string first_pair;
  bool clear() const { return colliding_rows == 0 && colliding_substeps == 0 && line_rows == 0; }
};

struct TrajectoryRows {
  std::vector<std::uint64_t> ticks;
  std::vector<Configuration> q;
};

inline TrajectoryRows read_trajectory(const Scenario& s, const std::filesystem::path& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error("cannot read " + csv.string());
  std::string line;
  std::getline(in, line);  // header: tick, actor.dof..., contributors
  TrajectoryRows rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');
    rows.ticks.push_back(std::stoull(cell));
    Configuration q;
    for (const auto& a : s.model.actors) {
      q.emplace_back();
      for (std::size_t d = 0; d < a.dofs.size(); ++d) {
        std::getline(ss, cell, ',');
        q.back().push_back(std::stod(cell));
      }
    }
    rows.q.push_back(std::move(q));
  }
  return rows;
}

inline PathJudgement judge_path(const Scenario& s, const TrajectoryRows& rows, int substeps = 4) {
  struct Judge {
    std::size_t actor;
    std::unique_ptr<ActorClearance> clearance;
    std::unique_ptr<ActorCollision> line;
  };
  std::vector<Judge> judges;
  for (std::size_t a = 0; a < s.model.actors.size(); ++a) {
    auto c = std::make_unique<ActorClearance>(s.model, a);
    if (!c->has_geometry()) continue;
    judges.push_back({a, std::move(c), std::make_unique<ActorCollision>(s.model, a)});
  }
  PathJudgement j;
  j.rows = rows.q.size();
  auto name = [&](int b) { return b < 0 ? std::string("-") : s.model.bodies[b].name; };
  auto look = [&](const Configuration& q, std::uint64_t tick, bool row) {
    bool collided = false, line = false;
    for (const auto& judge : judges) {
      const auto r = judge.clearance->evaluate(q);
      if (r.distance < j.min_clearance) {
        j.min_clearance = r.distance;
        j.min_tick = tick;
        j.min_pair = name(r.body_a) + " x " + name(r.body_b);
      }
      if (r.colliding && !collided) {
        collided = true;
        if (j.colliding_rows + j.colliding_substeps == 0) {
          j.first_colliding = tick;
          j.first_pair = name(r.body_a) + " x " + name(r.body_b);
        }
      }
      if (row && judge.line->evaluate(q).length > 0.0) line = true;
    }
    if (collided) ++(row ? j.colliding_rows : j.colliding_substeps);
    if (line) ++j.line_rows;
  };
  Configuration q;
  for (std::size_t i = 0; i < rows.q.size(); ++i) {
    if (i > 0)
      for (int k = 1; k < substeps; ++k) {
        const double t = static_cast<double>(k) / substeps;
        q = rows.q[i - 1];
        for (std::size_t a = 0; a < q.size(); ++a)
          for (std::size_t d = 0; d < q[a].size(); ++d) {
            double step = rows.q[i][a][d] - rows.q[i - 1][a][d];
            if (s.model.actors[a].dofs[d].continuous) step = wrap_angle(step);
            q[a][d] += t * step;
          }
        look(q, rows.ticks[i], false);
      }
    look(rows.q[i], rows.ticks[i], true);
  }
  return j;
}

}  // namespace dmu::test
