// CGAL's Delaunay_triangulation_3 of a point set: finite tets as point indices.
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <stdexcept>
#include <utility>
#include <vector>

#include "eitmesh/cpp/cgal_bridge.h"
#include "eitmesh/src/bridge/cgal.rs.h"

namespace eitmesh {
namespace cgal {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<uint32_t, K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, Tds>;

CgalTets delaunay(rust::Slice<const double> points) {
  if (points.size() % 3 != 0) throw std::invalid_argument("points must come in triples");
  std::vector<std::pair<K::Point_3, uint32_t>> pts;
  pts.reserve(points.size() / 3);
  for (size_t i = 0; i < points.size() / 3; ++i) {
    pts.emplace_back(K::Point_3(points[3 * i], points[3 * i + 1], points[3 * i + 2]), static_cast<uint32_t>(i));
  }
  // Range insertion: CGAL sorts spatially (Hilbert/BRIO) itself.
  Delaunay dt(pts.begin(), pts.end());
  CgalTets out;
  out.tets.reserve(4 * dt.number_of_finite_cells());
  for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c) {
    for (int k = 0; k < 4; ++k) out.tets.push_back(c->vertex(k)->info());
  }
  return out;
}

}  // namespace cgal
}  // namespace eitmesh
