#include "dmu/geometry/geometry.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <unordered_map>

namespace dmu {

double Mesh::radius() const {
  double r = 0.0;
  for (const auto& v : vertices) r = std::max(r, v.norm());
  return r;
}

double Mesh::extent() const {
  if (vertices.empty()) return 0.0;
  Eigen::Vector3d lo = vertices[0], hi = vertices[0];
  for (const auto& v : vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return (hi - lo).norm();
}

Eigen::Matrix3d rotation_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Mesh make_box(const Eigen::Vector3d& size) {
  if (!(size.array() > 0).all() || !size.allFinite())
    throw GeometryError("box: every size must be finite and > 0");
  const Eigen::Vector3d h = 0.5 * size;
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                            (i & 4) ? h.z() : -h.z());
  // Two triangles per face, outward normals.
  const std::uint32_t faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

namespace {

// A surface of revolution around z from a profile of (r, z) points, first and last on the
// axis (r = 0) or not: rings of `segments` vertices, caps closed with a pole vertex.
Mesh revolve(const std::vector<std::pair<double, double>>& profile, int segments) {
  Mesh m;
  std::vector<std::uint32_t> ring_start;
  for (const auto& [r, z] : profile) {
    ring_start.push_back(static_cast<std::uint32_t>(m.vertices.size()));
    if (r == 0.0) {
      m.vertices.emplace_back(0, 0, z);
      continue;
    }
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * std::numbers::pi * s / segments;
      m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  const auto n = static_cast<std::uint32_t>(segments);
  for (std::size_t k = 0; k + 1 < profile.size(); ++k) {
    const bool pole_a = profile[k].first == 0.0, pole_b = profile[k + 1].first == 0.0;
    const std::uint32_t a = ring_start[k], b = ring_start[k + 1];
    for (std::uint32_t s = 0; s < n; ++s) {
      const std::uint32_t s1 = (s + 1) % n;
      if (pole_a && pole_b) continue;
      if (pole_a) {
        m.triangles.push_back({a, b + s1, b + s});
      } else if (pole_b) {
        m.triangles.push_back({a + s, a + s1, b});
      } else {
        m.triangles.push_back({a + s, a + s1, b + s1});
        m.triangles.push_back({a + s, b + s1, b + s});
      }
    }
  }
  return m;
}

void check_segments(int segments, const char* what) {
  if (segments < 3 || segments > 100000)
    throw GeometryError(std::string(what) + ": segments must be in 3..100000");
}

}  // namespace

Mesh make_sphere(double radius, int segments) {
  check_segments(segments, "sphere");
  if (!(std::isfinite(radius) && radius > 0)) throw GeometryError("sphere: radius must be > 0");
  const int rings = std::max(2, segments / 2);
  std::vector<std::pair<double, double>> profile;
  for (int k = 0; k <= rings; ++k) {
    const double phi = std::numbers::pi * k / rings;  // from the south pole
    profile.emplace_back(k == 0 || k == rings ? 0.0 : radius * std::sin(phi),
                         -radius * std::cos(phi));
  }
  return revolve(profile, segments);
}

Mesh make_cylinder(double radius, double length, int segments) {
  check_segments(segments, "cylinder");
  if (!(std::isfinite(radius) && radius > 0 && std::isfinite(length) && length > 0))
    throw GeometryError("cylinder: radius and length must be > 0");
  const double h = 0.5 * length;
  return revolve({{0.0, -h}, {radius, -h}, {radius, h}, {0.0, h}}, segments);
}

Mesh make_capsule(double radius, double length, int segments) {
  check_segments(segments, "capsule");
  if (!(std::isfinite(radius) && radius > 0 && std::isfinite(length) && length >= 0))
    throw GeometryError("capsule: radius must be > 0 and length >= 0");
  const int quarter = std::max(1, segments / 4);
  const double h = 0.5 * length;
  std::vector<std::pair<double, double>> profile;
  for (int k = 0; k <= quarter; ++k) {  // bottom hemisphere
    const double phi = 0.5 * std::numbers::pi * k / quarter;
    profile.emplace_back(k == 0 ? 0.0 : radius * std::sin(phi), -h - radius * std::cos(phi));
  }
  for (int k = quarter; k >= 0; --k) {  // top hemisphere
    const double phi = 0.5 * std::numbers::pi * k / quarter;
    profile.emplace_back(k == 0 ? 0.0 : radius * std::sin(phi), h + radius * std::cos(phi));
  }
  if (length == 0.0) profile.erase(profile.begin() + quarter + 1);  // one equator ring
  return revolve(profile, segments);
}

void transform(Mesh& mesh, const Eigen::Isometry3d& pose, double scale) {
  for (auto& v : mesh.vertices) v = pose * (scale * v);
}

void append(Mesh& mesh, const Mesh& other) {
  const auto offset = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& t : other.triangles)
    mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

MeshReport validate_mesh(Mesh& mesh, const std::string& source, bool allow_non_manifold) {
  MeshReport report;
  if (mesh.vertices.empty() || mesh.triangles.empty())
    throw GeometryError(source + ": the mesh is empty (no triangles)");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!mesh.vertices[i].allFinite())
      throw GeometryError(source + ": vertex " + std::to_string(i) +
                          " has a non-finite coordinate (NaN or infinity)");
  const auto nv = mesh.vertices.size();
  std::vector<std::array<std::uint32_t, 3>> kept;
  kept.reserve(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv)
      throw GeometryError(source + ": triangle " + std::to_string(i) +
                          " refers to a vertex that does not exist");
    const Eigen::Vector3d n = (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                                  .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || n.squaredNorm() == 0.0) {
      ++report.degenerate_removed;
      continue;
    }
    kept.push_back(t);
  }
  if (kept.empty()) throw GeometryError(source + ": every triangle has zero area");
  mesh.triangles = std::move(kept);

  // Edge use counts, on vertex positions (files often duplicate vertices per face).
  std::map<std::array<double, 3>, std::uint32_t> welded;
  std::vector<std::uint32_t> id(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const auto& v = mesh.vertices[i];
    id[i] = welded
                .emplace(std::array<double, 3>{v.x(), v.y(), v.z()},
                         static_cast<std::uint32_t>(welded.size()))
                .first->second;
  }
  // The same triangle twice (either winding): exporters write double-sided faces so. One
  // surface, one copy.
  {
    std::set<std::array<std::uint32_t, 3>> seen;
    std::vector<std::array<std::uint32_t, 3>> unique;
    unique.reserve(mesh.triangles.size());
    for (const auto& t : mesh.triangles) {
      std::array<std::uint32_t, 3> key = {id[t[0]], id[t[1]], id[t[2]]};
      std::sort(key.begin(), key.end());
      if (seen.insert(key).second)
        unique.push_back(t);
      else
        ++report.duplicates_removed;
    }
    mesh.triangles = std::move(unique);
  }
  std::unordered_map<std::uint64_t, std::uint32_t> edges;
  edges.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      std::uint64_t a = id[t[k]], b = id[t[(k + 1) % 3]];
      if (a > b) std::swap(a, b);
      if (a != b) ++edges[(a << 32) | b];
    }
  for (const auto& [key, count] : edges) {
    if (count > 2) ++report.non_manifold_edges;
    if (count > 2 && !allow_non_manifold) {
      const auto a = static_cast<std::uint32_t>(key >> 32);
      std::array<double, 3> p{};
      for (const auto& [pos, i] : welded)
        if (i == a) p = pos;
      throw GeometryError(source + ": non-manifold mesh: an edge at (" + std::to_string(p[0]) +
                          ", " + std::to_string(p[1]) + ", " + std::to_string(p[2]) +
                          ") is shared by " + std::to_string(count) +
                          " triangles (at most 2 allowed); split the part into closed shells, or "
                          "accept it for this body with allow_non_manifold: true");
    }
    if (count == 1) ++report.boundary_edges;
  }
  return report;
}

Mesh load_mesh_file(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw GeometryError(file.string() + ": no such mesh file");
  Assimp::Importer importer;
  // Keep the file's vertices as they are (no welding or normal fixing): what is checked and
  // intersected is what the file says.
  const aiScene* scene =
      importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_SortByPType |
                                           aiProcess_PreTransformVertices);
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !scene->mRootNode)
    throw GeometryError(file.string() + ": cannot read the mesh: " + importer.GetErrorString());
  Mesh out;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;  // points, lines
    const auto offset = static_cast<std::uint32_t>(out.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v)
      out.vertices.emplace_back(mesh->mVertices[v].x, mesh->mVertices[v].y, mesh->mVertices[v].z);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      out.triangles.push_back(
          {offset + face.mIndices[0], offset + face.mIndices[1], offset + face.mIndices[2]});
    }
  }
  if (out.triangles.empty()) throw GeometryError(file.string() + ": the file holds no triangles");
  return out;
}

double unit_scale(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  if (unit == "in") return 0.0254;
  if (unit == "ft") return 0.3048;
  throw std::invalid_argument("unit must be m, cm, mm, in or ft, not '" + unit + "'");
}

}  // namespace dmu
