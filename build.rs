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
    if std::env::var_os("CARGO_FEATURE_REFERENCE").is_some() {
        reference();
    }
    println!("cargo:rerun-if-changed=cpp/vtk_bridge.cc");
    println!("cargo:rerun-if-changed=cpp/vtk_bridge.h");
    println!("cargo:rerun-if-changed=src/bridge/vtk.rs");
}

/// TetGen and CGAL, only with `--features reference` (AGPL-3 / GPL-3).
fn reference() {
    for (header, package) in [
        ("/usr/include/tetgen.h", "libtet1.5-dev"),
        ("/usr/include/CGAL/version.h", "libcgal-dev"),
        ("/usr/include/gmpxx.h", "libgmp-dev"),
        ("/usr/include/mpfr.h", "libmpfr-dev"),
    ] {
        if !Path::new(header).exists() {
            eprintln!("eitmesh: {header} not found (feature `reference`): install it with `apt-get install {package}` (or run `bash .ci/install`)");
            std::process::exit(1);
        }
    }
    cxx_build::bridge("src/bridge/tetgen.rs")
        .file("cpp/tetgen_bridge.cc")
        .std("c++17")
        .define("NDEBUG", None)
        .flag_if_supported("-Wno-unused-parameter")
        .compile("eitmesh_tetgen");
    cxx_build::bridges(["src/bridge/cgal.rs"])
        .file("cpp/cgal_delaunay.cc")
        .file("cpp/cgal_mesh3.cc")
        .std("c++17")
        // Release builds of the peers, as their users would run them.
        .define("NDEBUG", None)
        .flag_if_supported("-Wno-deprecated-declarations")
        .compile("eitmesh_cgal");
    for lib in ["tet", "mpfr", "gmp"] {
        println!("cargo:rustc-link-lib={lib}");
    }
    for f in [
        "cpp/tetgen_bridge.cc",
        "cpp/tetgen_bridge.h",
        "cpp/cgal_delaunay.cc",
        "cpp/cgal_mesh3.cc",
        "cpp/cgal_bridge.h",
        "src/bridge/tetgen.rs",
        "src/bridge/cgal.rs",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
}
