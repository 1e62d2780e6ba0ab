// Edge contraction for the slivers vertex moves cannot fix (collapse.hpp).
#include "collapse.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <vector>

#include "dihedral.hpp"

namespace volmesh::mesher {
namespace {

constexpr VertexId kGhost = std::numeric_limits<VertexId>::max();
constexpr MeshLabel kAnyLabel = -1;

using Edge = std::array<VertexId, 2>;
using Triangle = std::array<VertexId, 3>;

template <std::size_t N>
std::array<VertexId, N> sorted(std::array<VertexId, N> a) {
  std::sort(a.begin(), a.end());
  return a;
}

template <class T>
void sort_unique(std::vector<T>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

template <class T>
std::vector<T> intersection(const std::vector<T>& a, const std::vector<T>& b) {
  std::vector<T> out;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// The link of a vertex or an edge in a tet complex closed by a ghost vertex joined to its boundary: its
// vertices, edges and triangles, each sorted.
struct Link {
  std::vector<VertexId> vertices;
  std::vector<Edge> edges;
  std::vector<Triangle> triangles;
  void add_triangle(VertexId x, VertexId y, VertexId z) {
    triangles.push_back(sorted(Triangle{x, y, z}));
    add_edge(x, y);
    add_edge(y, z);
    add_edge(x, z);
  }
  void add_edge(VertexId x, VertexId y) {
    edges.push_back(sorted(Edge{x, y}));
    vertices.push_back(x);
    vertices.push_back(y);
  }
  void finish() {
    sort_unique(vertices);
    sort_unique(edges);
    sort_unique(triangles);
  }
};

class Contractor {
 public:
  explicit Contractor(TetMesh& mesh) : mesh_(mesh), alive_(mesh.tets.size(), 1), star_(mesh.points.size()) {
    for (std::uint32_t t = 0; t < mesh.tets.size(); ++t)
      for (VertexId v : mesh.tets[t].v) star_[v].push_back(t);
  }

  bool alive(std::uint32_t t) const { return alive_[t]; }

  double angle(std::uint32_t t) const { return to_deg(tet_cosine(mesh_.tets[t], kGhost, {})); }

  // Contracts edge (a, b) into a or into b, whichever is allowed and gives the better tets; false if none.
  bool contract(VertexId a, VertexId b) {
    // The bar: the worst tet around either end (the tets around the vertex that stays and not the other
    // one are unchanged, so the mesh's worst angle cannot fall).
    double best = std::max(star_cosine(a, kGhost, {}), star_cosine(b, kGhost, {}));
    VertexId keep = kGhost;
    for (const auto& [stays, goes] : {std::pair{a, b}, std::pair{b, a}}) {
      if (!labels_within(goes, stays)) continue;
      const double cosine = star_cosine(goes, stays, mesh_.points[stays]);
      if (cosine < best && keeps_topology(stays, goes)) {
        best = cosine;
        keep = stays;
      }
    }
    if (keep == kGhost) return false;
    apply(keep, keep == a ? b : a);
    return true;
  }

  void compact() { compact_mesh(mesh_, alive_); }

 private:
  // worst_cosine of `tet` with vertex `moved` at `p` (kGhost: none moved).
  double tet_cosine(const Tet& tet, VertexId moved, Vec3 p) const {
    Vec3 q[4];
    for (int k = 0; k < 4; ++k) q[k] = tet.v[k] == moved ? p : mesh_.points[tet.v[k]];
    return worst_cosine(q);
  }

  // The worst cosine of the tets around `v` as they are (stays = kGhost), or after `v` is contracted into
  // `stays` at `p`: tets holding both are gone, the others have `stays` in place of `v`.
  double star_cosine(VertexId v, VertexId stays, Vec3 p) const {
    double largest = -1;
    for (std::uint32_t t : star_[v]) {
      const Tet& tet = mesh_.tets[t];
      if (stays != kGhost && std::find(tet.v.begin(), tet.v.end(), stays) != tet.v.end()) continue;
      largest = std::max(largest, tet_cosine(tet, stays == kGhost ? kGhost : v, p));
    }
    return largest;
  }

  // Labels around `v`, with 0 if it is on the boundary of the union of the tets.
  std::vector<MeshLabel> labels_at(VertexId v) const {
    std::vector<MeshLabel> labels;
    for (std::uint32_t t : star_[v]) labels.push_back(mesh_.tets[t].label);
    if (!boundary_triangles(v, kAnyLabel).empty()) labels.push_back(0);
    sort_unique(labels);
    return labels;
  }

  bool labels_within(VertexId goes, VertexId stays) const {
    const std::vector<MeshLabel> g = labels_at(goes), s = labels_at(stays);
    return std::includes(s.begin(), s.end(), g.begin(), g.end());
  }

  // The triangles at `v` on the boundary of the tets of `label` (kAnyLabel: of all tets): faces of one of
  // those tets only.
  std::vector<Triangle> boundary_triangles(VertexId v, MeshLabel label) const {
    std::vector<Triangle> all;
    for (std::uint32_t t : star_[v]) {
      const Tet& tet = mesh_.tets[t];
      if (label != kAnyLabel && tet.label != label) continue;
      for (int f = 0; f < 4; ++f) {
        if (tet.v[f] == v) continue;
        Triangle tri;
        for (int k = 0, n = 0; k < 4; ++k)
          if (k != f) tri[n++] = tet.v[k];
        all.push_back(sorted(tri));
      }
    }
    std::sort(all.begin(), all.end());
    std::vector<Triangle> once;
    for (std::size_t i = 0; i < all.size(); ++i) {
      const bool twice = (i + 1 < all.size() && all[i + 1] == all[i]) || (i > 0 && all[i - 1] == all[i]);
      if (!twice) once.push_back(all[i]);
    }
    return once;
  }

  // Link of `v` (w = kGhost) or of edge (v, w) in the tets of `label`, closed by the ghost vertex.
  Link link(VertexId v, VertexId w, MeshLabel label) const {
    Link l;
    for (std::uint32_t t : star_[v]) {
      const Tet& tet = mesh_.tets[t];
      if (label != kAnyLabel && tet.label != label) continue;
      std::array<VertexId, 3> rest{};
      int n = 0;
      bool has_w = false;
      for (VertexId x : tet.v) {
        if (x == v) continue;
        if (x == w)
          has_w = true;
        else if (n < 3)
          rest[n++] = x;
      }
      if (w == kGhost)
        l.add_triangle(rest[0], rest[1], rest[2]);
      else if (has_w)
        l.add_edge(rest[0], rest[1]);
    }
    for (const Triangle& tri : boundary_triangles(v, label)) {
      std::array<VertexId, 2> rest{};
      int n = 0;
      bool has_w = false;
      for (VertexId x : tri) {
        if (x == v) continue;
        if (x == w)
          has_w = true;
        else if (n < 2)
          rest[n++] = x;
      }
      if (w == kGhost)
        l.add_triangle(kGhost, rest[0], rest[1]);
      else if (has_w)
        l.add_edge(kGhost, rest[0]);
    }
    l.finish();
    return l;
  }

  // Lk(a) ∩ Lk(b) = Lk(ab) in the whole complex and in the tets of each label at both ends.
  bool keeps_topology(VertexId a, VertexId b) const {
    std::vector<MeshLabel> labels = labels_at(a);
    labels.erase(std::remove(labels.begin(), labels.end(), 0), labels.end());
    labels.push_back(kAnyLabel);
    for (MeshLabel label : labels) {
      const Link la = link(a, kGhost, label), lb = link(b, kGhost, label), lab = link(a, b, label);
      if (la.vertices.empty() || lb.vertices.empty()) continue;  // the label is at one end only: unchanged
      if (intersection(la.vertices, lb.vertices) != lab.vertices) return false;
      if (intersection(la.edges, lb.edges) != lab.edges) return false;
      if (!intersection(la.triangles, lb.triangles).empty()) return false;
    }
    return true;
  }

  void apply(VertexId stays, VertexId goes) {
    for (std::uint32_t t : star_[goes]) {
      Tet& tet = mesh_.tets[t];
      if (std::find(tet.v.begin(), tet.v.end(), stays) != tet.v.end()) {
        alive_[t] = 0;
        for (VertexId x : tet.v)
          if (x != goes) star_[x].erase(std::remove(star_[x].begin(), star_[x].end(), t), star_[x].end());
        continue;
      }
      for (VertexId& x : tet.v)
        if (x == goes) x = stays;
      star_[stays].push_back(t);
    }
    star_[goes].clear();
  }

  TetMesh& mesh_;
  std::vector<char> alive_;
  std::vector<std::vector<std::uint32_t>> star_;
};

}  // namespace

void compact_mesh(TetMesh& mesh, const std::vector<char>& alive) {
  std::vector<Tet> tets;
  for (std::uint32_t t = 0; t < mesh.tets.size(); ++t)
    if (alive[t]) tets.push_back(mesh.tets[t]);
  std::vector<VertexId> index(mesh.points.size(), kGhost);
  std::vector<Vec3> points;
  for (const Tet& t : tets)
    for (VertexId v : t.v) index[v] = 0;
  for (VertexId v = 0; v < mesh.points.size(); ++v)
    if (index[v] == 0) {
      index[v] = static_cast<VertexId>(points.size());
      points.push_back(mesh.points[v]);
    }
  for (Tet& t : tets)
    for (VertexId& v : t.v) v = index[v];
  mesh.points = std::move(points);
  mesh.tets = std::move(tets);
  mesh.faces = derive_faces(mesh);
}

CollapseResult contract_short_edges(TetMesh& mesh, const std::vector<std::pair<double, std::uint32_t>>& slivers, double target_deg, double short_ratio,
                                    double worst_ratio) {
  CollapseResult r;
  Contractor contractor(mesh);
  for (const auto& [angle, t] : slivers) {
    if (!contractor.alive(t) || contractor.angle(t) >= target_deg) continue;
    const Tet& tet = mesh.tets[t];
    // Its shortest edge, if short against its longest.
    double shortest = std::numeric_limits<double>::infinity(), longest = 0;
    VertexId a = 0, b = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const double length = norm(mesh.points[tet.v[j]] - mesh.points[tet.v[i]]);
        longest = std::max(longest, length);
        if (length < shortest) {
          shortest = length;
          a = tet.v[i];
          b = tet.v[j];
        }
      }
    const double ratio = contractor.angle(t) < target_deg / 2 ? std::max(short_ratio, worst_ratio) : short_ratio;
    if (shortest < ratio * longest && contractor.contract(a, b)) ++r.edges_contracted;
  }
  if (r.edges_contracted > 0) contractor.compact();
  return r;
}

}  // namespace volmesh::mesher
