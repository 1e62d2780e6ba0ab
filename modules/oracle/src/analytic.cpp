#include "volmesh/oracle/analytic.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "volmesh/oracle/detail/roots.hpp"
#include "seeds.hpp"
#include "volmesh/core/error.hpp"

namespace volmesh {

AnalyticOracle::AnalyticOracle(std::vector<LevelFunction> levels, std::function<Label(const std::vector<bool>&)> label_of,
                               Box3 box, std::vector<Label> labels, int seed_resolution)
    : levels_(std::move(levels)), label_of_(std::move(label_of)), box_(box), labels_(std::move(labels)),
      seed_resolution_(seed_resolution) {
  for (const LevelFunction& l : levels_)
    if (l.degree < 1 || l.degree > 4) throw Error(ErrorCode::InvalidArgument, "analytic level function of degree " + std::to_string(l.degree) + " (1 to 4 supported)");
}

Label AnalyticOracle::subdomain_at(Vec3 p) const {
  std::vector<bool> inside(levels_.size());
  for (std::size_t i = 0; i < levels_.size(); ++i) inside[i] = levels_[i].f(p) < 0;
  return label_of_(inside);
}

namespace {

// Monomial coefficients of the degree-d polynomial through (k/d, v_k), k = 0..d (Newton's divided
// differences, then expansion): exact for a polynomial of degree <= d up to rounding.
void interpolate(const double* v, int d, double* c) {
  double dd[5] = {};
  for (int k = 0; k <= d; ++k) dd[k] = v[k];
  for (int level = 1; level <= d; ++level)
    for (int k = d; k >= level; --k) dd[k] = (dd[k] - dd[k - 1]) / (static_cast<double>(level) / d);
  // p(t) = dd0 + dd1 (t - x0) + dd2 (t - x0)(t - x1) + ...: expand by Horner from the top.
  for (int k = 0; k <= d; ++k) c[k] = 0;
  c[0] = dd[d];
  int degree = 0;
  for (int k = d - 1; k >= 0; --k) {
    const double x = static_cast<double>(k) / d;
    // c <- c * (t - x) + dd[k]
    for (int m = degree + 1; m >= 1; --m) c[m] = c[m - 1] - x * c[m];
    c[0] = -x * c[0] + dd[k];
    ++degree;
  }
}

}  // namespace

void AnalyticOracle::crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const {
  const std::size_t first = out.size();
  std::vector<double> ts;
  for (const LevelFunction& l : levels_) {
    double v[5], c[5], roots[4];
    for (int k = 0; k <= l.degree; ++k) {
      const double t = static_cast<double>(k) / l.degree;
      v[k] = -l.f(a + t * (b - a));  // predicate "inside": -f > 0
    }
    interpolate(v, l.degree, c);
    const int n = detail::sign_transitions(c, l.degree, 0, 1, roots);
    ts.insert(ts.end(), roots, roots + n);
  }
  std::sort(ts.begin(), ts.end());
  Label current = subdomain_at(a);
  for (std::size_t r = 0; r < ts.size(); ++r) {
    const double next = r + 1 < ts.size() ? ts[r + 1] : 1.0;
    const double probe = ts[r] < next ? 0.5 * (ts[r] + next) : ts[r];
    const Label after = ts[r] >= 1.0 ? subdomain_at(b) : subdomain_at(a + probe * (b - a));
    detail::append_crossing(out, first, {ts[r], a + ts[r] * (b - a), current, after}, 1e-12);
    current = out.size() > first ? out.back().after : subdomain_at(a);
  }
}

Volume AnalyticOracle::node_classes(Vec3& spacing) const {
  ImageGeometry grid;
  grid.size = {seed_resolution_, seed_resolution_, seed_resolution_};
  for (int axis = 0; axis < 3; ++axis) spacing[axis] = (box_.hi[axis] - box_.lo[axis]) / (seed_resolution_ - 1);
  Volume classes(grid, ScalarType::UInt16);
  std::map<Label, std::uint16_t> class_of;
  for (std::size_t i = 0; i < labels_.size(); ++i) class_of[labels_[i]] = static_cast<std::uint16_t>(i + 1);
  auto& c = std::get<VoxelBuffer<std::uint16_t>>(classes.storage());
  std::size_t n = 0;
  for (std::int64_t k = 0; k < grid.size[2]; ++k)
    for (std::int64_t j = 0; j < grid.size[1]; ++j)
      for (std::int64_t i = 0; i < grid.size[0]; ++i, ++n) {
        const Label l = subdomain_at({box_.lo.x + static_cast<double>(i) * spacing.x, box_.lo.y + static_cast<double>(j) * spacing.y,
                                      box_.lo.z + static_cast<double>(k) * spacing.z});
        c[n] = l == 0 ? 0 : class_of.at(l);
      }
  return classes;
}

std::vector<SurfaceSeed> AnalyticOracle::seeds() const {
  Vec3 spacing;
  const Volume classes = node_classes(spacing);
  return detail::grid_seeds(*this, classes, box_.lo, spacing);
}

ComponentCensus AnalyticOracle::component_census(const KeepComponent& keep, int volume_samples) const {
  Vec3 spacing;
  const Volume classes = node_classes(spacing);
  return detail::grid_component_census(*this, classes, box_.lo, spacing, keep, volume_samples);
}

namespace {

double squared_distance(Vec3 p, Vec3 c) { return dot(p - c, p - c); }

Box3 box_around(Vec3 c, double r) { return {c - Vec3{r, r, r}, c + Vec3{r, r, r}}; }

// A little margin so that seed grids start and end outside the shape.
Box3 grown(Box3 b, double fraction) {
  const Vec3 d = fraction * (b.hi - b.lo);
  return {b.lo - d, b.hi + d};
}

}  // namespace

AnalyticOracle make_sphere(Vec3 center, double radius_mm) {
  return AnalyticOracle({{[=](Vec3 p) { return squared_distance(p, center) - radius_mm * radius_mm; }, 2}},
                        [](const std::vector<bool>& in) { return in[0] ? 1 : 0; }, grown(box_around(center, radius_mm), 0.05), {1});
}

AnalyticOracle make_torus(Vec3 center, double major_mm, double minor_mm) {
  const double R2 = major_mm * major_mm, r2 = minor_mm * minor_mm;
  const auto f = [=](Vec3 p) {
    const Vec3 q = p - center;
    const double s = dot(q, q) + R2 - r2;
    return s * s - 4 * R2 * (q.x * q.x + q.y * q.y);
  };
  const double extent = major_mm + minor_mm;
  return AnalyticOracle({{f, 4}}, [](const std::vector<bool>& in) { return in[0] ? 1 : 0; },
                        grown({center - Vec3{extent, extent, minor_mm}, center + Vec3{extent, extent, minor_mm}}, 0.05), {1});
}

AnalyticOracle make_two_spheres(Vec3 c1, double r1_mm, Vec3 c2, double r2_mm) {
  if (norm(c2 - c1) <= r1_mm + r2_mm) throw Error(ErrorCode::InvalidArgument, "make_two_spheres: the balls intersect");
  const Box3 b1 = box_around(c1, r1_mm), b2 = box_around(c2, r2_mm);
  Box3 box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = std::min(b1.lo[a], b2.lo[a]);
    box.hi[a] = std::max(b1.hi[a], b2.hi[a]);
  }
  return AnalyticOracle({{[=](Vec3 p) { return squared_distance(p, c1) - r1_mm * r1_mm; }, 2},
                         {[=](Vec3 p) { return squared_distance(p, c2) - r2_mm * r2_mm; }, 2}},
                        [](const std::vector<bool>& in) { return in[0] || in[1] ? 1 : 0; }, grown(box, 0.05), {1});
}

