// Vertex moves of perturbation (perturb.hpp): hill climbing on the worst dihedral angle of each sliver
// vertex's star, along the gradient of the worst tet's smallest angle, then away from the face of that tet
// opposite the vertex, then along fixed directions, with a halving line search. Connectivity is never
// changed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include "dihedral.hpp"
#include "surface_projection.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/mesher/perturb.hpp"

namespace volmesh::mesher {

inline constexpr Vec3 kFixedDirections[] = {{1, 0, 0},    {-1, 0, 0}, {0, 1, 0},   {0, -1, 0}, {0, 0, 1},   {0, 0, -1}, {1, 1, 1},
                                            {-1, -1, -1}, {1, -1, 1}, {-1, 1, -1}, {1, 1, -1}, {-1, -1, 1}, {-1, 1, 1}, {1, -1, -1}};

enum class VertexKind : std::uint8_t { Interior, Surface, Fixed };

// Compressed lists: the items of key k are items[start[k] .. start[k + 1]).
struct Incidence {
  std::vector<std::uint32_t> start, items;
};

template <class Element>
Incidence incidence(std::size_t vertices, const std::vector<Element>& elements) {
  Incidence inc;
  inc.start.assign(vertices + 1, 0);
  for (const auto& e : elements)
    for (VertexId v : e.v) ++inc.start[v + 1];
  std::partial_sum(inc.start.begin(), inc.start.end(), inc.start.begin());
  inc.items.resize(inc.start.back());
  std::vector<std::uint32_t> fill(inc.start.begin(), inc.start.end() - 1);
  for (std::uint32_t i = 0; i < elements.size(); ++i)
    for (VertexId v : elements[i].v) inc.items[fill[v]++] = i;
  return inc;
}

class VertexMover {
 public:
  VertexMover(TetMesh& mesh, const Oracle& oracle, const PerturbCriteria& criteria)
      : mesh_(mesh),
        oracle_(oracle),
        criteria_(criteria),
        surface_(oracle),
        tets_of_(incidence(mesh.points.size(), mesh.tets)),
        faces_of_(incidence(mesh.points.size(), mesh.faces)) {
    classify();
  }

  std::int64_t fixed_vertices() const { return std::count(kind_.begin(), kind_.end(), VertexKind::Fixed); }

  double tet_angle(std::uint32_t t) const {
    const Tet& tet = mesh_.tets[t];
    const Vec3 p[4] = {mesh_.points[tet.v[0]], mesh_.points[tet.v[1]], mesh_.points[tet.v[2]], mesh_.points[tet.v[3]]};
    return min_dihedral_deg(p);
  }

  // Tries to improve the star of `v`; true if it moved. A vertex that found no move is not tried again
  // until a vertex of its star moves (nothing it depends on has changed).
  bool improve(VertexId v) {
    if (kind_[v] == VertexKind::Fixed || settled_[v]) return false;
    const bool moved = climb(v);
    if (!moved) {
      settled_[v] = 1;
      return false;
    }
    for (std::uint32_t i = tets_of_.start[v]; i < tets_of_.start[v + 1]; ++i)
      for (VertexId w : mesh_.tets[tets_of_.items[i]].v) settled_[w] = 0;
    return true;
  }

  bool is_surface(VertexId v) const { return kind_[v] == VertexKind::Surface; }

 private:
  static constexpr int kIterations = 6;
  static constexpr int kHalvings = 6;
  static constexpr double kMinGain = 0.01;  // relative

  // Up to kIterations steps of a line search, each along the first of these directions that raises the
  // star's worst angle: the gradient of the worst tet's smallest angle, away from that tet's face opposite
  // `v`, then the axes and diagonals (where the worst angle is tied between tets, the gradient of one
  // may lower another). Surface vertices use their tangent components.
  bool climb(VertexId v) {
    bool moved = false;
    for (int iteration = 0; iteration < kIterations; ++iteration) {
      std::uint32_t worst = 0;
      const double current = to_deg(star_cosine(v, mesh_.points[v], &worst));
      const double shortest = shortest_edge(v);
      const Vec3 normal = kind_[v] == VertexKind::Surface ? surface_normal(v) : Vec3{};
      if (kind_[v] == VertexKind::Surface && norm(normal) == 0) return moved;
      bool stepped = try_direction(v, tangent(angle_gradient(v, worst, shortest), normal), normal, current, shortest) ||
                     try_direction(v, tangent(away_from_opposite_face(v, worst), normal), normal, current, shortest);
      for (std::size_t d = 0; !stepped && d < std::size(kFixedDirections); ++d)
        stepped = try_direction(v, tangent(kFixedDirections[d], normal), normal, current, shortest);
      if (!stepped) break;
      moved = true;
    }
    return moved;
  }

