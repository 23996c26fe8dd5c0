// CGAL Mesh_3 of a closed polyhedral surface, with perturbation and exudation.
// Kept alone in this file: it is slow and memory-hungry to compile.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polyhedral_mesh_domain_3.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/make_mesh_3.h>

#include <array>
#include <map>
#include <stdexcept>
#include <vector>

#include "eitmesh/cpp/cgal_bridge.h"
#include "eitmesh/src/bridge/cgal.rs.h"

namespace eitmesh {
namespace cgal {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Polyhedron = CGAL::Polyhedron_3<K>;
using Domain = CGAL::Polyhedral_mesh_domain_3<Polyhedron, K>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;
}  // namespace

CgalTets mesh3(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
               const Mesh3Criteria &c) {
  if (points.size() % 3 != 0 || tris.size() % 3 != 0) throw std::invalid_argument("arrays must come in triples");
  std::vector<K::Point_3> pts;
  for (size_t i = 0; i < points.size() / 3; ++i) pts.emplace_back(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
  std::vector<std::array<std::size_t, 3>> polys;
  for (size_t t = 0; t < tris.size() / 3; ++t) {
    std::array<std::size_t, 3> p = {tris[3 * t], tris[3 * t + 1], tris[3 * t + 2]};
    for (auto v : p) if (v >= pts.size()) throw std::out_of_range("triangle index out of range");
    polys.push_back(p);
  }
  Polyhedron poly;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(pts, polys, poly);
  if (!poly.is_closed()) throw std::invalid_argument("CGAL Mesh_3 needs a closed surface");
  Domain domain(poly);
  namespace params = CGAL::parameters;
  Criteria criteria(params::facet_angle = c.facet_angle, params::facet_size = c.facet_size,
                    params::facet_distance = c.facet_distance,
                    params::cell_radius_edge_ratio = c.cell_radius_edge_ratio,
                    params::cell_size = c.cell_size);
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_lloyd(), params::no_odt(),
                                      params::perturb(), params::exude());
  CgalTets out;
  std::map<Tr::Vertex_handle, uint32_t> index;
  for (auto cell = c3t3.cells_in_complex_begin(); cell != c3t3.cells_in_complex_end(); ++cell) {
    for (int k = 0; k < 4; ++k) {
      auto v = cell->vertex(k);
      auto it = index.find(v);
      if (it == index.end()) {
        it = index.emplace(v, static_cast<uint32_t>(index.size())).first;
        const auto p = v->point().point();
        out.points.push_back(p.x());
        out.points.push_back(p.y());
        out.points.push_back(p.z());
      }
      out.tets.push_back(it->second);
    }
  }
  return out;
}

}  // namespace cgal
}  // namespace eitmesh
