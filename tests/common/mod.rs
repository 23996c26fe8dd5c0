//! Shared helpers for the integration tests: paths to the shipped data, analytic shapes.
#![allow(dead_code)]

use std::path::PathBuf;

use eitmesh::mesh::SurfaceMesh;

pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data").join(name)
}

/// An icosphere of radius `r` (outward triangles), `levels` subdivisions of the icosahedron.
pub fn icosphere(r: f64, levels: u32) -> SurfaceMesh {
    eitmesh::geometry::icosphere::icosphere(r, levels)
}

/// The `eitmesh` binary the tests run.
pub const BIN: &str = env!("CARGO_BIN_EXE_eitmesh");

/// Runs the `eitmesh` binary with `args` and waits for it.
pub fn eitmesh<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> std::process::Output {
    std::process::Command::new(BIN).args(args).output().expect("the eitmesh binary runs")
}

/// The Python with pyEIT the tests run: `$EITMESH_PYTHON`, else the virtual environment
/// `.ci/install` makes (`target/venv`).
pub fn python() -> PathBuf {
    std::env::var_os("EITMESH_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/venv/bin/python"))
}
pub mod quality;

/// Runs `f` on a thread of its own and gives its result, or fails the test after `seconds`:
/// a regression that would hang fails instead of stopping the suite. The limit is many
/// times the call's usual time, so a slow machine does not trip it.
pub fn within<T: Send + 'static>(seconds: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    });
    match rx.recv_timeout(std::time::Duration::from_secs(seconds)) {
        Ok(Ok(v)) => v,
        Ok(Err(panic)) => std::panic::resume_unwind(panic),
        Err(_) => panic!("not finished within {seconds} s: a guard against running on has regressed"),
    }
}
pub mod surface;
