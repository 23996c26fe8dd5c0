#include "eitmesh/cpp/vtk_bridge.h"
#include "eitmesh/src/bridge/vtk.rs.h"

#include <stdexcept>
#include <string>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkClipPolyData.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkDataSet.h>
#include <vtkFillHolesFilter.h>
#include <vtkIdTypeArray.h>
#include <vtkImageData.h>
#include <vtkImplicitPolyDataDistance.h>
#include <vtkJPEGReader.h>
#include <vtkBMPReader.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPNGReader.h>
#include <vtkPlane.h>
#include <vtkPointData.h>
#include <vtkFieldData.h>
#include <vtkStringArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkSTLReader.h>
#include <vtkTriangleFilter.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUnstructuredGridReader.h>

namespace eitmesh {
namespace vtk {

namespace {

// Collects VTK error events so that they become exceptions instead of console noise.
class ErrorCatcher : public vtkCommand {
 public:
  static ErrorCatcher *New() { return new ErrorCatcher; }
  void Execute(vtkObject *, unsigned long event, void *data) override {
    if (event == vtkCommand::ErrorEvent && message.empty()) {
      message = data ? static_cast<const char *>(data) : "unknown VTK error";
    }
  }
  std::string message;
};

void watch(vtkObject *obj, ErrorCatcher *catcher) {
  obj->AddObserver(vtkCommand::ErrorEvent, catcher);
  obj->AddObserver(vtkCommand::WarningEvent, catcher);
}

void check(const ErrorCatcher *catcher, const char *what) {
  if (!catcher->message.empty()) {
    throw std::runtime_error(std::string(what) + ": " + catcher->message);
  }
}

vtkSmartPointer<vtkPolyData> to_polydata(rust::Slice<const double> points,
                                         rust::Slice<const uint32_t> tris) {
  if (points.size() % 3 != 0 || tris.size() % 3 != 0) {
    throw std::invalid_argument("points and triangles must come in triples");
  }
  const size_t n = points.size() / 3;
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(static_cast<vtkIdType>(n));
  for (size_t i = 0; i < n; ++i) {
    pts->SetPoint(static_cast<vtkIdType>(i), points[3 * i], points[3 * i + 1], points[3 * i + 2]);
  }
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  cells->AllocateExact(static_cast<vtkIdType>(tris.size() / 3), static_cast<vtkIdType>(tris.size()));
  for (size_t t = 0; t < tris.size(); t += 3) {
    vtkIdType ids[3] = {tris[t], tris[t + 1], tris[t + 2]};
    for (auto id : ids) {
      if (id < 0 || static_cast<size_t>(id) >= n) {
        throw std::out_of_range("triangle index out of range");
      }
    }
    cells->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(pts);
  poly->SetPolys(cells);
  return poly;
}

PolyArrays from_polydata(vtkPolyData *poly) {
  PolyArrays out;
  const vtkIdType n = poly->GetNumberOfPoints();
  out.points.reserve(static_cast<size_t>(3 * n));
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    poly->GetPoint(i, p);
    out.points.push_back(p[0]);
    out.points.push_back(p[1]);
    out.points.push_back(p[2]);
  }
  vtkCellArray *polys = poly->GetPolys();
  vtkIdType npts;
  const vtkIdType *ids;
  for (polys->InitTraversal(); polys->GetNextCell(npts, ids);) {
    if (npts != 3) {
      throw std::runtime_error("VTK returned a polygon that is not a triangle");
    }
    for (vtkIdType k = 0; k < 3; ++k) out.tris.push_back(static_cast<uint32_t>(ids[k]));
  }
  return out;
}

void copy_arrays(vtkDataSetAttributes *attrs, uint8_t association, rust::Vec<VtkArray> &out) {
  for (int a = 0; a < attrs->GetNumberOfArrays(); ++a) {
    vtkDataArray *arr = attrs->GetArray(a);
    if (!arr) continue;  // string or other abstract arrays carry no numbers
    VtkArray va;
    va.name = arr->GetName() ? arr->GetName() : "";
    va.association = association;
    va.components = arr->GetNumberOfComponents();
    const vtkIdType tuples = arr->GetNumberOfTuples();
    va.values.reserve(static_cast<size_t>(tuples * va.components));
    for (vtkIdType t = 0; t < tuples; ++t) {
      for (int c = 0; c < va.components; ++c) va.values.push_back(arr->GetComponent(t, c));
    }
    out.push_back(std::move(va));
  }
}

// The data set's FieldData: numeric arrays as association 2, string arrays as
// association 3 with their first string's bytes as the values.
void copy_field_data(vtkFieldData *fd, rust::Vec<VtkArray> &out) {
  if (!fd) return;
  for (int a = 0; a < fd->GetNumberOfArrays(); ++a) {
    vtkAbstractArray *abs = fd->GetAbstractArray(a);
    if (!abs) continue;
    VtkArray va;
    va.name = abs->GetName() ? abs->GetName() : "";
    va.components = abs->GetNumberOfComponents();
    if (auto *arr = vtkDataArray::SafeDownCast(abs)) {
      va.association = 2;
      for (vtkIdType t = 0; t < arr->GetNumberOfTuples(); ++t) {
        for (int c = 0; c < va.components; ++c) va.values.push_back(arr->GetComponent(t, c));
      }
    } else if (auto *str = vtkStringArray::SafeDownCast(abs)) {
      va.association = 3;
      if (str->GetNumberOfValues() > 0) {
        for (unsigned char ch : str->GetValue(0)) va.values.push_back(static_cast<double>(ch));
      }
    } else {
      continue;
    }
    out.push_back(std::move(va));
  }
}

VtkData from_dataset(vtkDataSet *ds) {
  VtkData out;
  const vtkIdType n = ds->GetNumberOfPoints();
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    ds->GetPoint(i, p);
    for (double c : p) out.points.push_back(c);
  }
  out.offsets.push_back(0);
  for (vtkIdType c = 0; c < ds->GetNumberOfCells(); ++c) {
    vtkIdList *ids = vtkIdList::New();
    ds->GetCellPoints(c, ids);
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) out.connectivity.push_back(ids->GetId(k));
    out.offsets.push_back(static_cast<int64_t>(out.connectivity.size()));
    out.cell_types.push_back(static_cast<uint8_t>(ds->GetCellType(c)));
    ids->Delete();
  }
  copy_arrays(ds->GetPointData(), 0, out.arrays);
  copy_arrays(ds->GetCellData(), 1, out.arrays);
  copy_field_data(ds->GetFieldData(), out.arrays);
  return out;
}

bool ends_with(const std::string &s, const std::string &suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Runs a VTK reader on `path`, turning its errors into an exception.
template <class Reader>
vtkSmartPointer<Reader> run_reader(const std::string &path) {
  vtkNew<ErrorCatcher> catcher;
  auto reader = vtkSmartPointer<Reader>::New();
  watch(reader, catcher);
  reader->SetFileName(path.c_str());
  reader->Update();
  check(catcher, ("VTK could not read " + path).c_str());
  return reader;
}

template <class Reader>
VtkData read_with(const std::string &path) {
  auto reader = run_reader<Reader>(path);
  return from_dataset(vtkDataSet::SafeDownCast(reader->GetOutputDataObject(0)));
}

template <class Reader>
VtkData read_image_with(const std::string &path) {
  auto reader = run_reader<Reader>(path);
  vtkImageData *img = reader->GetOutput();
  int dims[3];
  img->GetDimensions(dims);
  VtkData out;
  out.image_dimensions.push_back(dims[0]);
  out.image_dimensions.push_back(dims[1]);
  out.image_dimensions.push_back(dims[2]);
  copy_arrays(img->GetPointData(), 0, out.arrays);
  return out;
}

}  // namespace

PolyArrays fill_holes(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
                      double max_hole_size) {
  auto poly = to_polydata(points, tris);
  vtkNew<ErrorCatcher> catcher;
  vtkNew<vtkFillHolesFilter> fill;
  watch(fill, catcher);
  fill->SetInputData(poly);
  fill->SetHoleSize(max_hole_size);
  vtkNew<vtkTriangleFilter> tri;
  watch(tri, catcher);
  tri->SetInputConnection(fill->GetOutputPort());
  tri->Update();
  check(catcher, "vtkFillHolesFilter failed");
  return from_polydata(tri->GetOutput());
}

PolyArrays clip_plane(rust::Slice<const double> points, rust::Slice<const uint32_t> tris,
                      rust::Slice<const double> origin, rust::Slice<const double> normal) {
  if (origin.size() != 3 || normal.size() != 3) {
    throw std::invalid_argument("plane origin and normal need 3 components each");
  }
  auto poly = to_polydata(points, tris);
  vtkNew<vtkPlane> plane;
  plane->SetOrigin(origin[0], origin[1], origin[2]);
  plane->SetNormal(normal[0], normal[1], normal[2]);
  vtkNew<ErrorCatcher> catcher;
  vtkNew<vtkClipPolyData> clip;
  watch(clip, catcher);
  clip->SetInputData(poly);
  clip->SetClipFunction(plane);
  // Keep the side the normal points to.
  clip->SetValue(0.0);
  vtkNew<vtkTriangleFilter> tri;
  tri->SetInputConnection(clip->GetOutputPort());
  tri->Update();
  check(catcher, "vtkClipPolyData failed");
  return from_polydata(tri->GetOutput());
}

VtkData read_file(rust::Str path_str) {
  const std::string path(path_str);
  if (ends_with(path, ".vtp")) return read_with<vtkXMLPolyDataReader>(path);
  if (ends_with(path, ".vtu")) return read_with<vtkXMLUnstructuredGridReader>(path);
  if (ends_with(path, ".obj")) return read_with<vtkOBJReader>(path);
  if (ends_with(path, ".ply")) return read_with<vtkPLYReader>(path);
  if (ends_with(path, ".stl")) return read_with<vtkSTLReader>(path);
  if (ends_with(path, ".png")) return read_image_with<vtkPNGReader>(path);
  if (ends_with(path, ".jpg") || ends_with(path, ".jpeg")) return read_image_with<vtkJPEGReader>(path);
  if (ends_with(path, ".bmp")) return read_image_with<vtkBMPReader>(path);
  throw std::invalid_argument("no VTK reader for " + path);
}

struct Distance::Impl {
  vtkSmartPointer<vtkPolyData> surface;
  vtkNew<vtkImplicitPolyDataDistance> distance;
};
Distance::Distance() : impl(std::make_unique<Impl>()) {}
Distance::~Distance() = default;

std::unique_ptr<Distance> new_distance(rust::Slice<const double> points,
                                       rust::Slice<const uint32_t> tris) {
  auto d = std::make_unique<Distance>();
  d->impl->surface = to_polydata(points, tris);
  vtkNew<ErrorCatcher> catcher;
  watch(d->impl->distance, catcher);
  d->impl->distance->SetInput(d->impl->surface);
  check(catcher, "vtkImplicitPolyDataDistance rejected the surface");
  return d;
}

void evaluate_distance(Distance &d, rust::Slice<const double> xyz, rust::Slice<double> out) {
  if (xyz.size() != 3 * out.size()) {
    throw std::invalid_argument("distance queries: need 3 coordinates per output value");
  }
  for (size_t i = 0; i < out.size(); ++i) {
    double p[3] = {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
    out[i] = d.impl->distance->EvaluateFunction(p);
  }
}

}  // namespace vtk
}  // namespace eitmesh
