// CGAL Mesh_3 on the same inputs and criteria as volmesh, for side-by-side figures (issue "Benchmarks
// against CGAL Mesh_3"): make_mesh_3 with the image domains of CGAL's own examples, no perturb, no exude,
// then optionally exude_mesh_3 (sliver_bound 0, time_limit 0). Prints one line of figures.
//   cgal_mesh3 grey IMAGE.inr ISO FACET_SIZE FACET_DISTANCE CELL_SIZE RADIUS_EDGE [exude]
//   cgal_mesh3 labels IMAGE.inr FACET_SIZE FACET_DISTANCE CELL_SIZE RADIUS_EDGE [exude]
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/exude_mesh_3.h>
#include <CGAL/make_mesh_3.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "volmesh/mesh/quality.hpp"

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<K>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;
namespace params = CGAL::parameters;

static double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

static void report(const char* stage, const C3t3& c3t3, double seconds) {
  double min_deg = 180, max_deg = 0;
  long below_10 = 0;
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    volmesh::Vec3 p[4];
    for (int k = 0; k < 4; ++k) {
      const auto& q = c->vertex(k)->point().point();
      p[k] = {q.x(), q.y(), q.z()};
    }
    const volmesh::TetQuality t = volmesh::tet_quality(p[0], p[1], p[2], p[3]);
    min_deg = std::min(min_deg, t.min_dihedral_deg);
    max_deg = std::max(max_deg, t.max_dihedral_deg);
    below_10 += t.min_dihedral_deg < 10;
  }
  std::printf("cgal %s: %.2f s, %zu vertices, %zu tets, dihedral %.2f..%.2f deg, %ld tets < 10 deg, peak RSS %.0f MiB\n", stage,
              seconds, static_cast<std::size_t>(c3t3.triangulation().number_of_vertices()),
              static_cast<std::size_t>(c3t3.number_of_cells_in_complex()), min_deg, max_deg, below_10, peak_rss_mib());
}

int main(int argc, char** argv) {
  if (argc < 7) {
    std::fprintf(stderr, "usage: cgal_mesh3 grey IMAGE ISO FS FD CS RE [exude] | labels IMAGE FS FD CS RE [exude]\n");
    return 64;
  }
  const std::string mode = argv[1];
  const bool grey = mode == "grey";
  const int first = grey ? 4 : 3;
  if (argc < first + 4) return 64;
  CGAL::Image_3 image;
  if (!image.read(argv[2])) {
    std::fprintf(stderr, "cgal_mesh3: cannot read %s\n", argv[2]);
    return 66;
  }
  const auto t0 = std::chrono::steady_clock::now();
  // CGAL 5.5's named parameters for Mesh_3 are Boost.Parameter keywords (name = value).
  Domain domain = grey ? Domain::create_gray_image_mesh_domain(image, params::iso_value = std::atof(argv[3]), params::value_outside = 0.)
                       : Domain::create_labeled_image_mesh_domain(image);
  const Criteria criteria(params::facet_angle = 30, params::facet_size = std::atof(argv[first]),
                          params::facet_distance = std::atof(argv[first + 1]), params::cell_size = std::atof(argv[first + 2]),
                          params::cell_radius_edge_ratio = std::atof(argv[first + 3]));
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_perturb(), params::no_exude());
  report("refine", c3t3, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (argc > first + 4 && std::string(argv[first + 4]) == "exude") {
    const auto t1 = std::chrono::steady_clock::now();
    CGAL::exude_mesh_3(c3t3, params::sliver_bound = 0, params::time_limit = 0);
    report("exude", c3t3, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
  }
  return 0;
}
