//! `eitmesh bench corpus`: `run` with no options over a seeded sweep of the varied phantom
//! family, each result checked against the member's truth.json: did it succeed, were the
//! markers the scan shows whole all found with the right IDs, how far off, how good the mesh.

use std::path::Path;
use std::time::Instant;

use crate::bench::median;
use crate::phantom::family::{member, volume_ml, Variation};
use crate::phantom::{self, Truth};
use crate::pipeline::{run, RunJob, RunSummary};

/// One scan of the sweep.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub seed: u64,
    pub variation: Variation,
    pub triangles: usize,
    /// `run`'s error, if it failed.
    pub error: Option<String>,
    /// Markers drawn, and those the scan shows whole.
    pub markers: usize,
    pub whole: usize,
    /// Whole markers identified at their place; identified with a wrong ID or place; whole
    /// markers missed, and of those the ones not even listed in `rejected`.
    pub found: usize,
    pub wrong: usize,
    pub missed: usize,
    pub missed_silently: usize,
    pub rejected: usize,
    /// Of the rejected, those the base plane cut away.
    pub cut_by_plane: usize,
    /// Largest centre error (mm) and radius error (%) of the markers found.
    pub centre_error: f64,
    pub radius_error: f64,
    pub radius_ratio_mean: Option<f64>,
    pub dihedral_min: Option<f64>,
    /// Largest electrode area error, %.
    pub area_error: Option<f64>,
    pub seconds: f64,
}

impl Row {
    /// `run` succeeded, every whole marker was found and none was wrong.
    pub fn markers_right(&self) -> bool {
        self.error.is_none() && self.missed == 0 && self.wrong == 0
    }

