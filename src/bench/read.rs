//! `eitmesh bench read`: reading scans (the readers alone, no analysis), medians of
//! repeats, beside trimesh's `load(..., process=False)` in the same run when a Python with
//! trimesh is given.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::bench::median;

/// One file's medians (s).
pub struct Row {
    pub file: PathBuf,
    pub triangles: usize,
    pub ours: f64,
    pub trimesh: Option<f64>,
}

/// Reads each of `files` `repeats` times, alternating with trimesh under `python`.
pub fn run(files: &[PathBuf], repeats: usize, python: Option<&Path>) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for file in files {
        let (mut ours, mut theirs, mut triangles) = (Vec::new(), Vec::new(), 0);
        for _ in 0..repeats.max(1) {
            let clock = Instant::now();
            let mesh = crate::io::read_surface(file, None).map_err(|e| e.to_string())?;
            ours.push(clock.elapsed().as_secs_f64());
            triangles = mesh.f.len();
            drop(mesh);
            if let Some(py) = python {
                let script = "import sys, time, trimesh\nt = time.perf_counter()\nm = trimesh.load(sys.argv[1], process=False)\nprint(time.perf_counter() - t)";
                let out = std::process::Command::new(py).args(["-c", script]).arg(file).output().map_err(|e| format!("{}: {e}", py.display()))?;
                let s = String::from_utf8_lossy(&out.stdout);
                theirs.push(s.trim().parse::<f64>().map_err(|_| format!("trimesh under {}: {}", py.display(), String::from_utf8_lossy(&out.stderr)))?);
            }
        }
        rows.push(Row { file: file.clone(), triangles, ours: median(ours), trimesh: (!theirs.is_empty()).then(|| median(theirs)) });
    }
    Ok(rows)
}

/// The rows as a table.
pub fn table(rows: &[Row], repeats: usize) -> String {
    let mut s = format!("reading scans, medians of {repeats} (trimesh: load with process=False, timed in Python)\n");
    s += &format!("{:<44} {:>10} {:>10} {:>10} {:>8}\n", "file", "triangles", "ours s", "trimesh s", "ratio");
    for r in rows {
        let (t, ratio) = match r.trimesh {
            Some(t) => (format!("{t:.3}"), format!("{:.2}", r.ours / t)),
            None => ("-".into(), "-".into()),
        };
        s += &format!("{:<44} {:>10} {:>10.3} {:>10} {:>8}\n", r.file.display(), r.triangles, r.ours, t, ratio);
    }
    s
}
