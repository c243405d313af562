#pragma once
// The names of the diagnostics the agent kinds put in their contributions
// (Contribution::diagnostics), one constant each, so that whoever writes one and whoever reads it
// (the viewer, the session, the reports, the tests) cannot spell it two ways. They are part of the
// wire: the journal, the DDS messages and the viewer carry them as text. A kind's file says which
// of them it writes; its registry entry (agents/registry.hpp, AgentDisplay) says which the viewer
// plots.

#include <string_view>

namespace dmu::diagnostic_keys {

// attraction
inline constexpr std::string_view distance = "distance";      // m, the actor to its goal
inline constexpr std::string_view waypoint = "waypoint";      // 1 while heading for a waypoint
inline constexpr std::string_view via_passed = "via_passed";  // via targets passed
inline constexpr std::string_view heading_error = "heading_error";          // rad
inline constexpr std::string_view orientation_error = "orientation_error";  // rad (and ik)

// repulsion
inline constexpr std::string_view clearance = "clearance";  // m, to the nearest other body
inline constexpr std::string_view collision_length = "collision_length";  // m, its bodies' lines
inline constexpr std::string_view crossing_pairs = "crossing_pairs";      // pairs in contact
inline constexpr std::string_view repulsion_weight = "repulsion_weight";  // its push's weight

// visibility
inline constexpr std::string_view cone_length = "cone_length";  // m, the cone's lines' length
inline constexpr std::string_view cone_radius = "cone_radius";  // m, ε_c at the target
inline constexpr std::string_view segment_blocked = "segment_blocked";  // 1: sight line cut
inline constexpr std::string_view cone_blocked = "cone_blocked";        // 1: a body meets the cone
inline constexpr std::string_view sightline_length = "sightline_length";  // m, inside bodies

// head
inline constexpr std::string_view gaze_error = "gaze_error";  // rad, sight axis to target

// ik
inline constexpr std::string_view position_error = "position_error";  // m
inline constexpr std::string_view aspect = "aspect";  // the sign of det J, 0: singular
inline constexpr std::string_view manipulability = "manipulability";    // |det J|
inline constexpr std::string_view target_distance = "target_distance";  // m, shoulder to target
inline constexpr std::string_view out_of_reach = "out_of_reach";        // 1: beyond its reach
inline constexpr std::string_view aspect_blocked = "aspect_blocked";    // 1: would change aspect

// guide (in its answer to a plan request: the first state, or a new StateData::help_requests)
inline constexpr std::string_view guide_solved = "guide_solved";        // 1: a path, 0: none found
inline constexpr std::string_view guide_seconds = "guide_seconds";      // s, spent planning
inline constexpr std::string_view guide_waypoints = "guide_waypoints";  // placed
inline constexpr std::string_view guide_clearance = "guide_clearance";  // m, the path's least
inline constexpr std::string_view guide_request = "guide_request";      // help_requests it answers
// Why it found no path: 1 none within its budget, 2 its DOFs are at the target already (the
// stall is in others), 3 it could not plan (a colliding start, an invalid goal).
inline constexpr std::string_view guide_failure = "guide_failure";

// operator
inline constexpr std::string_view deflection = "deflection";  // the device's, after sensitivity

}  // namespace dmu::diagnostic_keys
