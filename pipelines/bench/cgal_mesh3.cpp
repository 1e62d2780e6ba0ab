// CGAL Mesh_3 on the same inputs and criteria as volmesh, for side-by-side figures: make_mesh_3 with the
// image domains of CGAL's own examples (facet angle 30, no perturb, no exude), then optionally exude_mesh_3
// (sliver_bound 0, time_limit 0), sequential or with Parallel_tag (TBB). Prints one JSON object of figures
// on stdout; with -o, writes the mesh through volmesh's writers so both tools' meshes are measured by the
// same `volmesh stats`.
//   cgal_mesh3 grey IMAGE ISO FACET_SIZE FACET_DISTANCE CELL_SIZE RADIUS_EDGE [options]
//   cgal_mesh3 labels IMAGE FACET_SIZE FACET_DISTANCE CELL_SIZE RADIUS_EDGE [options]
// options: --exude, --parallel, -o MESH, --facet-size-field SIZES.inr (facet sizes in mm, trilinear; with
// FACET_SIZE 0). A size or distance of 0 is no bound, as in CGAL.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
// make_mesh_3.h first: CGAL 5.5's Slivers_exuder.h uses Worksharing_data_structures.h in parallel builds
// without including it.
#include <CGAL/make_mesh_3.h>
#include <CGAL/exude_mesh_3.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<K>;
namespace params = CGAL::parameters;

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The cells of the complex as a volmesh mesh (CGAL's cells are positively oriented; labels are the
// subdomain indices, the image's label values), with its boundary and interface triangles derived.
template <class C3t3>
volmesh::TetMesh to_tet_mesh(const C3t3& c3t3) {
  volmesh::TetMesh mesh;
  std::map<typename C3t3::Vertex_handle, volmesh::VertexId> index;
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    volmesh::Tet t;
    for (int k = 0; k < 4; ++k) {
      const auto v = c->vertex(k);
      const auto [it, added] = index.emplace(v, static_cast<volmesh::VertexId>(mesh.points.size()));
      if (added) {
        const auto& p = v->point().point();
        mesh.points.push_back({p.x(), p.y(), p.z()});
      }
      t.v[k] = it->second;
    }
    t.label = static_cast<volmesh::MeshLabel>(c3t3.subdomain_index(c));
    mesh.tets.push_back(t);
  }
  mesh.faces = volmesh::derive_faces(mesh);
  return mesh;
}

struct Stage {
  double seconds = 0, min_deg = 180, max_deg = 0, peak_rss_mib = 0;
  long below_10 = 0, vertices = 0, tets = 0;
};

template <class C3t3>
Stage measure(const C3t3& c3t3, double seconds) {
  Stage s;
  s.seconds = seconds;
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    volmesh::Vec3 p[4];
    for (int k = 0; k < 4; ++k) {
      const auto& q = c->vertex(k)->point().point();
      p[k] = {q.x(), q.y(), q.z()};
    }
    const volmesh::TetQuality t = volmesh::tet_quality(p[0], p[1], p[2], p[3]);
    s.min_deg = std::min(s.min_deg, t.min_dihedral_deg);
    s.max_deg = std::max(s.max_deg, t.max_dihedral_deg);
    s.below_10 += t.min_dihedral_deg < 10;
  }
  s.vertices = static_cast<long>(c3t3.triangulation().number_of_vertices());
  s.tets = static_cast<long>(c3t3.number_of_cells_in_complex());
  s.peak_rss_mib = peak_rss_mib();
  return s;
}

void print_stage(const char* name, const Stage& s, bool last) {
  std::printf("  \"%s\": {\"seconds\": %.3f, \"vertices\": %ld, \"tets\": %ld, \"min_dihedral_deg\": %.3f, \"max_dihedral_deg\": %.3f, "
              "\"tets_below_10_deg\": %ld, \"peak_rss_mib\": %.1f}%s\n",
              name, s.seconds, s.vertices, s.tets, s.min_deg, s.max_deg, s.below_10, s.peak_rss_mib, last ? "" : ",");
}

// A facet size field read from an image: trilinear in the image's frame (CGAL's Image_3 is indexed from
// its origin tx, ty, tz).
struct SizeField {
  const CGAL::Image_3* image;
  template <class Point, class Index>
  double operator()(const Point& p, int, const Index&) const {
    const auto* im = image->image();
    return image->trilinear_interpolation<float, double>(p.x() - im->tx, p.y() - im->ty, p.z() - im->tz, 1e9);
  }
};

struct Run {
  bool grey = true, exude = false, parallel = false;
  std::string image, output, facet_size_field;
  double iso = 0, facet_size = 0, facet_distance = 0, cell_size = 0, radius_edge = 0;
};

