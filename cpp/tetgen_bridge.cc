#define TETLIBRARY
#include <tetgen.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "eitmesh/cpp/tetgen_bridge.h"
#include "eitmesh/src/bridge/tetgen.rs.h"

namespace eitmesh {
namespace tetgen {

namespace {

const char *reason(int code) {
  switch (code) {
    case 1: return "out of memory";
    case 2: return "internal error";
    case 3: return "self-intersecting input surface";
    case 4: return "a very small input feature size was detected";
    case 5: return "two very close input facets were detected";
    case 10: return "an input error was detected";
    default: return "unknown error";
  }
}

void set_points(tetgenio &in, rust::Slice<const double> points) {
  if (points.size() % 3 != 0) throw std::invalid_argument("points must come in triples");
  in.firstnumber = 0;
  in.numberofpoints = static_cast<int>(points.size() / 3);
  in.pointlist = new REAL[points.size()];
  for (size_t i = 0; i < points.size(); ++i) in.pointlist[i] = points[i];
}

void set_facets(tetgenio &in, rust::Slice<const uint32_t> tris) {
  if (tris.size() % 3 != 0) throw std::invalid_argument("triangles must come in triples");
  const int nf = static_cast<int>(tris.size() / 3);
  in.numberoffacets = nf;
  in.facetlist = new tetgenio::facet[nf];
  in.facetmarkerlist = nullptr;
  for (int i = 0; i < nf; ++i) {
    tetgenio::facet &f = in.facetlist[i];
    tetgenio::init(&f);
    f.numberofpolygons = 1;
    f.polygonlist = new tetgenio::polygon[1];
    tetgenio::polygon &p = f.polygonlist[0];
    tetgenio::init(&p);
    p.numberofvertices = 3;
    p.vertexlist = new int[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tris[3 * i + k];
      if (v >= static_cast<uint32_t>(in.numberofpoints)) throw std::out_of_range("triangle index out of range");
      p.vertexlist[k] = static_cast<int>(v);
    }
  }
}

void run(const std::string &switches, tetgenio &in, tetgenio &out) {
  std::vector<char> sw(switches.begin(), switches.end());
  sw.push_back('\0');
  try {
    tetrahedralize(sw.data(), &in, &out);
  } catch (int code) {
    throw std::runtime_error(std::string("TetGen: ") + reason(code) + " (code " + std::to_string(code) + ")");
  }
}

TetArrays collect(const tetgenio &out) {
  TetArrays r;
  r.points.reserve(static_cast<size_t>(3 * out.numberofpoints));
  for (int i = 0; i < 3 * out.numberofpoints; ++i) r.points.push_back(out.pointlist[i]);
  const int corners = out.numberofcorners;
  r.tets.reserve(static_cast<size_t>(4 * out.numberoftetrahedra));
  for (int t = 0; t < out.numberoftetrahedra; ++t) {
    for (int k = 0; k < 4; ++k) r.tets.push_back(static_cast<uint32_t>(out.tetrahedronlist[t * corners + k]));
  }
  return r;
}

}  // namespace

TetArrays delaunay(rust::Slice<const double> points) {
  tetgenio in, out;
  set_points(in, points);
  run("Q", in, out);
  return collect(out);
}

TetArrays mesh_surface(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
                       rust::Str switches) {
  tetgenio in, out;
  set_points(in, points);
  set_facets(in, tris);
  run(std::string(switches), in, out);
  return collect(out);
}

rust::Vec<uint32_t> self_intersections(rust::Slice<const double> points,
                                       rust::Slice<const uint32_t> tris) {
  tetgenio in, out;
  set_points(in, points);
  set_facets(in, tris);
  run("pdQ", in, out);
  rust::Vec<uint32_t> faces;
  for (int i = 0; i < 3 * out.numberoftrifaces; ++i) faces.push_back(static_cast<uint32_t>(out.trifacelist[i]));
  return faces;
}

}  // namespace tetgen
}  // namespace eitmesh
