#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let h: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(5.0);
    let s = common::icosphere(50.0, 5);
    let t0 = std::time::Instant::now();
    match eitmesh::volume::mesher::mesh_volume(&s, &[], &eitmesh::volume::mesher::MeshParams::new(h, 1.0), &|_, _| {}) {
        Ok(vm) => println!("ok {:.1}s {:?} {:?}", t0.elapsed().as_secs_f64(), vm.report.quality, vm.report.validation),
        Err(e) => println!("err {:.1}s {e}", t0.elapsed().as_secs_f64()),
    }
}
