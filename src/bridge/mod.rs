//! Bridges to C++ libraries: VTK always; TetGen and CGAL behind the `reference` feature
//! (they are AGPL-3 and GPL-3; the default build stays MIT OR Apache-2.0).

pub mod vtk;

#[cfg(feature = "reference")]
pub mod cgal;
#[cfg(feature = "reference")]
pub mod tetgen;
