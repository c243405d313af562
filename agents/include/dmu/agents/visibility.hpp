#pragma once
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "dmu/agents/algorithm.hpp"
#include "dmu/geometry/view_cone.hpp"
#include "dmu/model/scene_collision.hpp"

namespace dmu {

// Visibility ("Visual", paper §III.B): the cone from the eye to a disc of radius ε_c around
// the target, and the segment to it, must meet no static body — all the way to the target, or
// to the face of the target's body (visibility.hpp). Contribution, while they meet one: the
// negative gradient, over the DOFs it may drive (the trunk's root DOFs, and head joints where
// turning helps), by central differences, of the length of the cone's sight lines inside
// matter (sightline_inside_length; docs/architecture.md says why not the surface's
// intersection line), or of the surface's line when no sight line is inside; nothing when the
// view is free. ε_c adapts each time it computes (visibility.hpp) between cone_min and
// cone_max. Its own and other actors' bodies are the verdict's to judge: moving the trunk moves
// the hands with it.
struct VisibilityParams {
  std::size_t actor = 0;
  std::size_t eye_link = 0;
  std::vector<std::size_t> dofs;
  std::vector<double> steps;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  std::string target_body;                  // the static body the target lies on, or empty
  double cone_min = 0.02, cone_max = 0.10;  // metres, radius of the disc at the target
  // It pushes only while the eye is within this of the target across the floor (metres; empty:
  // wherever it is). Farther, its gradient steers the actor away from the way another agent
  // leads it (a guide's intermediate targets around a wall); it still reports the view.
  std::optional<double> range;
};

class VisibilityAgent final : public AgentAlgorithm {
 public:
  VisibilityAgent(const SessionDescription& d, VisibilityParams p);
  void compute(const StateData& state, Contribution& out) override;
  // The cone's intersection line with the environment at the current ε_c, in front of the
  // target's face.
  void display(const StateData& state, std::vector<ContactSegment>& lines) const override;
  double cone_radius() const { return radius_; }
  bool has_environment() const { return environment_.has_value(); }

 private:
  Eigen::Isometry3d eye_pose(const std::vector<double>& q) const;
  double cone_length(const SightRegion& region) const;
  // What the gradient descends: the sight lines' length inside matter, or the cone surface's
  // intersection-line length.
  double criterion(const Eigen::Vector3d& apex, bool surface) const;

  std::vector<Actor> actors_;
  VisibilityParams p_;
  std::vector<std::string> names_;
  std::optional<CollisionModel> environment_;
  BodyRanges environment_bodies_;
  TargetSurface surface_;
  double radius_;
};

// The parameters of the description's visibility agent `agent`, as its factory reads them (the
// viewer draws the cone from them). Throws AgentConfigError.
VisibilityParams visibility_params(const SessionDescription& description, std::size_t agent);

// The kind's registry entry (kinds.cpp lists it).
struct AgentKind;
AgentKind visibility_kind();

}  // namespace dmu
