//! Bridges to C++ libraries: VTK always; TetGen and CGAL behind the `reference` feature.

pub mod vtk;
