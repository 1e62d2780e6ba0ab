// Relabelling for the manifold fix: the moves it weighs (join or separate a label's pieces, or make a
// defect's surroundings one label), what they cost, and the account of what moved.
#pragma once

#include <limits>
#include <vector>

#include "complex.hpp"
#include "volmesh/mesher/manifold.hpp"

namespace volmesh::mesher {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// A set of cells that would all take one new label.
struct Move {
  std::vector<Cell> cells;
  Label to = 0;
};

class Relabeller {
 public:
  Relabeller(Complex& complex, ManifoldFixResult& result) : complex_(complex), result_(result) {}

  // What the moves cost: the volume of the relabelled cells whose centroid the oracle puts in another label
  // than the new one, then (a thousandth as much) the volume relabelled; kNever if one of them would remove
  // a connected component of a label from the mesh (every cell of it relabelled): joining or separating must
  // not lose a tissue. A cell's label is the oracle's at its circumcentre, which can lie far outside a flat
  // cell; its centroid says better which side the cell is on, so where two sheets were sampled too coarsely
  // to be told apart, the cells spanning the gap go to the gap and the sheets stay apart.
  double cost(const std::vector<Move>& moves) const;
  // Relabels the moves' cells and accounts for it in the result, per label.
  void apply(const std::vector<Move>& moves);

 private:
  // True if some labelled cell of `cells` is face-connected, through cells of its label, only to cells of
  // `cells`: its component would be gone. The search stays within `cells` and their neighbours.
  bool removes_a_component(const std::vector<Cell>& cells) const;

  Complex& complex_;
  ManifoldFixResult& result_;
};

// A run of consecutive cells (around an edge) or a face-connected group (around a vertex), all of the
// defect's label or all not.
struct Piece {
  std::vector<Cell> cells;
  bool in_label = false, has_infinite = false;
  double volume = 0;
  Label neighbour = 0;  // pieces of the label: the label they take when separated
};

// Separating keeps the largest piece of the label and gives the others their neighbour's label; joining
// keeps the largest other piece (or the one with the infinite cells, which cannot be relabelled) and gives
// the others the label. The cheaper of the two is applied; false if neither is possible.
bool join_or_separate(const std::vector<Piece>& pieces, Label label, Relabeller& relabeller);

// The escalation for a defect that a fix made come back (two fixes undoing each other): every finite cell
// around it takes the label that fills most of their volume, which leaves no surface through the edge or
// the vertex at all. Its own rim may be pinched in turn, and escalates in turn: the uniform region grows
// until the surface closes around it.
bool make_uniform(const Complex& complex, const std::vector<Cell>& cells, Relabeller& relabeller);

}  // namespace volmesh::mesher
