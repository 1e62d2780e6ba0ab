// Exact real roots of low-degree polynomials on an interval, and the merging of crossings
// (implementation details of the oracles, shared with the OpenVDB backend).
#pragma once

#include <vector>

#include "volmesh/oracle/oracle.hpp"

namespace volmesh::detail {

// p(t) = c[0] + c[1] t + ... + c[degree] t^degree, degree <= 4.
double evaluate(const double* c, int degree, double t);

// The points of [lo, hi] where the predicate p(t) > 0 changes value, increasing, written to `out`
// (at most `degree` of them); returns how many. Roots where p touches 0 without changing sign are not
// reported (nor pairs of transitions closer than 1e-7 of the interval: rounding splits a double root so). The interval is cut at the sign changes of p' (found recursively), so p is monotone on each
// piece and has at most one transition there, found by safeguarded Newton/bisection to about 1e-15 of the
// interval's length.
int sign_transitions(const double* c, int degree, double lo, double hi, double* out);

// Appends a label change at t to a list sorted by t, merging it with the previous change when both are at
// the same parameter (within `t_tolerance`): a 1->0 then 0->1 pair at one point is a tangential touch and
// disappears, 1->0 then 0->2 becomes 1->2.
void append_crossing(std::vector<Crossing>& out, std::size_t first, const Crossing& c, double t_tolerance);

}  // namespace volmesh::detail
