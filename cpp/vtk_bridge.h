// The C++ half of the VTK bridge: arrays in, arrays out, errors as exceptions
// (cxx turns them into Rust `Result`s). No VTK type crosses the bridge.
#pragma once
#include "rust/cxx.h"
#include <memory>

namespace eitmesh {
namespace vtk {

struct PolyArrays;
struct VtkData;

PolyArrays fill_holes(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
                      double max_hole_size);
PolyArrays clip_plane(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
                      rust::Slice<const double> origin, rust::Slice<const double> normal);
VtkData read_file(rust::Str path);

// Owns one vtkImplicitPolyDataDistance and its surface (defined in the .cc file).
class Distance {
 public:
  Distance();
  ~Distance();
  struct Impl;
  std::unique_ptr<Impl> impl;
};
std::unique_ptr<Distance> new_distance(rust::Slice<const double> points,
                                       rust::Slice<const uint32_t> tris);
void evaluate_distance(Distance &d, rust::Slice<const double> xyz, rust::Slice<double> out);

}  // namespace vtk
}  // namespace eitmesh
