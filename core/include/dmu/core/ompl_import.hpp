#pragma once
// Scenarios from the OMPL.app benchmark problems: a .cfg ([problem] robot, world, start, goal,
// volume) becomes a dmu-agents scenario with the robot as a 6-DOF rigid actor.

#include <filesystem>
#include <string>

namespace dmu {

// The scenario as YAML text, mesh paths made absolute so that it can be saved anywhere.
// The robot's DOFs are x, y, z (bounded by the problem's volume) and roll, pitch, yaw; the
// start orientation (axis, angle) is converted to roll/pitch/yaw; the goal is a position
// target (OMPL's goal orientation is not a goal here). Agents: attraction on x, y, z at rate 2,
// repulsion on all six DOFs at rate 1. Δpos is 1/1000 of the volume's diagonal.
// Throws ScenarioError for a file that is not such a problem.
std::string scenario_from_ompl_cfg(const std::filesystem::path& cfg);

}  // namespace dmu
