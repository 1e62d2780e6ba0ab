// Seeds on every boundary component, found from the voxel grid (private to the oracle module).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh::detail {

// Point `index` of `points` in a grid cell, in [0, 1)^3 of the cell: Korobov's rank-1 lattice (1, 19, 19^2)
// / points (each coordinate takes every stratum of [0, 1) once), shifted by a fixed pseudo-random amount
// per cell (a hash of `cell`: deterministic). A regular grid of samples cannot see a voxel face moved by
// less than its spacing, where the face lies at the same place in every cell; the shifted lattice measures
// such volumes without bias over many cells, and no point of it falls on a cell's mid-planes, where a label
// map's interpolated indicators tie.
std::array<double, 3> lattice_point(std::size_t cell, int index, int points);

// `node_labels` holds the label class of each grid node (an integer Volume, value = class, 0 allowed) whose
// node (i, j, k) sits at grid point `origin + (i, j, k) * spacing`. For every pair of face-adjacent
// connected components of different classes, the first grid edge joining them (in x-fastest scan order)
// is cut by `oracle.crossings`, and its first crossing becomes a seed. A one-voxel inclusion is a component
// and so gets a seed.
std::vector<SurfaceSeed> grid_seeds(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing);

// The face-connected components of non-zero classes of `node_labels` (same layout), in the order of their
// first node, each labelled by the oracle at that node: counted per label, and the nodes of those `keep`
// selects; with volume_samples > 0, each label's volume (ComponentCensus::volume_mm3).
ComponentCensus grid_component_census(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing, const KeepComponent& keep,
                                      int volume_samples);

}  // namespace volmesh::detail