  void classify() {
    const std::size_t n = mesh_.points.size();
    kind_.assign(n, VertexKind::Interior);
    settled_.assign(n, 0);
    pair_.assign(n, {0, 0});
    const Box3 box = oracle_.bounding_box();
    const double tolerance = 1e-9 * norm(box.hi - box.lo);
    for (VertexId v = 0; v < n; ++v) {
      const std::uint32_t first = faces_of_.start[v], last = faces_of_.start[v + 1];
      if (first == last) continue;
      const Face& f0 = mesh_.faces[faces_of_.items[first]];
      kind_[v] = VertexKind::Surface;
      pair_[v] = {f0.inside, f0.outside};
      for (std::uint32_t i = first; i < last; ++i) {
        const Face& f = mesh_.faces[faces_of_.items[i]];
        if (f.inside != f0.inside || f.outside != f0.outside) kind_[v] = VertexKind::Fixed;
      }
      const Vec3 g = surface_.to_grid(mesh_.points[v]);
      for (int a = 0; a < 3; ++a)
        if (g[a] <= box.lo[a] + tolerance || g[a] >= box.hi[a] - tolerance) kind_[v] = VertexKind::Fixed;
    }
  }

  // The cosine of the smallest dihedral angle of the tets around `v` with `v` at `p` (kInvalid if one is
  // not positive), and which tet has it; it stops early, with a value above `limit`, once one tet is worse.
  double star_cosine(VertexId v, Vec3 p, std::uint32_t* worst = nullptr, double limit = kInvalid) const {
    double largest = -1;
    for (std::uint32_t i = tets_of_.start[v]; i < tets_of_.start[v + 1]; ++i) {
      const std::uint32_t t = tets_of_.items[i];
      const Tet& tet = mesh_.tets[t];
      Vec3 q[4];
      for (int k = 0; k < 4; ++k) q[k] = tet.v[k] == v ? p : mesh_.points[tet.v[k]];
      const double cosine = worst_cosine(q);
      if (cosine > largest) {
        largest = cosine;
        if (worst) *worst = t;
        if (largest > limit) return largest;
      }
    }
    return largest;
  }

  double shortest_edge(VertexId v) const {
    double shortest = std::numeric_limits<double>::infinity();
    for (std::uint32_t i = tets_of_.start[v]; i < tets_of_.start[v + 1]; ++i)
      for (VertexId w : mesh_.tets[tets_of_.items[i]].v)
        if (w != v) shortest = std::min(shortest, norm(mesh_.points[w] - mesh_.points[v]));
    return shortest;
  }

  Vec3 face_normal(const Face& f, VertexId v, Vec3 p) const {
    Vec3 q[3];
    for (int k = 0; k < 3; ++k) q[k] = f.v[k] == v ? p : mesh_.points[f.v[k]];
    return cross(q[1] - q[0], q[2] - q[0]);
  }

  // Unit normal of the surface at `v` (area-weighted over its faces, all of one label pair), or zero.
  Vec3 surface_normal(VertexId v) const {
    Vec3 sum;
    for (std::uint32_t i = faces_of_.start[v]; i < faces_of_.start[v + 1]; ++i)
      sum = sum + face_normal(mesh_.faces[faces_of_.items[i]], v, mesh_.points[v]);
    const double length = norm(sum);
    return length > 0 ? (1 / length) * sum : Vec3{};
  }

  static Vec3 tangent(Vec3 d, Vec3 normal) { return d - dot(d, normal) * normal; }

  // Central differences of the worst tet's smallest angle in `v`'s position.
  Vec3 angle_gradient(VertexId v, std::uint32_t t, double shortest) const {
    const Tet& tet = mesh_.tets[t];
    const double h = 1e-4 * shortest;
    Vec3 gradient;
    for (int a = 0; a < 3; ++a) {
      double value[2];
      for (int s = 0; s < 2; ++s) {
        Vec3 q[4];
        for (int k = 0; k < 4; ++k) q[k] = mesh_.points[tet.v[k]];
        for (int k = 0; k < 4; ++k)
          if (tet.v[k] == v) q[k][a] += s == 0 ? h : -h;
        value[s] = min_dihedral_deg(q);
      }
      gradient[a] = (value[0] - value[1]) / (2 * h);
    }
    return gradient;
  }

