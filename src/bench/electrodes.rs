//! `eitmesh bench electrodes`: detection time on a textured phantom (4k texture) and on a
//! per-vertex-colour phantom of about a million vertices, median of repeats.

use std::time::Instant;

use crate::electrodes::detect::{detect, Options};
use crate::mesh::SurfaceMesh;
use crate::phantom::{self, sample, Params};

#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub case: String,
    pub vertices: usize,
    pub texture: Option<u32>,
    pub found: usize,
    pub expected: usize,
    pub seconds: f64,
}

fn time(scan: &SurfaceMesh, repeats: usize) -> (f64, usize) {
    let mut t = Vec::new();
    let mut found = 0;
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        let det = detect(scan, &Options::default()).expect("the phantom has colour");
        t.push(start.elapsed().as_secs_f64());
        found = det.electrodes.len();
    }
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], found)
}

pub fn run(texture_size: u32, vertex_resolution: f64, repeats: usize) -> Vec<Row> {
    let mut rows = Vec::new();
    let ph = phantom::generate(&Params { electrodes: 64, texture_size, ..Params::default() }).expect("phantom");
    let (seconds, found) = time(&ph.scan, repeats);
    rows.push(Row { case: "textured OBJ".into(), vertices: ph.scan.v.len(), texture: Some(texture_size), found, expected: 64, seconds });

    let ph = phantom::generate(&Params { electrodes: 64, resolution: vertex_resolution, texture_size: 4096, ..Params::default() }).expect("phantom");
    let mut scan = ph.scan.clone();
    let img = &ph.scan.texture.as_ref().expect("texture").image;
    let mut colour = vec![[0u8; 3]; scan.v.len()];
    for (t, tri) in scan.f.iter().enumerate() {
        for k in 0..3 {
            colour[tri[k] as usize] = sample(img, scan.uv.as_ref().expect("uv")[t][k]);
        }
    }
    scan.colour = Some(colour);
    scan.uv = None;
    scan.texture = None;
    let (seconds, found) = time(&scan, repeats);
    rows.push(Row { case: "vertex-colour PLY".into(), vertices: scan.v.len(), texture: None, found, expected: 64, seconds });
    rows
}