template <class Concurrency>
int mesh(const Run& run) {
  using Tr = typename CGAL::Mesh_triangulation_3<Domain, CGAL::Default, Concurrency>::type;
  using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
  using Criteria = CGAL::Mesh_criteria_3<Tr>;
  const auto t_start = std::chrono::steady_clock::now();
  CGAL::Image_3 image;
  if (!image.read(run.image.c_str())) {
    std::fprintf(stderr, "cgal_mesh3: %s: cannot read\n", run.image.c_str());
    return 66;
  }
  const double read_s = seconds_since(t_start);
  auto t = std::chrono::steady_clock::now();
  // CGAL 5.5's named parameters for Mesh_3 are Boost.Parameter keywords (name = value).
  Domain domain = run.grey ? Domain::create_gray_image_mesh_domain(image, params::iso_value = run.iso, params::value_outside = 0.)
                           : Domain::create_labeled_image_mesh_domain(image);
  using Facet_criteria = typename Criteria::Facet_criteria;
  using Cell_criteria = typename Criteria::Cell_criteria;
  const Cell_criteria cells(run.radius_edge, run.cell_size);
  CGAL::Image_3 sizes;
  if (!run.facet_size_field.empty() && !sizes.read(run.facet_size_field.c_str())) {
    std::fprintf(stderr, "cgal_mesh3: %s: cannot read\n", run.facet_size_field.c_str());
    return 66;
  }
  const SizeField field{&sizes};
  const Criteria criteria = run.facet_size_field.empty() ? Criteria(Facet_criteria(30, run.facet_size, run.facet_distance), cells)
                                                          : Criteria(Facet_criteria(30, field, run.facet_distance), cells);
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_perturb(), params::no_exude());
  const Stage refine = measure(c3t3, seconds_since(t));
  Stage exude;
  if (run.exude) {
    t = std::chrono::steady_clock::now();
    CGAL::exude_mesh_3(c3t3, params::sliver_bound = 0, params::time_limit = 0);
    exude = measure(c3t3, seconds_since(t));
  }
  double write_s = 0;
  if (!run.output.empty()) {
    t = std::chrono::steady_clock::now();
    volmesh::write_mesh(to_tet_mesh(c3t3), run.output);
    write_s = seconds_since(t);
  }
  std::printf("{\n  \"tool\": \"CGAL Mesh_3 %s\",\n  \"concurrency\": \"%s\",\n  \"read_s\": %.3f,\n  \"write_s\": %.3f,\n  \"total_s\": %.3f,\n",
              CGAL_STR(CGAL_VERSION), run.parallel ? "parallel" : "sequential", read_s, write_s, seconds_since(t_start));
  std::printf("  \"peak_rss_mib\": %.1f,\n", peak_rss_mib());
  print_stage("refine", refine, !run.exude);
  if (run.exude) print_stage("exude", exude, true);
  std::printf("}\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage =
      "usage: cgal_mesh3 grey IMAGE ISO FS FD CS RE [--exude] [--parallel] [-o MESH] [--facet-size-field SIZES.inr]\n"
      "       cgal_mesh3 labels IMAGE FS FD CS RE [--exude] [--parallel] [-o MESH] [--facet-size-field SIZES.inr]\n";
  std::vector<std::string> positional;
  Run run;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--exude") run.exude = true;
    else if (arg == "--parallel") run.parallel = true;
    else if (arg == "-o" && a + 1 < argc) run.output = argv[++a];
    else if (arg == "--facet-size-field" && a + 1 < argc) run.facet_size_field = argv[++a];
    else positional.push_back(arg);
  }
  if (positional.empty() || (positional[0] != "grey" && positional[0] != "labels")) {
    std::fputs(usage, stderr);
    return 64;
  }
  run.grey = positional[0] == "grey";
  const std::size_t numbers = run.grey ? 5 : 4;
  if (positional.size() != 2 + numbers) {
    std::fputs(usage, stderr);
    return 64;
  }
  run.image = positional[1];
  std::vector<double> v;
  for (std::size_t k = 2; k < positional.size(); ++k) v.push_back(std::atof(positional[k].c_str()));
  if (run.grey) run.iso = v[0];
  const std::size_t o = run.grey ? 1 : 0;
  run.facet_size = v[o];
  run.facet_distance = v[o + 1];
  run.cell_size = v[o + 2];
  run.radius_edge = v[o + 3];
  try {
#ifdef CGAL_LINKED_WITH_TBB
    if (run.parallel) return mesh<CGAL::Parallel_tag>(run);
#else
    if (run.parallel) {
      std::fputs("cgal_mesh3: built without TBB, --parallel unavailable\n", stderr);
      return 64;
    }
#endif
    return mesh<CGAL::Sequential_tag>(run);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cgal_mesh3: %s\n", e.what());
    return 70;
  }
}
