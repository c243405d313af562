#include "dmu/report/summary.hpp"

#include <iomanip>
#include <numbers>
#include <ostream>

#include "dmu/report/report.hpp"

namespace dmu {

void print_summary(std::ostream& os, const Scenario& scenario, const SessionResult& r,
                   const std::string& session_id, const std::filesystem::path& results_dir) {
  os << "\n== " << scenario.name << " (" << to_string(scenario.mode) << "), session " << session_id
     << " ==\n";
  os << "result:  " << result_text(r) << " after " << r.ticks << " ticks";
  if (r.goal_distance && scenario.goal)
    os << " (distance to '" << scenario.goal->target << "' " << std::setprecision(4)
       << *r.goal_distance << " m, tolerance " << scenario.goal->tolerance << " m"
       << (r.goal_orientation_error ? "" : ")");
  if (r.goal_orientation_error && scenario.goal)
    os << "; orientation " << std::setprecision(3)
       << *r.goal_orientation_error * 180 / std::numbers::pi << " deg off, tolerance "
       << scenario.goal->orientation_tolerance * 180 / std::numbers::pi << " deg)";
  if (r.reason == StopReason::TargetReached && !succeeded(scenario, r))
    os << ", but NOT a success: the path is not valid";
  os << "\n";
  os << "path:    " << path_text(r.path) << "\n";
  if (r.moves > 0)
    os << "         moved by a control " << r.moves
       << " times (dmu-ctl move/reset): judged in pieces, not one continuous path\n";
  if (scenario.allow_path_collisions && !r.path.collision_free())
    os << "         allow_path_collisions: the path's collisions do not count against the verdict "
          "(the paper's criterion)\n";
  if (!scenario.supports.empty()) os << "support: " << support_text(r.path) << "\n";
  if (r.visibility) {
    const auto& v = *r.visibility;
    os << "view:    " << (v.visible() ? "target visible" : "target NOT visible") << " (segment "
       << (v.segment_free ? "free" : "blocked") << ", cone of " << scenario.visibility->cone_min
       << " m " << (v.cone_free ? "free" : "blocked") << ")";
    if (!v.blockers.empty()) {
      os << "; blocked by";
      for (const auto& b : v.blockers) os << " " << b;
    }
    os << "\n";
    const VisibilityTask& task = *scenario.visibility;
    os << "gaze:    " << std::fixed << std::setprecision(1) << v.gaze_angle * 180 / std::numbers::pi
       << " deg off the vision axis (field of view " << task.field_of_view * 180 / std::numbers::pi
       << " deg)" << (v.in_view ? "" : ": target outside the field of view") << "; eye "
       << std::setprecision(2) << v.eye_distance << " m from the target across the floor";
    if (task.max_distance)
      os << " (working distance " << *task.max_distance << " m"
         << (v.within_reach ? ")" : ": too far)");
    os << "\n";
    if (task.reach)
      os << "reach:   " << task.reach->link << " " << (v.reached ? "at" : "NOT at") << " '"
         << task.reach->target << "' (" << std::setprecision(1) << v.reach_position_error * 1000
         << " mm, " << v.reach_orientation_error * 180 / std::numbers::pi << " deg; tolerance "
         << task.reach->tolerance * 1000 << " mm, "
         << task.reach->orientation_tolerance * 180 / std::numbers::pi << " deg)\n";
    os << std::defaultfloat;
  }
  if (r.visibility && scenario.visibility->has_head()) {
    const VisibilityTask& task = *scenario.visibility;
    const ComfortFigures c = comfort_figures(scenario.model, task, r.final_configuration);
    os << "comfort: head inclination " << std::fixed << std::setprecision(1) << c.head_inclination
       << " deg (ISO 11226 " << to_string(c.inclination_class) << "), neck flexion "
       << c.neck_flexion << " deg (" << to_string(c.neck_class) << "), lateral tilt "
       << c.lateral_tilt << " deg (" << to_string(c.lateral_class) << "), RULA neck score "
       << c.rula_neck << "\n"
       << std::defaultfloat;
  }
  if (r.collision_length) {
    if (r.crossing_pairs == 0)
      os << "collision: none (" << r.collision_actor << " against the scene)\n";
    else
      os << "collision: " << std::setprecision(4) << *r.collision_length
         << " m of intersection line, " << r.crossing_pairs << " crossing triangle pairs\n";
  }
  os << std::fixed << std::setprecision(3) << "time:    " << r.wall_seconds << " s in all, "
     << r.tick_seconds << " s ticking";
  if (r.tick_seconds > 0)
    os << std::setprecision(0) << ", " << static_cast<double>(r.ticks) / r.tick_seconds
       << " ticks/s";
  if (r.latency_p50_us)
    os << std::setprecision(0) << "; contribution round trip p50 " << *r.latency_p50_us
       << " us, p99 " << *r.latency_p99_us << " us";
  os << "\n" << std::defaultfloat;
  os << "agents:\n";
  for (const auto& a : r.agents)
    os << "  " << std::left << std::setw(16) << a.id << std::setw(12) << a.kind << " rate "
       << a.rate << ", " << a.contributions << " contributions, " << a.late << " late, " << a.joins
       << " joins, " << a.losses << " losses" << (a.alive ? "" : a.joins == 0 ? " (never joined)" : " (not alive)") << "\n";
  if (r.controls_applied + r.controls_refused + r.waypoints_reached > 0)
    os << "control: " << r.controls_applied << " commands applied, " << r.controls_refused
       << " refused; " << r.waypoints_reached << " intermediate targets reached\n";
  std::uint64_t refused = 0;
  for (auto n : r.refusals) refused += n;
  os << "refused: " << refused;
  for (std::size_t i = 0; i < kRefusalCount; ++i)
    if (r.refusals[i])
      os << (refused ? " | " : "") << to_string(static_cast<Refusal>(i)) << ": " << r.refusals[i];
  os << "\n";
  os << "final configuration:\n";
  for (std::size_t a = 0; a < scenario.model.actors.size(); ++a) {
    const Actor& actor = scenario.model.actors[a];
    os << "  " << actor.name << ":";
    for (std::size_t d = 0; d < actor.dofs.size(); ++d) {
      const double v = r.final_configuration[a][d];
      // An articulated actor has many joints: show the root and the joints that moved.
      if (d >= actor.root_dof_count() && v == 0.0) continue;
      if (actor.dofs[d].kind == DofKind::Rotational)
        os << " " << actor.dofs[d].name << "=" << std::setprecision(4) << v * 180 / std::numbers::pi
           << " deg";
      else
        os << " " << actor.dofs[d].name << "=" << std::setprecision(4) << v << " m";
    }
    os << "\n";
  }
  if (!results_dir.empty()) {
    os << "results: " << results_dir.string() << "/\n";
    if (r.visibility || scenario.goal)
      os << "report:  " << (results_dir / "report.html").string() << "\n";
  }
}

}  // namespace dmu
