// Vertex perturbation on the final mesh (perturb.hpp): hill climbing on the worst dihedral angle of each
// sliver vertex's star, along the gradient of the worst tet's smallest angle, then away from the face of
// that tet opposite the vertex, with a halving line search.
#include "volmesh/mesher/perturb.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "collapse.hpp"
#include "dihedral.hpp"
#include "volmesh/core/error.hpp"

namespace volmesh {
namespace {

using mesher::cross3;
using mesher::dot3;
using mesher::kDegPerRad;
using mesher::kInvalid;
using mesher::kOutwardFace;
using mesher::min_dihedral_deg;
using mesher::to_deg;
using mesher::worst_cosine;

// The affine map from the oracle's grid frame to the world, and back, found from the oracle's own map.
struct Frame {
  Vec3 origin;
  Mat3 to_world, to_grid;
  explicit Frame(const Oracle& oracle) : origin(oracle.grid_to_world({0, 0, 0})) {
    for (int c = 0; c < 3; ++c) {
      Vec3 e;
      e[c] = 1;
      const Vec3 column = oracle.grid_to_world(e) - origin;
      for (int r = 0; r < 3; ++r) to_world.m[r][c] = column[r];
    }
    const double det = to_world.determinant();
    const auto& m = to_world.m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        // Inverse = adjugate / determinant: cofactor of (c, r).
        const int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
        to_grid.m[r][c] = (m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]) / det;
      }
  }
  Vec3 grid(Vec3 world) const { return to_grid * (world - origin); }
  Vec3 world(Vec3 grid) const { return origin + to_world * grid; }
};

constexpr Vec3 kFixedDirections[] = {{1, 0, 0},  {-1, 0, 0},  {0, 1, 0},  {0, -1, 0}, {0, 0, 1},  {0, 0, -1}, {1, 1, 1},
                                     {-1, -1, -1}, {1, -1, 1}, {-1, 1, -1}, {1, 1, -1}, {-1, -1, 1}, {-1, 1, 1}, {1, -1, -1}};

enum class Kind : std::uint8_t { Interior, Surface, Fixed };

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

class Perturber {
 public:
  Perturber(TetMesh& mesh, const Oracle& oracle, const PerturbCriteria& criteria)
      : mesh_(mesh), oracle_(oracle), criteria_(criteria), frame_(oracle), tets_of_(incidence(mesh.points.size(), mesh.tets)),
        faces_of_(incidence(mesh.points.size(), mesh.faces)) {
    classify();
  }

  std::int64_t fixed_vertices() const { return std::count(kind_.begin(), kind_.end(), Kind::Fixed); }

  double tet_angle(std::uint32_t t) const {
    const Tet& tet = mesh_.tets[t];
    const Vec3 p[4] = {mesh_.points[tet.v[0]], mesh_.points[tet.v[1]], mesh_.points[tet.v[2]], mesh_.points[tet.v[3]]};
    return min_dihedral_deg(p);
  }

  // Tries to improve the star of `v`; true if it moved. A vertex that found no move is not tried again
  // until a vertex of its star moves (nothing it depends on has changed).
  bool improve(VertexId v) {
    if (kind_[v] == Kind::Fixed || settled_[v]) return false;
    const bool moved = climb(v);
    if (!moved) {
      settled_[v] = 1;
      return false;
    }
    for (std::uint32_t i = tets_of_.start[v]; i < tets_of_.start[v + 1]; ++i)
      for (VertexId w : mesh_.tets[tets_of_.items[i]].v) settled_[w] = 0;
    return true;
  }

