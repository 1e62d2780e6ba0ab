#include "volmesh/oracle/detail/roots.hpp"

#include <algorithm>
#include <cmath>

namespace volmesh::detail {

namespace {
constexpr double kTouchTolerance = 1e-7;
}  // namespace

double evaluate(const double* c, int degree, double t) {
  double v = c[degree];
  for (int i = degree - 1; i >= 0; --i) v = v * t + c[i];
  return v;
}

namespace {

// The transition of the predicate p > 0 on [lo, hi] where p is monotone and the predicate differs at the
// ends. Keeps a bracket [x0, x1] with predicate(x0) = s0; Newton steps that leave the bracket bisect.
double transition_in(const double* c, const double* d, int degree, double lo, double hi, bool s0) {
  double x0 = lo, x1 = hi;
  double x = 0.5 * (lo + hi);
  const double tolerance = 1e-15 * std::max(1.0, std::abs(hi - lo)) + 1e-300;
  for (int iteration = 0; iteration < 200 && x1 - x0 > tolerance; ++iteration) {
    const double v = evaluate(c, degree, x);
    if ((v > 0) == s0)
      x0 = x;
    else
      x1 = x;
    const double slope = evaluate(d, degree - 1, x);
    double next = slope != 0 ? x - v / slope : 0.5 * (x0 + x1);
    if (!(next > x0 && next < x1)) next = 0.5 * (x0 + x1);
    if (next == x) next = 0.5 * (x0 + x1);
    x = next;
  }
  // x1 is the first point known to have the other predicate value: the transition, to tolerance.
  return x1;
}

int trim_degree(const double* c, int degree) {
  double scale = 0;
  for (int i = 0; i <= degree; ++i) scale = std::max(scale, std::abs(c[i]));
  while (degree > 0 && std::abs(c[degree]) <= 1e-14 * scale) --degree;
  return degree;
}

}  // namespace

int sign_transitions(const double* c, int degree, double lo, double hi, double* out) {
  degree = trim_degree(c, degree);
  if (degree == 0 || !(hi > lo)) return 0;
  // Pieces on which p is monotone: cut at the transitions of p' (its sign changes).
  double d[4];
  for (int i = 1; i <= degree; ++i) d[i - 1] = i * c[i];
  double cuts[6];
  int n_cuts = 0;
  cuts[n_cuts++] = lo;
  if (degree >= 2) n_cuts += sign_transitions(d, degree - 1, lo, hi, cuts + 1);
  cuts[n_cuts++] = hi;

  int count = 0;
  bool s = evaluate(c, degree, lo) > 0;
  for (int piece = 0; piece + 1 < n_cuts; ++piece) {
    const double a = cuts[piece], b = cuts[piece + 1];
    const bool sb = evaluate(c, degree, b) > 0;
    if (sb != s) {
      const double t = transition_in(c, d, degree, a, b, s);
      // A transition back at (nearly) the same point as the previous one is a touch, a root of even
      // multiplicity. Rounding makes p <= 0 on an interval of width ~sqrt(machine epsilon) around a double
      // root, hence the tolerance: two true crossings that close are a chord no mesh can resolve.
      if (count > 0 && t - out[count - 1] <= kTouchTolerance * (hi - lo))
        --count;
      else
        out[count++] = t;
      s = sb;
    }
  }
  return count;
}

void append_crossing(std::vector<Crossing>& out, std::size_t first, const Crossing& c, double t_tolerance) {
  if (c.before == c.after) return;
  if (out.size() > first && c.t - out.back().t <= t_tolerance) {
    out.back().after = c.after;
    if (out.back().before == out.back().after) out.pop_back();
    return;
  }
  out.push_back(c);
}

}  // namespace volmesh::detail
