#include "volmesh/mesh/quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mesh_detail.hpp"
#include "volmesh/core/parallel.hpp"

namespace volmesh {

namespace {

// The extreme cosines of a tet's dihedral angles and its face area sum. The dihedral angle at the edge
// shared by faces f and g is pi minus the angle between their outward normals. acos decreases, so the
// extreme angles are those of the extreme cosines: two acos, not six (the pumper evaluates this for every
// tet of every star it tries). A face of zero area makes an angle 0 (degenerate).
struct DihedralCosines {
  double largest = -1, smallest = 1, area_sum = 0;
  bool degenerate = false;
};

DihedralCosines dihedral_cosines(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const Vec3 p[4] = {a, b, c, d};
  // Outward face normals (length = twice the face area), face f opposite vertex f.
  Vec3 n[4];
  double length[4];
  DihedralCosines r;
  for (int f = 0; f < 4; ++f) {
    const int* k = detail::kOutwardFace[f];
    n[f] = cross(p[k[1]] - p[k[0]], p[k[2]] - p[k[0]]);
    length[f] = norm(n[f]);
    r.area_sum += 0.5 * length[f];
  }
  for (int f = 0; f < 4; ++f)
    for (int g = f + 1; g < 4; ++g) {
      const double cosine = std::clamp(-dot(n[f], n[g]) / (length[f] * length[g]), -1.0, 1.0);
      if (!std::isfinite(cosine)) {
        r.degenerate = true;
        continue;
      }
      r.largest = std::max(r.largest, cosine);
      r.smallest = std::min(r.smallest, cosine);
    }
  return r;
}

double min_angle_deg(const DihedralCosines& r) { return r.degenerate ? 0 : std::acos(r.largest) * 180 / kPi; }

}  // namespace

double min_dihedral_deg(Vec3 a, Vec3 b, Vec3 c, Vec3 d) { return min_angle_deg(dihedral_cosines(a, b, c, d)); }

TetQuality tet_quality(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const Vec3 p[4] = {a, b, c, d};
  const DihedralCosines cosines = dihedral_cosines(a, b, c, d);
  const double area_sum = cosines.area_sum;
  TetQuality q;
  q.min_dihedral_deg = min_angle_deg(cosines);
  q.max_dihedral_deg = std::acos(cosines.smallest) * 180 / kPi;
  const Vec3 u = b - a, v = c - a, w = d - a;
  const double six_volume = dot(u, cross(v, w));
  // Circumcentre offset from a: (|u|^2 v x w + |v|^2 w x u + |w|^2 u x v) / (2 u . (v x w)).
  const Vec3 offset = (1 / (2 * six_volume)) * (dot(u, u) * cross(v, w) + dot(v, v) * cross(w, u) + dot(w, w) * cross(u, v));
  const double circumradius = norm(offset);
  const double inradius = std::abs(six_volume) / 2 / area_sum;  // 3 V / sum of face areas
  double shortest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) shortest = std::min(shortest, norm(p[j] - p[i]));
  q.radius_ratio = six_volume == 0 ? 0 : inradius / circumradius;
  q.radius_edge = six_volume == 0 ? std::numeric_limits<double>::infinity() : circumradius / shortest;
  return q;
}

void Histogram::add(double value) {
  if (counts.empty() || !std::isfinite(value)) return;
  const double position = (value - lo) / (hi - lo) * static_cast<double>(counts.size());
  const auto bin = static_cast<std::int64_t>(std::floor(position));
  ++counts[static_cast<std::size_t>(std::clamp<std::int64_t>(bin, 0, static_cast<std::int64_t>(counts.size()) - 1))];
}

namespace {

// One chunk's figures; merged in chunk order (parallel.hpp), so the sum of ratios is the same for any
// thread count.
struct QualityPart {
  QualityReport figures;
  double ratio_sum = 0;
};

void merge(QualityReport& r, const QualityReport& p) {
  r.min_dihedral_deg = std::min(r.min_dihedral_deg, p.min_dihedral_deg);
  r.max_dihedral_deg = std::max(r.max_dihedral_deg, p.max_dihedral_deg);
  r.min_radius_ratio = std::min(r.min_radius_ratio, p.min_radius_ratio);
  r.max_radius_edge = std::max(r.max_radius_edge, p.max_radius_edge);
  r.tets_below_10_deg += p.tets_below_10_deg;
  r.tets_above_170_deg += p.tets_above_170_deg;
  for (auto [into, from] : {std::pair{&r.min_dihedral, &p.min_dihedral}, std::pair{&r.max_dihedral, &p.max_dihedral}, std::pair{&r.radius_ratio, &p.radius_ratio}})
    for (std::size_t b = 0; b < into->counts.size(); ++b) into->counts[b] += from->counts[b];
}

}  // namespace