  bool is_surface(VertexId v) const { return kind_[v] == Kind::Surface; }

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
      const Vec3 normal = kind_[v] == Kind::Surface ? surface_normal(v) : Vec3{};
      if (kind_[v] == Kind::Surface && norm(normal) == 0) return moved;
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
    kind_.assign(n, Kind::Interior);
    settled_.assign(n, 0);
    pair_.assign(n, {0, 0});
    const Box3 box = oracle_.bounding_box();
    const double tolerance = 1e-9 * norm(box.hi - box.lo);
    for (VertexId v = 0; v < n; ++v) {
      const std::uint32_t first = faces_of_.start[v], last = faces_of_.start[v + 1];
      if (first == last) continue;
      const Face& f0 = mesh_.faces[faces_of_.items[first]];
      kind_[v] = Kind::Surface;
      pair_[v] = {f0.inside, f0.outside};
      for (std::uint32_t i = first; i < last; ++i) {
        const Face& f = mesh_.faces[faces_of_.items[i]];
        if (f.inside != f0.inside || f.outside != f0.outside) kind_[v] = Kind::Fixed;
      }
      const Vec3 g = frame_.grid(mesh_.points[v]);
      for (int a = 0; a < 3; ++a)
        if (g[a] <= box.lo[a] + tolerance || g[a] >= box.hi[a] - tolerance) kind_[v] = Kind::Fixed;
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
    crossings_.clear();
    const Vec3 a = frame_.grid(p - half_length * normal), b = frame_.grid(p + half_length * normal);
    oracle_.crossings(a, b, crossings_);
    const auto [l0, l1] = pair_[v];
    double best = std::numeric_limits<double>::infinity();
    for (const Crossing& c : crossings_) {
      const bool same_pair = (c.before == l0 && c.after == l1) || (c.before == l1 && c.after == l0);
      if (same_pair && std::abs(c.t - 0.5) < best) {
        best = std::abs(c.t - 0.5);
        *out = frame_.world(c.point);
      }
    }
    return std::isfinite(best);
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
      const bool surface = kind_[v] == Kind::Surface;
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
  const Frame frame_;
  const Incidence tets_of_, faces_of_;
  std::vector<Kind> kind_;
  std::vector<char> settled_;
  std::vector<std::pair<MeshLabel, MeshLabel>> pair_;  // a surface vertex's (inside, outside)
  mutable std::vector<Crossing> crossings_;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void PerturbCriteria::validate() const {
  if (!(target_deg > 0 && target_deg < 70.5))
    throw Error(ErrorCode::InvalidArgument, "target_deg", std::to_string(target_deg) + " must be in (0, 70.5) degrees");
  if (max_passes < 1) throw Error(ErrorCode::InvalidArgument, "max_passes", std::to_string(max_passes) + " must be >= 1");
  if (!(max_step > 0 && max_step < 1)) throw Error(ErrorCode::InvalidArgument, "max_step", std::to_string(max_step) + " must be in (0, 1)");
  if (!(contract_ratio >= 0 && contract_ratio < 1))
    throw Error(ErrorCode::InvalidArgument, "contract_ratio", std::to_string(contract_ratio) + " must be in [0, 1)");
  if (!(facet_distance_mm >= 0) || !std::isfinite(facet_distance_mm))
    throw Error(ErrorCode::InvalidArgument, "facet_distance_mm", std::to_string(facet_distance_mm) + " must be >= 0");
  if (!(time_limit_s >= 0) || !std::isfinite(time_limit_s))
    throw Error(ErrorCode::InvalidArgument, "time_limit_s", std::to_string(time_limit_s) + " must be >= 0");
}

std::string_view to_string(PerturbStop stop) {
  switch (stop) {
    case PerturbStop::Target: return "target";
    case PerturbStop::NoImprovement: return "no improvement";
    case PerturbStop::PassLimit: return "pass limit";
    case PerturbStop::TimeLimit: return "time limit";
  }
  return "unknown";
}

PerturbResult perturb(TetMesh& mesh, const Oracle& oracle, const PerturbCriteria& criteria, Reporter& reporter) {
  criteria.validate();
  const auto start = std::chrono::steady_clock::now();
  PerturbResult r;
  // The tets below the target, worst first (ties by index: deterministic), and the smallest angle.
  const auto slivers = [&](double* smallest) {
    std::vector<std::pair<double, std::uint32_t>> found;
    *smallest = 180;
    for (std::uint32_t t = 0; t < mesh.tets.size(); ++t) {
      const Tet& tet = mesh.tets[t];
      const Vec3 p[4] = {mesh.points[tet.v[0]], mesh.points[tet.v[1]], mesh.points[tet.v[2]], mesh.points[tet.v[3]]};
      const double angle = min_dihedral_deg(p);
      *smallest = std::min(*smallest, angle);
      if (angle < criteria.target_deg) found.emplace_back(angle, t);
    }
    std::sort(found.begin(), found.end());
    return found;
  };
  std::vector<std::pair<double, std::uint32_t>> bad = slivers(&r.min_dihedral_before_deg);
  r.slivers_before = static_cast<std::int64_t>(bad.size());
  if (criteria.contract_ratio > 0 && !bad.empty()) {
    r.edges_contracted = mesher::contract_short_edges(mesh, criteria.target_deg, criteria.contract_ratio).edges_contracted;
    double smallest = 0;
    bad = slivers(&smallest);
  }
  Perturber perturber(mesh, oracle, criteria);
  r.fixed_vertices = perturber.fixed_vertices();
  const std::vector<Vec3> original = mesh.points;
  std::vector<char> moved(mesh.points.size(), 0);
  r.stopped_by = PerturbStop::Target;
  while (!bad.empty()) {
    if (r.passes == criteria.max_passes) {
      r.stopped_by = PerturbStop::PassLimit;
      break;
    }
    ++r.passes;
    std::int64_t moves_in_pass = 0;
    bool out_of_time = false;
    for (std::size_t i = 0; i < bad.size() && !out_of_time; ++i) {
      if (i % 256 == 0) {
        reporter.throw_if_cancelled("perturb");
        reporter.progress("perturb", static_cast<double>(i) / static_cast<double>(bad.size()), "pass " + std::to_string(r.passes));
        out_of_time = criteria.time_limit_s > 0 && seconds_since(start) > criteria.time_limit_s;
      }
      const std::uint32_t t = bad[i].second;
      for (int k = 0; k < 4 && perturber.tet_angle(t) < criteria.target_deg; ++k) {
        const VertexId v = mesh.tets[t].v[k];
        if (!perturber.improve(v)) continue;
        ++moves_in_pass;
        moved[v] = 1;
      }
    }
    r.moves += moves_in_pass;
    double smallest = 0;
    bad = slivers(&smallest);
    if (out_of_time) {
      r.stopped_by = PerturbStop::TimeLimit;
      break;
    }
    if (moves_in_pass == 0) {
      r.stopped_by = PerturbStop::NoImprovement;
      break;
    }
  }
  double smallest = 0;
  r.slivers_after = static_cast<std::int64_t>(slivers(&smallest).size());
  r.min_dihedral_after_deg = smallest;
  for (VertexId v = 0; v < mesh.points.size(); ++v) {
    if (!moved[v]) continue;
    ++r.vertices_moved;
    r.surface_vertices_moved += perturber.is_surface(v);
    r.max_displacement_mm = std::max(r.max_displacement_mm, norm(mesh.points[v] - original[v]));
  }
  r.seconds = seconds_since(start);
  reporter.progress("perturb", 1, std::to_string(r.vertices_moved) + " vertices moved");
  return r;
}

}  // namespace volmesh
