// The last resort for a label's surface that refinement leaves pinched: relabel the fewest tets.
//
// Refinement (with its manifold repair) resolves a pinch wherever the sample can resolve the surface. It
// cannot where the surface itself is pinched below the minimum size: in a label map, two voxels of one label
// that touch along an edge or at a corner, with two voxels of another label across, make the interpolated
// labels' arg-max tie along that edge, and the true interface there is two sheets crossing. There the
// surface of the mesh must be decided: this stage relabels the tets around each non-manifold edge and each
// pinched vertex, either joining the label's pieces (the gaps between them take the label) or separating
// them (the smaller pieces take a neighbour's label), whichever moves less volume and loses no component,
// until every label's surface is a closed 2-manifold or the round limit is reached. A defect that comes
// back (two fixes undoing each other) is fixed by giving all its surrounding tets one label. What moved is
// reported per label.
#pragma once

#include <cstdint>
#include <map>

#include "volmesh/core/reporter.hpp"
#include "volmesh/mesher/refine.hpp"

namespace volmesh {

struct ManifoldFixCriteria {
  int max_rounds = 32;  // each round fixes every defect found at its start; the fixes can make new ones nearby
  int threads = 1;      // for the scans for defects (0: every core); the result is the same for any count
  // Throws Error(InvalidArgument) naming the field.
  void validate() const;
};

struct LabelChange {
  std::int64_t tets_gained = 0, tets_lost = 0;
  double volume_gained_mm3 = 0, volume_lost_mm3 = 0;
};

struct ManifoldFixResult {
  int rounds = 0;                 // rounds that relabelled something
  bool hit_round_limit = false;   // stopped with defects left
  std::int64_t edges_fixed = 0, vertices_fixed = 0;  // defects resolved by a relabelling
  std::int64_t escalations = 0;  // defects that came back and were fixed by making their surroundings one label
  std::int64_t tets_relabelled = 0;
  std::int64_t nonmanifold_edges_left = 0, pinched_vertices_left = 0;  // summed over labels, as check_mesh counts
  std::map<Label, LabelChange> changes;  // per non-zero label
};

// Relabels `complex` in place (after refinement, before pumping: pumping keeps the labelled surfaces).
ManifoldFixResult fix_manifold(MeshComplex& complex, const ManifoldFixCriteria& criteria = {}, Reporter& reporter = null_reporter());

}  // namespace volmesh
