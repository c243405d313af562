#pragma once
// Triangle meshes: primitives, mesh files through assimp, validation, rigid transforms.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace dmu {

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;

  std::size_t triangle_count() const { return triangles.size(); }
  // Largest distance of a vertex from the origin of the mesh's frame.
  double radius() const;
  // Diagonal of the axis-aligned bounding box.
  double extent() const;
};

// Invalid geometry input: the message names the file (or body) and what is wrong.
class GeometryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Primitives, centred on the origin; cylinder and capsule along z.
Mesh make_box(const Eigen::Vector3d& size);
Mesh make_sphere(double radius, int segments);  // segments around the equator, >= 3
Mesh make_cylinder(double radius, double length, int segments);
Mesh make_capsule(double radius, double length, int segments);

// Applies v -> pose * (scale * v).
void transform(Mesh& mesh, const Eigen::Isometry3d& pose, double scale = 1.0);
// Appends `other` to `mesh`.
void append(Mesh& mesh, const Mesh& other);

struct MeshReport {
  std::size_t degenerate_removed = 0;  // zero-area triangles dropped
  std::size_t duplicates_removed = 0;  // second copies of a triangle (double-sided faces)
  std::size_t boundary_edges = 0;      // edges of one triangle only (an open surface)
  std::size_t non_manifold_edges = 0;  // edges of three or more triangles
};

// Checks a mesh that came from user input: not empty, finite, indices in range, every edge
// shared by at most two triangles unless `allow_non_manifold` (three surfaces meeting on one
// edge have no inside; scenes built of touching boxes, like OMPL's, are like that). Drops
// zero-area triangles and second copies of a triangle. Throws GeometryError naming `source`.
MeshReport validate_mesh(Mesh& mesh, const std::string& source, bool allow_non_manifold = false);

// Reads STL, OBJ, Collada, glTF/GLB, PLY (anything assimp reads) into one mesh, node
// transforms applied, in the file's own units. Throws GeometryError.
Mesh load_mesh_file(const std::filesystem::path& file);

// Metres per unit for "m", "cm", "mm", "in", "ft"; throws std::invalid_argument otherwise.
double unit_scale(const std::string& unit);

// Rotation from roll, pitch, yaw (radians): R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rotation_rpy(double roll, double pitch, double yaw);

}  // namespace dmu
