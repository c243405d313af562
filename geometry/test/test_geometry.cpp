#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "dmu/geometry/collision.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/model/scene_collision.hpp"
#include "dmu/scenario/ompl_import.hpp"
#include "dmu/scenario/scenario.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;

void expect_error(const std::function<void()>& f, const std::string& part) {
  try {
    f();
    FAIL() << "no error; expected one containing '" << part << "'";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(Geometry, PrimitivesAreClosedManifolds) {
  for (Mesh m : {make_box({1, 2, 3}), make_sphere(1, 24), make_cylinder(0.5, 2, 16),
                 make_capsule(0.4, 1, 20), make_capsule(0.4, 0, 8)}) {
    const auto report = validate_mesh(m, "primitive");
    EXPECT_EQ(report.boundary_edges, 0u);
    EXPECT_EQ(report.degenerate_removed, 0u);
  }
  EXPECT_EQ(make_box({1, 1, 1}).triangle_count(), 12u);
  EXPECT_NEAR(make_sphere(2, 64).radius(), 2.0, 1e-12);
}

TEST(Geometry, BadMeshesGetClearErrors) {
  expect_error(
      [] {
        Mesh m;
        validate_mesh(m, "empty.stl");
      },
      "empty.stl: the mesh is empty");
  expect_error(
      [] {
        Mesh m = make_box({1, 1, 1});
        m.vertices[3].x() = std::nan("");
        validate_mesh(m, "nan.obj");
      },
      "nan.obj: vertex 3 has a non-finite coordinate");
  expect_error(
      [] {
        Mesh m = make_box({1, 1, 1});
        m.triangles[0][1] = 99;
        validate_mesh(m, "idx.ply");
      },
      "refers to a vertex that does not exist");
  expect_error(
      [] {
        Mesh m = make_box({1, 1, 1});
        // A fin on a box edge: three triangles on one edge.
        m.vertices.emplace_back(-2, -2, -0.5);
        m.triangles.push_back({0, 1, static_cast<std::uint32_t>(m.vertices.size() - 1)});
        validate_mesh(m, "fin.stl");
      },
      "non-manifold");
  expect_error([] { make_box({1, -1, 1}); }, "box");
  expect_error([] { make_sphere(1, 2); }, "segments");
}

TEST(Geometry, LoadsMeshFilesAndReportsBrokenOnes) {
  const fs::path dir = fs::temp_directory_path() / ("dmu-geom-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "tet.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                    "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
  Mesh tet = load_mesh_file(dir / "tet.obj");
  EXPECT_EQ(tet.triangle_count(), 4u);
  EXPECT_EQ(validate_mesh(tet, "tet.obj").boundary_edges, 0u);
  // The same tetrahedron in the other formats the scenarios take.
  std::ofstream(dir / "tet.stl") << R"(solid tet
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 1 0
  vertex 1 0 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 0 1
 endloop
endfacet
facet normal 1 1 1
 outer loop
  vertex 1 0 0
  vertex 0 1 0
  vertex 0 0 1
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 1
  vertex 0 1 0
 endloop
endfacet
endsolid tet
)";
  std::ofstream(dir / "tet.ply")
      << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
         "property float y\nproperty float z\nelement face 4\n"
         "property list uchar int vertex_indices\nend_header\n"
         "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  std::ofstream(dir / "tet.gltf")
      << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}], )"
         R"("meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}], "buffers": [{"byteLength": 72, )"
         R"("uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAACAAEAAAABAAMAAQACAAMAAAADAAIA"}], )"
         R"("bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}], )"
         R"("accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]}, )"
         R"({"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}]})";
  for (const char* name : {"tet.stl", "tet.ply", "tet.gltf"}) {
    SCOPED_TRACE(name);
    Mesh m = load_mesh_file(dir / name);
    const auto report = validate_mesh(m, name);
    EXPECT_EQ(m.triangle_count(), 4u);
    EXPECT_EQ(report.boundary_edges, 0u);
    EXPECT_NEAR(m.extent(), std::sqrt(3.0), 1e-6);
  }
  std::ofstream(dir / "broken.stl") << "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0";
  expect_error([&] { load_mesh_file(dir / "broken.stl"); }, "broken.stl");
  std::ofstream(dir / "garbage.dae") << "<COLLADA><nothing";
  expect_error([&] { load_mesh_file(dir / "garbage.dae"); }, "garbage.dae");
  expect_error([&] { load_mesh_file(dir / "missing.glb"); }, "no such mesh file");
  fs::remove_all(dir);
}

TEST(Geometry, OmplBenchmarkScenesLoad) {
  const fs::path dir = DMU_OMPL_DIR;
  if (!fs::exists(dir)) GTEST_SKIP() << "no OMPL scenes at " << dir;
  int loaded = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".dae") continue;
    Mesh m = load_mesh_file(entry.path());
    const auto report = validate_mesh(m, entry.path().filename().string(), true);
    CollisionModel model(m);
    std::cout << entry.path().filename().string() << ": " << m.triangle_count() << " triangles, "
              << m.vertices.size() << " vertices, " << report.boundary_edges << " boundary edges, "
              << report.non_manifold_edges << " non-manifold edges, " << report.duplicates_removed
              << " duplicate triangles removed\n";
    EXPECT_GT(m.triangle_count(), 10u);
    ++loaded;
  }
  EXPECT_EQ(loaded, 10);
}

// Each OMPL problem becomes a scenario whose robot is a 6-DOF actor; its start pose is
// collision-free under the line-length criterion, as a planner's start must be.
TEST(Geometry, OmplProblemsBecomeScenarios) {
  const fs::path dir = DMU_OMPL_DIR;
  if (!fs::exists(dir)) GTEST_SKIP() << "no OMPL scenes at " << dir;
  int problems = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".cfg") continue;
    SCOPED_TRACE(entry.path().string());
    const Scenario s = parse_scenario(scenario_from_ompl_cfg(entry.path()), entry.path().string());
    ASSERT_EQ(s.model.actors.size(), 1u);
    EXPECT_EQ(s.model.actors[0].dofs.size(), 6u);
    ASSERT_EQ(s.model.bodies.size(), 2u);
    ActorCollision c(s.model, 0);
    EXPECT_FALSE(c.evaluate(s.start).colliding());
    ++problems;
  }
  EXPECT_EQ(problems, 5);
  try {
    const fs::path cfg =
        fs::temp_directory_path() / ("dmu-bad-" + std::to_string(::getpid()) + ".cfg");
    std::ofstream(cfg) << "[problem]\nrobot = r.dae\n";
    scenario_from_ompl_cfg(cfg);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("has no"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dmu
