#include "volmesh/mesh/check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>
#include <vector>

#include "mesh_detail.hpp"
#include "volmesh/core/parallel.hpp"
#include "volmesh/mesh/quadratic.hpp"
#include "volmesh/mesh/surface_topology.hpp"

namespace volmesh {

bool MeshCheck::ok() const {
  return inverted_tets == 0 && curved_not_valid == 0 && bad_vertex_ids == 0 && overshared_faces == 0 && nonmanifold_edges == 0 && pinched_vertices == 0 && unused_vertices == 0 &&
         missing_faces == 0 && spurious_faces == 0 && misoriented_faces == 0;
}

namespace {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

double triangle_area(const TetMesh& m, const Face& f) {
  return 0.5 * norm(cross(m.points[f.v[1]] - m.points[f.v[0]], m.points[f.v[2]] - m.points[f.v[0]]));
}

void note(std::vector<std::string>& findings, std::int64_t count, const std::string& what, std::int64_t first = -1) {
  if (count == 0) return;
  std::string line = std::to_string(count) + " " + what;
  if (first >= 0) line += " (first: " + std::to_string(first) + ")";
  findings.push_back(line);
}

}  // namespace

MeshCheck check_mesh(const TetMesh& mesh, Reporter& reporter, int threads) {
  // Where the passes start, as fractions of the time (a 290,000-tet mesh of 50 labels took 3.5 s): tets and
  // faces, conformity, deriving the faces, indexing and matching the listed ones, the labels' surfaces.
  constexpr double kConformity = 0.01, kDerive = 0.2, kIndex = 0.4, kMatch = 0.5, kSurfaces = 0.6;
  const auto step = [&](double fraction) {
    reporter.throw_if_cancelled("check");
    reporter.progress("check", fraction);
  };
  step(0);
  MeshCheck r;
  const std::size_t n_points = mesh.points.size();
  std::vector<bool> used(n_points, false);
  const bool quadratic = mesh.quadratic();
  const std::size_t n_edge_nodes = mesh.edge_nodes.points.size();
  const auto bad_edge_nodes = [&](const auto& nodes) { return std::any_of(nodes.begin(), nodes.end(), [&](std::uint32_t e) { return e >= n_edge_nodes; }); };
  // A tet naming a vertex or mid-edge node beyond the lists.
  const auto bad_tet = [&](std::size_t t) {
    const auto& v = mesh.tets[t].v;
    return std::any_of(v.begin(), v.end(), [&](VertexId id) { return id >= n_points; }) || (quadratic && bad_edge_nodes(mesh.edge_nodes.tet_edges[t]));
  };
  if (quadratic && (mesh.edge_nodes.tet_edges.size() != mesh.tets.size() || mesh.edge_nodes.face_edges.size() != mesh.faces.size())) {
    r.bad_vertex_ids = 1;
    r.findings.push_back("the mid-edge nodes are not listed for every tet and face");
    return r;
  }
  // Per tet: ids, orientation, a curved tet's Bernstein bound, the labels' volumes; by chunks on the
  // threads, merged in chunk order (the same sums for any thread count, parallel.hpp).
  struct Part {
    std::int64_t bad = 0, inverted = 0, curved_not_valid = 0;
    std::int64_t first_bad = -1, first_inverted = -1, first_curved_not_valid = -1;
    std::map<MeshLabel, LabelTopology> labels;
  };
  constexpr std::size_t kGrain = 8192;
  std::vector<Part> parts(chunk_count(mesh.tets.size(), kGrain));
  parallel_chunks(mesh.tets.size(), kGrain, resolve_threads(threads), [&](std::size_t chunk, std::size_t begin, std::size_t end) {
    Part& p = parts[chunk];
    const auto first = [](std::int64_t& at, std::size_t t) {
      if (at < 0) at = static_cast<std::int64_t>(t);
    };
    for (std::size_t t = begin; t < end; ++t) {
      const Tet& tet = mesh.tets[t];
      if (bad_tet(t)) {
        first(p.first_bad, t);
        ++p.bad;
        continue;
      }
      double volume = signed_volume(mesh, tet);
      if (!(volume > 0)) {
        first(p.first_inverted, t);
        ++p.inverted;
      }
      if (quadratic) {
        // A curved tet is valid where its Jacobian is positive, which its Bernstein bound proves (quadratic.hpp);
        // its volume is the curved one.
        const TetNodes nodes = tet_node_points(mesh, t);
        if (!is_straight(nodes)) {
          const std::array<double, 20> c = jacobian_bernstein(nodes);
          if (!(jacobian_bounds(c).min > 0)) {
            first(p.first_curved_not_valid, t);
            ++p.curved_not_valid;
          }
          volume = bernstein_volume(c);
        }
      }
      LabelTopology& l = p.labels[tet.label];
      ++l.tets;
      l.volume_mm3 += volume;
    }
  });
  std::int64_t first_inverted = -1, first_bad = -1, first_curved_not_valid = -1;
  for (const Part& p : parts) {
    r.bad_vertex_ids += p.bad;
    r.inverted_tets += p.inverted;
    r.curved_not_valid += p.curved_not_valid;
    if (first_bad < 0) first_bad = p.first_bad;
    if (first_inverted < 0) first_inverted = p.first_inverted;
    if (first_curved_not_valid < 0) first_curved_not_valid = p.first_curved_not_valid;
    for (const auto& [label, part] : p.labels) {
      LabelTopology& l = r.labels[label];
      l.tets += part.tets;
      l.volume_mm3 += part.volume_mm3;
    }
  }
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (!bad_tet(t))
      for (VertexId v : mesh.tets[t].v) used[v] = true;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    if (std::any_of(mesh.faces[f].v.begin(), mesh.faces[f].v.end(), [&](VertexId v) { return v >= n_points; }) || (quadratic && bad_edge_nodes(mesh.edge_nodes.face_edges[f])))
      ++r.bad_vertex_ids;
  r.unused_vertices = std::count(used.begin(), used.end(), false);
  note(r.findings, r.inverted_tets, "inverted or flat tets", first_inverted);
  note(r.findings, r.curved_not_valid, "curved tets whose Jacobian is not proved positive", first_curved_not_valid);
  note(r.findings, r.bad_vertex_ids, "tets or faces with vertex ids beyond the point list", first_bad);
  note(r.findings, r.unused_vertices, "vertices used by no tet");
  if (r.bad_vertex_ids) return r;  // the rest would index out of bounds

  // Conformity and the faces the labels imply.
  step(kConformity);
  // By ranges of vertices on the threads (FaceGroups), each range's findings kept apart and added up in
  // range order: the faces come out in the order of one sequential pass.
  struct Groups {
    std::int64_t overshared = 0;
    std::vector<std::array<std::uint32_t, 2>> same_label;  // tets across a face, same label
    std::vector<Face> derived;
  };
  const detail::FaceGroups groups(mesh);
  constexpr std::size_t kVertexGrain = 16384;
  std::vector<Groups> ranges(chunk_count(groups.vertices(), kVertexGrain));
  parallel_chunks(groups.vertices(), kVertexGrain, resolve_threads(threads), [&](std::size_t chunk, std::size_t begin, std::size_t end) {
    Groups& g = ranges[chunk];
    groups.visit(begin, end, [&](const detail::TetFace* first, const detail::TetFace* last) {
      if (last - first > 2) ++g.overshared;
      if (last - first == 2 && mesh.tets[first[0].tet].label == mesh.tets[first[1].tet].label) g.same_label.push_back({first[0].tet, first[1].tet});
      detail::derive_face(mesh, first, last, g.derived);
    });
  });
  UnionFind tets(mesh.tets.size());
  std::vector<Face> expected;  // derive_faces(mesh), from the same pass
  for (const Groups& g : ranges) {
    r.overshared_faces += g.overshared;
    for (const auto& [a, b] : g.same_label) tets.unite(a, b);
    expected.insert(expected.end(), g.derived.begin(), g.derived.end());
  }
  ranges.clear();
  note(r.findings, r.overshared_faces, "triangles shared by more than two tets (non-conforming)");
  // Tets are united only with tets of their label, so each component of a label has one root, a tet of it.
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (tets.find(static_cast<std::uint32_t>(t)) == t) ++r.labels[mesh.tets[t].label].components;

  step(kDerive);
  sort_faces(expected);
  step(kIndex);
  using Key = std::tuple<std::array<VertexId, 3>, MeshLabel, MeshLabel>;
  const auto key_of = [](const Face& f) {
    auto k = f.v;
    std::sort(k.begin(), k.end());
    return Key{k, f.inside, f.outside};
  };
  // Sorted lists, not trees (with the surfaces' below, skull-S's check went from 0.52 to 0.34 s on two
  // threads): the derived faces by key, the last of equal keys kept; the listed faces' keys, each once.
  std::vector<std::pair<Key, const Face*>> wanted;
  wanted.reserve(expected.size());
  for (const Face& f : expected) wanted.emplace_back(key_of(f), &f);
  std::stable_sort(wanted.begin(), wanted.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  {
    std::size_t kept = 0;
    for (std::size_t k = 0; k < wanted.size(); ++k)
      if (k + 1 == wanted.size() || wanted[k + 1].first != wanted[k].first) wanted[kept++] = wanted[k];
    wanted.resize(kept);
  }
  step(kMatch);
  std::vector<Key> listed;
  listed.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces) {
    const Key k = key_of(f);
    listed.push_back(k);
    const auto it = std::lower_bound(wanted.begin(), wanted.end(), k, [](const auto& w, const Key& key) { return w.first < key; });
    if (it == wanted.end() || it->first != k) {
      ++r.spurious_faces;
      continue;
    }
    // Same triangle, same labels: the orientation must match the derived one (an even permutation).
    const auto& w = it->second->v;
    const bool same = (f.v[0] == w[0] && f.v[1] == w[1]) || (f.v[0] == w[1] && f.v[1] == w[2]) || (f.v[0] == w[2] && f.v[1] == w[0]);
    if (!same) ++r.misoriented_faces;
  }
  std::sort(listed.begin(), listed.end());
  listed.erase(std::unique(listed.begin(), listed.end()), listed.end());
  for (const auto& [k, f] : wanted)
    if (!std::binary_search(listed.begin(), listed.end(), k)) ++r.missing_faces;
  note(r.findings, r.missing_faces, "label changes between tets with no boundary/interface triangle listed");
  note(r.findings, r.spurious_faces, "listed triangles that are not a label change");
  note(r.findings, r.misoriented_faces, "triangles whose normal points into their inside label");

  // Each label's boundary surface (every derived face with the label on one side): closed, manifold,
  // its Euler characteristic and components.
  std::map<MeshLabel, std::vector<const Face*>> surfaces;
  for (const Face& f : expected) {
    surfaces[f.inside].push_back(&f);
    if (f.outside != 0) surfaces[f.outside].push_back(&f);
  }
  // One label per chunk, on the threads (a label's figures depend on its faces alone), added up in label
  // order.
  struct SurfaceFigures {
    std::int64_t nonmanifold_edges = 0, pinched_vertices = 0;
    LabelTopology topology;
  };
  step(kSurfaces);
  const std::vector<std::pair<MeshLabel, std::vector<const Face*>>> by_label(surfaces.begin(), surfaces.end());
  std::vector<SurfaceFigures> figures(by_label.size());
  parallel_chunks(by_label.size(), 1, resolve_threads(threads), [&](std::size_t k, std::size_t, std::size_t) {
    reporter.throw_if_cancelled("check");
    const std::vector<const Face*>& faces = by_label[k].second;
    // The edges as (smaller end, larger end, face) sorted, the vertices sorted once each: flat lists, not
    // trees (a one-label mesh has all its faces in one chunk).
    std::vector<std::array<std::uint32_t, 3>> edges;
    std::vector<VertexId> vertices;
    edges.reserve(3 * faces.size());
    vertices.reserve(3 * faces.size());
    for (std::uint32_t i = 0; i < faces.size(); ++i)
      for (int e = 0; e < 3; ++e) {
        const VertexId a = faces[i]->v[e], b = faces[i]->v[(e + 1) % 3];
        edges.push_back({std::min(a, b), std::max(a, b), i});
        vertices.push_back(a);
      }
    std::sort(edges.begin(), edges.end());
    std::sort(vertices.begin(), vertices.end());
    const std::size_t vertex_count = static_cast<std::size_t>(std::unique(vertices.begin(), vertices.end()) - vertices.begin());
    // Each run of one edge: its faces joined, and a non-manifold edge unless it has exactly two (as
    // nonmanifold_edges() counts them, from the list already sorted here).
    UnionFind parts(faces.size());
    SurfaceFigures& out = figures[k];
    std::size_t edge_count = 0;
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i + 1;
      for (; j < edges.size() && edges[j][0] == edges[i][0] && edges[j][1] == edges[i][1]; ++j) parts.unite(edges[i][2], edges[j][2]);
      ++edge_count;
      out.nonmanifold_edges += j - i != 2;
      i = j;
    }
    std::vector<SurfaceTriangle> triangles;
    for (const Face* f : faces) triangles.push_back({f->v[0], f->v[1], f->v[2]});
    out.pinched_vertices = static_cast<std::int64_t>(pinched_vertices(triangles).size());
    int components = 0;
    double area = 0;
    for (std::uint32_t i = 0; i < faces.size(); ++i) {
      components += parts.find(i) == i;
      area += triangle_area(mesh, *faces[i]);
    }
    out.topology.surface_components = components;
    out.topology.euler_characteristic = static_cast<std::int64_t>(vertex_count) - static_cast<std::int64_t>(edge_count) + static_cast<std::int64_t>(faces.size());
    out.topology.boundary_area_mm2 = area;
  });
  for (std::size_t k = 0; k < by_label.size(); ++k) {
    r.nonmanifold_edges += figures[k].nonmanifold_edges;
    r.pinched_vertices += figures[k].pinched_vertices;
    LabelTopology& l = r.labels[by_label[k].first];
    l.surface_components = figures[k].topology.surface_components;
    l.euler_characteristic = figures[k].topology.euler_characteristic;
    l.boundary_area_mm2 = figures[k].topology.boundary_area_mm2;
  }
  note(r.findings, r.nonmanifold_edges, "boundary edges not shared by exactly two triangles of a label's surface");
  note(r.findings, r.pinched_vertices, "boundary vertices where a label's surface is pinched (two sheets touch)");
  reporter.progress("check", 1);
  return r;
}

}  // namespace volmesh
