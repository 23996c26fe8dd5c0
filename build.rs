//! Compiles the C++ half of the bridges against Debian's VTK 9.1 (no pkg-config file ships).

use std::path::Path;

const VTK_INCLUDE: &str = "/usr/include/vtk-9.1";
const VTK_LIBS: &[&str] = &[
    "vtkFiltersModeling-9.1",
    "vtkFiltersSources-9.1",
    "vtkFiltersGeneral-9.1",
    "vtkFiltersCore-9.1",
    "vtkIOXML-9.1",
    "vtkIOGeometry-9.1",
    "vtkIOPLY-9.1",
    "vtkIOImage-9.1",
    "vtkCommonExecutionModel-9.1",
    "vtkCommonDataModel-9.1",
    "vtkCommonCore-9.1",
];

fn main() {
    if !Path::new(VTK_INCLUDE).join("vtkPolyData.h").exists() {
        eprintln!("eitmesh: VTK 9.1 headers not found in {VTK_INCLUDE}: install them with `apt-get install libvtk9-dev` (or run `bash .ci/install`)");
        std::process::exit(1);
    }
    cxx_build::bridge("src/bridge/vtk.rs")
        .file("cpp/vtk_bridge.cc")
        .include(VTK_INCLUDE)
        .std("c++17")
        .flag_if_supported("-Wno-deprecated-declarations")
        .compile("eitmesh_vtk");
    for lib in VTK_LIBS {
        println!("cargo:rustc-link-lib={lib}");
    }
    println!("cargo:rerun-if-changed=cpp/vtk_bridge.cc");
    println!("cargo:rerun-if-changed=cpp/vtk_bridge.h");
    println!("cargo:rerun-if-changed=src/bridge/vtk.rs");
}