QualityReport quality_report(const TetMesh& mesh, int threads) {
  QualityReport r;
  r.tets = static_cast<std::int64_t>(mesh.tets.size());
  if (mesh.tets.empty()) return r;
  r.min_dihedral_deg = 180;
  r.min_radius_ratio = 1;
  constexpr std::size_t kGrain = 16384;
  std::vector<QualityPart> parts(chunk_count(mesh.tets.size(), kGrain), QualityPart{r, 0});
  parallel_chunks(mesh.tets.size(), kGrain, resolve_threads(threads), [&](std::size_t chunk, std::size_t begin, std::size_t end) {
    QualityPart& part = parts[chunk];
    QualityReport& p = part.figures;
    for (std::size_t k = begin; k < end; ++k) {
      const Tet& t = mesh.tets[k];
      const TetQuality q = tet_quality(mesh.points[t.v[0]], mesh.points[t.v[1]], mesh.points[t.v[2]], mesh.points[t.v[3]]);
      p.min_dihedral_deg = std::min(p.min_dihedral_deg, q.min_dihedral_deg);
      p.max_dihedral_deg = std::max(p.max_dihedral_deg, q.max_dihedral_deg);
      p.min_radius_ratio = std::min(p.min_radius_ratio, q.radius_ratio);
      p.max_radius_edge = std::max(p.max_radius_edge, q.radius_edge);
      part.ratio_sum += q.radius_ratio;
      p.tets_below_10_deg += q.min_dihedral_deg < 10;
      p.tets_above_170_deg += q.max_dihedral_deg > 170;
      p.min_dihedral.add(q.min_dihedral_deg);
      p.max_dihedral.add(q.max_dihedral_deg);
      p.radius_ratio.add(q.radius_ratio);
    }
  });
  double ratio_sum = 0;
  for (const QualityPart& part : parts) {
    merge(r, part.figures);
    ratio_sum += part.ratio_sum;
  }
  r.mean_radius_ratio = ratio_sum / static_cast<double>(mesh.tets.size());
  return r;
}

std::vector<double> min_dihedral_per_tet(const TetMesh& mesh, int threads) {
  std::vector<double> angles(mesh.tets.size());
  parallel_chunks(mesh.tets.size(), 16384, resolve_threads(threads), [&](std::size_t, std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const Tet& t = mesh.tets[k];
      angles[k] = min_dihedral_deg(mesh.points[t.v[0]], mesh.points[t.v[1]], mesh.points[t.v[2]], mesh.points[t.v[3]]);
    }
  });
  return angles;
}

DistanceStats boundary_distance(const TetMesh& mesh, const std::function<double(Vec3)>& distance, int samples_per_face) {
  DistanceStats s;
  double sum = 0;
  const auto add = [&](Vec3 p) {
    const double d = std::abs(distance(p));
    s.max_mm = std::max(s.max_mm, d);
    sum += d;
    ++s.samples;
  };
  std::vector<bool> seen(mesh.points.size(), false);
  for (const Face& f : mesh.faces) {
    for (VertexId v : f.v)
      if (!seen[v]) {
        seen[v] = true;
        add(mesh.points[v]);
      }
    // Interior samples at fixed barycentric points: the centroid, then towards each vertex.
    const Vec3 a = mesh.points[f.v[0]], b = mesh.points[f.v[1]], c = mesh.points[f.v[2]];
    const Vec3 centroid = (1.0 / 3) * (a + b + c);
    for (int k = 0; k < samples_per_face; ++k) {
      if (k == 0) {
        add(centroid);
        continue;
      }
      const Vec3 corner = k % 3 == 1 ? a : (k % 3 == 2 ? b : c);
      add(centroid + 0.5 * (corner - centroid));
    }
  }
  s.mean_mm = s.samples ? sum / static_cast<double>(s.samples) : 0;
  return s;
}

}  // namespace volmesh