    /// The mesh meets the goals: mean radius ratio ≥ 0.90, no dihedral under 18°, electrode
    /// areas within 1 %.
    pub fn mesh_good(&self) -> bool {
        self.radius_ratio_mean.is_some_and(|q| q >= 0.90)
            && self.dihedral_min.is_some_and(|d| d >= 18.0)
            && self.area_error.is_some_and(|a| a <= crate::volume::mesher::AREA_ERROR_GOAL)
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Compares what `run` found with the truth.
fn score(row: &mut Row, truth: &Truth, s: &RunSummary) {
    let found = &s.electrodes.electrodes;
    for e in found {
        match truth.electrodes.iter().find(|t| t.id == e.id) {
            Some(t) if distance(t.centre, e.centre) < t.radius => {
                row.found += usize::from(t.whole);
                row.centre_error = row.centre_error.max(distance(t.centre, e.centre));
                row.radius_error = row.radius_error.max(100.0 * (e.radius / t.radius - 1.0).abs());
            }
            _ => row.wrong += 1,
        }
    }
    for t in truth.electrodes.iter().filter(|t| t.whole) {
        let here = |c: [f64; 3]| distance(c, t.centre) < 2.0 * t.radius;
        if !found.iter().any(|e| e.id == t.id && here(e.centre)) {
            row.missed += 1;
            if !s.electrodes.rejected.iter().any(|r| here(r.centre)) {
                row.missed_silently += 1;
            }
        }
    }
    row.rejected = s.electrodes.rejected.len();
    row.cut_by_plane = s.electrodes.rejected.iter().filter(|r| r.reason.contains("base plane")).count();
    row.radius_ratio_mean = Some(s.mesh.quality.radius_ratio_mean);
    row.dihedral_min = Some(s.mesh.quality.dihedral_min);
    row.area_error = s.mesh.electrodes.iter().map(|a| a.error_percent.abs()).reduce(f64::max);
}

/// Makes member `seed` of the family in `dir` and runs `run` on it with no options.
pub fn one(seed: u64, dir: &Path) -> Result<Row, String> {
    let m = member(seed);
    let ph = phantom::generate(&m.params).map_err(|e| format!("phantom {seed}: {e}"))?;
    let files = phantom::write_at(&ph, dir, m.texture_format, m.ply, m.jpeg_quality).map_err(|e| e.to_string())?;
    let truth = ph.truth;
    let whole = truth.electrodes.iter().filter(|t| t.whole).count();
    let mut row = Row {
        seed,
        variation: truth.variation.clone().expect("a family member"),
        triangles: ph.scan.f.len(),
        error: None,
        markers: truth.electrodes.len(),
        whole,
        found: 0,
        wrong: 0,
        missed: 0,
        missed_silently: 0,
        rejected: 0,
        cut_by_plane: 0,
        centre_error: 0.0,
        radius_error: 0.0,
        radius_ratio_mean: None,
        dihedral_min: None,
        area_error: None,
        seconds: 0.0,
    };
    drop(ph.scan);
    let start = Instant::now();
    let result = run(&RunJob::new(&files[0], dir.join("out")));
    row.seconds = start.elapsed().as_secs_f64();
    match result {
        Ok(s) => score(&mut row, &truth, &s),
        Err(e) => {
            row.error = Some(e.to_string());
            row.missed = whole;
            row.missed_silently = whole;
        }
    }
    Ok(row)
}

/// The sweep: members `seed`, `seed + 1`, ... `seed + n - 1`, each in a directory of its own
/// under `work` (removed after unless `keep`).
pub fn sweep(n: usize, seed: u64, work: &Path, keep: bool, progress: &dyn Fn(usize, &Row)) -> Result<Vec<Row>, String> {
    let mut rows = Vec::with_capacity(n);
    for i in 0..n as u64 {
        let dir = work.join(format!("scan-{}", seed + i));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let row = one(seed + i, &dir)?;
        if !keep {
            std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        progress(i as usize + 1, &row);
        rows.push(row);
    }
    Ok(rows)
}

/// The factors the table splits the sweep by: a name and each row's bin.
type Factor = (&'static str, fn(&Variation) -> String);

const FACTORS: [Factor; 12] = [
    ("scan", |v| v.scan.split(' ').next().unwrap_or("").to_string()),
    ("triangle size", |v| bin(v.resolution, &[0.5, 1.0], "mm")),
    ("marker diameter", |v| bin(v.diameter, &[10.0, 15.0], "mm")),
    ("skin type", |v| ["I", "II", "III", "IV", "V", "VI"][(v.skin_type.clamp(1, 6) - 1) as usize].to_string()),
    ("volume", |v| bin(volume_ml(v.base_diameter, v.projection), &[400.0, 800.0], "ml")),
    ("ptosis", |v| bin(v.ptosis, &[0.2, 0.4], "")),
    ("noise", |v| bin(v.noise, &[0.05, 0.1], "mm")),
    ("edge clearance", |v| bin(v.edge_clearance, &[6.0], "mm")),
    ("largest hole", |v| bin(v.hole_max, &[6.0, 10.0], "mm")),
    ("holes on markers", |v| (v.holes_on_markers > 0).to_string()),
    ("scanner faults", |v| (v.flipped + v.duplicates + v.specks > 0).to_string()),
    ("highlight", |v| (v.specular > 0.0).to_string()),
];

fn bin(x: f64, edges: &[f64], unit: &str) -> String {
    match edges.iter().position(|&e| x < e) {
        Some(0) => format!("< {}{unit}", edges[0]),
        Some(i) => format!("{}-{}{unit}", edges[i - 1], edges[i]),
        None => format!("≥ {}{unit}", edges[edges.len() - 1]),
    }
}

/// The sweep as Markdown: the totals, then success and right markers per factor, then
/// every failure with its message.
pub fn table(rows: &[Row]) -> String {
    let n = rows.len();
    let ok: Vec<&Row> = rows.iter().filter(|r| r.error.is_none()).collect();
    let share = |k: usize, of: usize| if of == 0 { "-".to_string() } else { format!("{:.1} %", 100.0 * k as f64 / of as f64) };
    let sum = |f: fn(&Row) -> usize| rows.iter().map(f).sum::<usize>();
    let mut s = String::new();
    s.push_str("| scans | run succeeded | markers all right | mesh goals met | whole markers found | wrong IDs | missed silently | rejected (by the plane) | centre error max mm | radius error max % | median s |\n");
    s.push_str("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    s.push_str(&format!(
        "| {n} | {} | {} | {} | {} / {} | {} | {} | {} ({}) | {:.2} | {:.1} | {:.1} |\n\n",
        share(ok.len(), n),
        share(rows.iter().filter(|r| r.markers_right()).count(), n),
        share(ok.iter().filter(|r| r.mesh_good()).count(), ok.len()),
        sum(|r| r.found),
        sum(|r| r.whole),
        sum(|r| r.wrong),
        sum(|r| r.missed_silently),
        sum(|r| r.rejected),
        sum(|r| r.cut_by_plane),
        ok.iter().map(|r| r.centre_error).fold(0.0, f64::max),
        ok.iter().map(|r| r.radius_error).fold(0.0, f64::max),
        median(rows.iter().map(|r| r.seconds).collect()),
    ));
    if !ok.is_empty() {
        let q = |f: fn(&Row) -> Option<f64>| {
            let mut x: Vec<f64> = ok.iter().filter_map(|r| f(r)).collect();
            x.sort_by(f64::total_cmp);
            if x.is_empty() {
                "-".to_string()
            } else {
                format!("{:.3} / {:.3} / {:.3}", x[0], x[x.len() / 2], x[x.len() - 1])
            }
        };
        s.push_str("| of the successful runs (least / median / most) | |\n|---|---|\n");
        s.push_str(&format!("| mean radius ratio | {} |\n", q(|r| r.radius_ratio_mean)));
        s.push_str(&format!("| least dihedral ° | {} |\n", q(|r| r.dihedral_min)));
        s.push_str(&format!("| largest electrode area error % | {} |\n\n", q(|r| r.area_error)));
    }
    s.push_str("| factor | bin | scans | run succeeded | markers all right |\n|---|---|---:|---:|---:|\n");
    for (name, of) in FACTORS {
        let mut bins: Vec<String> = rows.iter().map(|r| of(&r.variation)).collect();
        bins.sort();
        bins.dedup();
        for b in bins {
            let in_bin: Vec<&Row> = rows.iter().filter(|r| of(&r.variation) == b).collect();
            let k = in_bin.len();
            s.push_str(&format!(
                "| {name} | {b} | {k} | {} | {} |\n",
                share(in_bin.iter().filter(|r| r.error.is_none()).count(), k),
                share(in_bin.iter().filter(|r| r.markers_right()).count(), k)
            ));
        }
    }
    let failed: Vec<&Row> = rows.iter().filter(|r| !r.markers_right()).collect();
    if !failed.is_empty() {
        s.push_str("\n| seed | what went wrong |\n|---:|---|\n");
        for r in failed {
            let what = match &r.error {
                Some(e) => e.replace('|', "\\|").replace('\n', " "),
                None => format!(
                    "{} of {} whole markers found, {} wrong, {} cut away by the base plane, {} missed without a word",
                    r.found, r.whole, r.wrong, r.cut_by_plane, r.missed_silently
                ),
            };
            s.push_str(&format!("| {} | {what} |\n", r.seed));
        }
    }
    s
}
