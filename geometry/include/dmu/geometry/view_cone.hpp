#pragma once
// The visibility criterion (paper §III.B, Fig. 10): the cone C from the eye to a disc of
// radius ε_c around the target, orthogonal to u (eye → target), and the segment eye → target
// must meet no body — all the way to the target, or to the face of the body it lies on,
// kSightEndTolerance short. The sight lines' length inside matter drives the visibility agent
// ("Visual"). ε_c widens while the vision axis lies inside the cone and shrinks otherwise,
// between a minimum (its start) and a maximum given by the task.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dmu/geometry/collision.hpp"
#include "dmu/geometry/geometry.hpp"

namespace dmu {

// Where sight lines end: this far short of the target's surface (a target lying on a surface
// would otherwise always touch it). An absolute length, far below any obstacle worth naming: a
// plate 1 mm above the target hides it. docs/architecture.md, decision 29.
inline constexpr double kSightEndTolerance = 0.5e-3;  // metres

// What the eye must see (paper Fig. 10, with the end made exact): the solid cone from `apex` to
// the disc of `radius` around `target`, orthogonal to the axis, cut by the half-space
// end_normal · (x - target) >= end_tolerance. Without a body under the target, end_normal is
// the axis backwards, so every sight line runs to within end_tolerance of the disc; with one,
// it is the normal of the body's face at the target, so the sight lines run to that face (the
// disc, seen obliquely, dips into the body). radius 0: the segment apex -> target alone.
struct SightRegion {
  Eigen::Vector3d apex = Eigen::Vector3d::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double radius = 0.0;
  Eigen::Vector3d end_normal = Eigen::Vector3d::UnitZ();  // unit
  double end_tolerance = kSightEndTolerance;
  // The eye is not in front of the end plane (it sees the target's face edge-on or from
  // behind): nothing of the region is left to judge, and the target counts as hidden.
  bool empty() const { return !(end_normal.dot(apex - target) > end_tolerance); }
};

// The region in another frame: pose maps this region's frame to that one.
SightRegion transformed(const SightRegion& region, const Eigen::Isometry3d& pose);

// The face a target lies on: the faces of its body nearest to the target (one, or two or three
// at an edge or a corner), by their planes' normals.
class TargetSurface {
 public:
  TargetSurface() = default;  // the target lies on no body
  // `body` in the frame of `target` (a static body: the world). Throws GeometryError for an
  // empty mesh.
  TargetSurface(const Mesh& body, const Eigen::Vector3d& target);
  bool has_body() const { return !normals_.empty(); }
  // The region from `apex`: the end plane is the nearest face that apex sees most squarely,
  // turned toward apex (a mesh's winding is not trusted); without a body, the disc's plane.
  // Throws GeometryError if apex == target or radius < 0.
  SightRegion region(const Eigen::Vector3d& apex, const Eigen::Vector3d& target,
                     double radius) const;

 private:
  std::vector<Eigen::Vector3d> normals_;
};

// Whether the region meets the triangle (a, b, c): the closed triangle and the closed region
// share a point. Exact up to rounding: for a cone, a vertex inside, an edge through it, or the
// cone through the triangle's inside; for the segment, a crossing.
bool region_meets_triangle(const SightRegion& region, const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// The triangles of `model` (in the region's frame) that may meet the region: those whose
// bounding volumes overlap boxes around it, a superset. Appends to `out`.
void region_candidates(const SightRegion& region, const CollisionModel& model,
                       std::vector<std::uint32_t>& out);

// Whether the region meets any triangle of `model` placed at `pose` (model -> region frame).
bool region_meets(const SightRegion& region, const CollisionModel& model,
                  const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity());

// The cone's surface as a closed triangle mesh, world frame: apex at `apex`, base disc of
// `radius` centred on the target, orthogonal to the axis (drawn, and the fallback criterion of
// the visibility agent). Throws GeometryError if apex == target.
Mesh make_view_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& target, double radius,
                    int segments = 16);

// Of intersection segments (the cone's surface against a body, region frame), the length that
// lies in the region's half-space: the part of the base that dips into the target's body does
// not count. The parts kept are appended to `kept` when given.
double length_in_front(const SightRegion& region, const std::vector<TriangleIntersection>& segments,
                       std::vector<TriangleIntersection>* kept = nullptr);

// The sight lines of the region: its axis, `generators` lines to the rim of the disc and
// generators / 2 to the circle of half its radius, each from the apex to where it leaves the
// region (end_tolerance short of the end plane, or at the disc). For each, the length of it
// that lies inside the environment's solids, summed: a thin panel in the way counts its
// thickness along each line, and the sum falls steadily while the cone slides off an edge —
// where the length of the cone surface's intersection line rises first (the panel's edge face
// adds to it). Closed environment surfaces with outward normals give exact lengths; an open one
// counts from where a line enters it to where it leaves or ends.
double sightline_inside_length(const CollisionModel& environment, const SightRegion& region,
                               int generators = 16);

// Whether the vision axis y_s lies inside the cone of base radius `radius` at the target.
bool axis_inside_cone(const Eigen::Vector3d& ys, const Eigen::Vector3d& apex,
                      const Eigen::Vector3d& target, double radius);

// The ε_c rule: widen by `factor` while the axis is inside, shrink by it otherwise, within
// [minimum, maximum].
double adapt_cone_radius(double radius, bool axis_inside, double minimum, double maximum,
                         double factor = 1.1);

}  // namespace dmu
