// Each label's boundary in the complex, as the manifold repair and the manifold fix read it.
#pragma once

#include <map>
#include <vector>

#include "complex.hpp"
#include "volmesh/core/parallel.hpp"
#include "volmesh/mesh/surface_topology.hpp"

namespace volmesh::mesher {

struct LabelSurface {
  std::vector<SurfaceTriangle> triangles;  // vertex insertion indices
  struct Side {
    Cell cell;
    int facet;
  };
  std::vector<Side> sides;  // each triangle's facet, seen from the cell of the smaller label
};

// The facets between cells of different labels, each once per non-zero label it bounds, in the order of
// the finite cells. (No labelled cell touches an infinite one: the far corners keep the hull away from the
// domain.) The scan is shared by the team's threads; the result is the same for any count.
std::map<Label, LabelSurface> label_surfaces(const Complex& complex, ThreadTeam& team);

}  // namespace volmesh::mesher
