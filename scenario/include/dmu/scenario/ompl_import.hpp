#pragma once
// Scenarios from the OMPL.app benchmark problems: a .cfg ([problem] robot, world, start, goal,
// volume) becomes a dmu-agents scenario with the robot as a 6-DOF rigid actor.

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace dmu {

// The scenario as YAML text, mesh paths made absolute so that it can be saved anywhere, read
// as OMPL.app reads the problem: a state's x, y, z are the position of the robot mesh's vertex
// centroid (ompl_mesh_center), so the robot's geometry is posed at minus that point in the
// actor's frame; its DOFs are x, y, z (bounded by the problem's volume) and roll, pitch, yaw;
// the start and goal orientations (theta about axis) become roll/pitch/yaw, the goal's the
// target's orientation with a 5 degree orientation tolerance. Agents: attraction on all six
// DOFs at rate 2, repulsion on all six at rate 1. Δpos is 1/1000 of the volume's diagonal.
// Throws ScenarioError for a file that is not such a problem, a start or goal outside the
// volume, and a start or goal pose at which the robot crosses the world (naming the bodies).
std::string scenario_from_ompl_cfg(const std::filesystem::path& cfg);

// The average of a mesh file's vertices as OMPL.app computes it (RigidBodyGeometry::
// getRobotCenter: assimp with OMPL.app's post-processing flags, node transforms applied,
// every vertex of every mesh counted once). Throws ScenarioError for a file assimp cannot read.
Eigen::Vector3d ompl_mesh_center(const std::filesystem::path& mesh);

}  // namespace dmu
