// The C++ half of the CGAL bridge (reference feature only; CGAL's Mesh_3 is GPL-3).
#pragma once
#include "rust/cxx.h"

namespace eitmesh {
namespace cgal {

struct CgalTets;
struct Mesh3Criteria;

CgalTets delaunay(rust::Slice<const double> points);
CgalTets mesh3(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
               const Mesh3Criteria &criteria);

}  // namespace cgal
}  // namespace eitmesh
