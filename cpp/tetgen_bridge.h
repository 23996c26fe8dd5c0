// The C++ half of the TetGen bridge (reference feature only; TetGen is AGPL-3).
#pragma once
#include "rust/cxx.h"

namespace eitmesh {
namespace tetgen {

struct TetArrays;

TetArrays delaunay(rust::Slice<const double> points);
TetArrays mesh_surface(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
                       rust::Str switches);
rust::Vec<uint32_t> self_intersections(rust::Slice<const double> points,
                                       rust::Slice<const uint32_t> tris);

}  // namespace tetgen
}  // namespace eitmesh