  // The normal of the face of tet `t` opposite `v`, pointing towards `v`: the direction that raises a
  // sliver's height over that face.
  Vec3 away_from_opposite_face(VertexId v, std::uint32_t t) const {
    const Tet& tet = mesh_.tets[t];
    for (int f = 0; f < 4; ++f) {
      if (tet.v[f] != v) continue;
      const int* k = kOutwardFace[f];
      return -1.0 * cross(mesh_.points[tet.v[k[1]]] - mesh_.points[tet.v[k[0]]], mesh_.points[tet.v[k[2]]] - mesh_.points[tet.v[k[0]]]);
    }
    return {};
  }

  // The crossing of `v`'s label pair nearest to `p` along the normal line through it, in world coordinates.
  bool project(VertexId v, Vec3 p, Vec3 normal, double half_length, Vec3* out) const {
    return surface_.project(p, normal, half_length, pair_[v].first, pair_[v].second, out);
  }

  // How far the centroid of face `f`, with `v` at `p`, is from the surface of `v`'s label pair along the
  // face's normal: searched within twice the facet distance, infinite beyond.
  double face_offset(const Face& f, VertexId v, Vec3 p) const {
    Vec3 q[3];
    for (int k = 0; k < 3; ++k) q[k] = f.v[k] == v ? p : mesh_.points[f.v[k]];
    const Vec3 centroid = (1.0 / 3) * (q[0] + q[1] + q[2]);
    const Vec3 n = cross(q[1] - q[0], q[2] - q[0]);
    const double range = 2 * criteria_.facet_distance_mm;
    Vec3 crossing;
    if (!project(v, centroid, (1 / norm(n)) * n, range, &crossing)) return std::numeric_limits<double>::infinity();
    return norm(crossing - centroid);
  }

  // No face at `v` turns over (the surface does not fold where `v` moved to `p`), and none ends farther from
  // the surface than the facet distance and than it was.
  bool faces_acceptable(VertexId v, Vec3 p) const {
    for (std::uint32_t i = faces_of_.start[v]; i < faces_of_.start[v + 1]; ++i) {
      const Face& f = mesh_.faces[faces_of_.items[i]];
      if (dot(face_normal(f, v, p), face_normal(f, v, mesh_.points[v])) <= 0) return false;
    }
    if (criteria_.facet_distance_mm <= 0) return true;
    for (std::uint32_t i = faces_of_.start[v]; i < faces_of_.start[v + 1]; ++i) {
      const Face& f = mesh_.faces[faces_of_.items[i]];
      const double after = face_offset(f, v, p);
      if (after > criteria_.facet_distance_mm && after > face_offset(f, v, mesh_.points[v])) return false;
    }
    return true;
  }

  bool try_direction(VertexId v, Vec3 direction, Vec3 normal, double current, double shortest) {
    const double length = norm(direction);
    if (!(length > 0) || !std::isfinite(length)) return false;
    const Vec3 unit = (1 / length) * direction;
    const double needed = std::cos(std::min(current * (1 + kMinGain), 90.0) / kDegPerRad);
    double step = criteria_.max_step * shortest;
    for (int k = 0; k < kHalvings; ++k, step *= 0.5) {
      Vec3 candidate = mesh_.points[v] + step * unit;
      const bool surface = kind_[v] == VertexKind::Surface;
      if (surface && !project(v, candidate, normal, criteria_.max_step * shortest, &candidate)) continue;
      // A rise by kMinGain (relative) at least, so that passes end rather than creep; the faces (oracle
      // calls) checked last.
      if (star_cosine(v, candidate, nullptr, needed) <= needed && (!surface || faces_acceptable(v, candidate))) {
        mesh_.points[v] = candidate;
        return true;
      }
    }
    return false;
  }

  TetMesh& mesh_;
  const Oracle& oracle_;
  const PerturbCriteria& criteria_;
  const SurfaceProjector surface_;
  const Incidence tets_of_, faces_of_;
  std::vector<VertexKind> kind_;
  std::vector<char> settled_;
  std::vector<std::pair<MeshLabel, MeshLabel>> pair_;  // a surface vertex's (inside, outside)
};

}  // namespace volmesh::mesher