AnalyticOracle make_nested_spheres(Vec3 center, double r1_mm, double r2_mm, double r3_mm) {
  if (!(0 < r1_mm && r1_mm < r2_mm && r2_mm < r3_mm)) throw Error(ErrorCode::InvalidArgument, "make_nested_spheres: need 0 < r1 < r2 < r3");
  std::vector<LevelFunction> levels;
  for (double r : {r1_mm, r2_mm, r3_mm}) levels.push_back({[=](Vec3 p) { return squared_distance(p, center) - r * r; }, 2});
  return AnalyticOracle(std::move(levels), [](const std::vector<bool>& in) { return in[0] ? 1 : in[1] ? 2 : in[2] ? 3 : 0; },
                        grown(box_around(center, r3_mm), 0.05), {1, 2, 3});
}

AnalyticOracle make_tanglecube(double scale_mm) {
  const auto f = [=](Vec3 p) {
    const double x = p.x / scale_mm, y = p.y / scale_mm, z = p.z / scale_mm;
    return x * x * x * x - 5 * x * x + y * y * y * y - 5 * y * y + z * z * z * z - 5 * z * z + 11.8;
  };
  // |x| <= 2.1 bounds the shape: with y = z at their minimum (-6.25 each), x^4 - 5x^2 < 0.7 there.
  const double e = 2.2 * scale_mm;
  return AnalyticOracle({{f, 4}}, [](const std::vector<bool>& in) { return in[0] ? 1 : 0; }, {{-e, -e, -e}, {e, e, e}}, {1});
}

Volume sample_field(const std::function<double(Vec3)>& field, const ImageGeometry& geometry) {
  std::vector<float> v(static_cast<std::size_t>(geometry.voxel_count()));
  std::size_t n = 0;
  for (std::int64_t k = 0; k < geometry.size[2]; ++k)
    for (std::int64_t j = 0; j < geometry.size[1]; ++j)
      for (std::int64_t i = 0; i < geometry.size[0]; ++i, ++n)
        v[n] = static_cast<float>(field(geometry.index_to_world({static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)})));
  return Volume(geometry, std::move(v));
}

Volume sample_labels(const Oracle& oracle, const ImageGeometry& geometry) {
  std::vector<std::uint8_t> v(static_cast<std::size_t>(geometry.voxel_count()));
  std::size_t n = 0;
  for (std::int64_t k = 0; k < geometry.size[2]; ++k)
    for (std::int64_t j = 0; j < geometry.size[1]; ++j)
      for (std::int64_t i = 0; i < geometry.size[0]; ++i, ++n) {
        const Label l = oracle.subdomain_at(geometry.index_to_world({static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)}));
        if (l < 0 || l > 255) throw Error(ErrorCode::InvalidArgument, "sample_labels: label " + std::to_string(l) + " does not fit in uint8");
        v[n] = static_cast<std::uint8_t>(l);
      }
  return Volume(geometry, std::move(v));
}

}  // namespace volmesh
