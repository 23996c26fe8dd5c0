#[path = "../tests/common/mod.rs"]
mod common;
use eitmesh::volume::{level_set::LevelSet, sizing::Sizing, spring::*, quality::quality};
fn main() {
    let h: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(5.0);
    let iters: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(200);
    let s = common::icosphere(50.0, 5);
    let ls = LevelSet::new(&s.v, &s.f).unwrap();
    let t0 = std::time::Instant::now();
    let r = spring_mesh(&ls, ([-51.0; 3], [51.0; 3]), &Sizing::new(h, 1.0, vec![]), &[], &SpringParams { max_iterations: iters, ..Default::default() }, &|_| {}).unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let (_, _, q0) = quality(&r.first.0, &r.first.1);
    let (_, _, q) = quality(&r.p, &r.t);
    let vol: f64 = r.t.iter().map(|t| { let [a,b,c,d] = t.map(|i| r.p[i as usize]); eitmesh::volume::quality::volume(a,b,c,d) }).sum();
    let sv = eitmesh::surface::orient::signed_volume(&s.v, &s.f);
    println!("nodes {} tets {} iters {} retri {} queries {} {:.2}s", r.p.len(), r.t.len(), r.iterations, r.retriangulations, r.distance_queries, secs);
    println!("first: mean {:.3} min {:.3} dmin {:.1}", q0.radius_ratio_mean, q0.radius_ratio_min, q0.dihedral_min);
    println!("final: mean {:.3} min {:.3} dmin {:.1} dmax {:.1} <10: {} <18: {} vol err {:.3}%", q.radius_ratio_mean, q.radius_ratio_min, q.dihedral_min, q.dihedral_max, q.tets_with_dihedral_under_10, q.tets_with_dihedral_under_18, 100.0*(vol-sv)/sv);
    println!("hist {:?}", q.radius_ratio_histogram);
    let (_, dmin, _) = quality(&r.p, &r.t);
    let d: Vec<f64> = r.p.iter().map(|&x| ls.distance(x)).collect();
    let mut by = [0usize; 5];
    for (t, &m) in r.t.iter().zip(&dmin) { if m < 18.0 { let nb = t.iter().filter(|&&i| d[i as usize] > -0.05 * h).count(); by[nb] += 1; } }
    println!("slivers by number of boundary vertices: {:?}", by);
    let mut p = r.p.clone(); let mut t = r.t.clone();
    let t1 = std::time::Instant::now();
    let geps = 0.0 * h;
    let rep = eitmesh::volume::slivers::remove_slivers(&ls, &Sizing::new(h, 1.0, vec![]), &mut p, &mut t, r.fixed, &r.on_surface, 18.0, 10, 1, &|pp| eitmesh::volume::spring::inside_tets(&ls, pp, &vec![0.0; pp.len()], geps).unwrap());
    let (_, _, q) = quality(&p, &t);
    let vol: f64 = t.iter().map(|x| { let [a,b,c,d] = x.map(|i| p[i as usize]); eitmesh::volume::quality::volume(a,b,c,d) }).sum();
    println!("slivers {:?} in {:.2}s: mean {:.3} min {:.3} dmin {:.1} vol err {:.3}%", rep, t1.elapsed().as_secs_f64(), q.radius_ratio_mean, q.radius_ratio_min, q.dihedral_min, 100.0*(vol-sv)/sv);
}
#[allow(dead_code)]
fn x() {}
