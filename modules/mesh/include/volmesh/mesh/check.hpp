// Validation of a TetMesh: what a solver would choke on, found before it does. Findings, not exceptions:
// an inverted tet in a mesh read from another tool is something to report.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "volmesh/core/reporter.hpp"
#include "volmesh/mesh/tet_mesh.hpp"

namespace volmesh {

struct LabelTopology {
  std::int64_t tets = 0;
  int components = 0;         // connected components of the label's tets (through shared faces)
  int surface_components = 0;  // connected components of the label's boundary surface (through edges)
  std::int64_t euler_characteristic = 0;  // V - E + F of the label's boundary surface (2 per sphere)
  double volume_mm3 = 0;
  double boundary_area_mm2 = 0;
};

struct MeshCheck {
  std::int64_t inverted_tets = 0;          // orientation <= 0
  // Quadratic meshes: tets whose Jacobian's Bernstein bound is not positive (quadratic.hpp); their label
  // volumes are the curved ones.
  std::int64_t curved_not_valid = 0;
  std::int64_t bad_vertex_ids = 0;         // tets or faces naming a vertex that does not exist
  std::int64_t overshared_faces = 0;       // triangles shared by more than two tets (not conforming)
  std::int64_t nonmanifold_edges = 0;      // boundary edges of a label's surface not used by exactly 2 faces
  std::int64_t pinched_vertices = 0;       // boundary vertices where a label's surface is not one fan
  std::int64_t unused_vertices = 0;        // vertices in no tet
  std::int64_t missing_faces = 0;          // label changes between tets with no listed face
  std::int64_t spurious_faces = 0;         // listed faces that are not a label change
  std::int64_t misoriented_faces = 0;      // listed faces whose normal points into `inside`
  std::map<MeshLabel, LabelTopology> labels;

  bool ok() const;
  // One line per kind of defect found ("3 inverted tets (first: tet 17)"), empty if ok().
  std::vector<std::string> findings;
};

// Reports progress as stage "check" and polls `reporter` between its passes and labels (seconds on a
// mesh of a million tets: a cancel waited for all of it); throws Error(Cancelled) if asked to stop.
// `threads`: for the per-tet pass (0: every core); the result is the same for any count.
MeshCheck check_mesh(const TetMesh& mesh, Reporter& reporter = null_reporter(), int threads = 1);

}  // namespace volmesh
