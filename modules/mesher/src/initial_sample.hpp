// The initial sample P_i of the refinement (paper, section 3).
#pragma once

#include <vector>

#include "volmesh/core/geometry.hpp"
#include "volmesh/mesher/criteria.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh::mesher {

// The oracle's seeds, one or more on every boundary component, and the crossings of the boundary with the
// edges of a lattice over the oracle's box, so that the first restricted Delaunay triangulation is not
// empty; points closer than a third of the lattice step to an earlier one are dropped (the paper's P_i is
// sparse: refinement adds the rest). Deterministic: candidates are taken in a fixed order.
std::vector<Vec3> initial_sample(const Oracle& oracle, const RefineCriteria& criteria);

}  // namespace volmesh::mesher
