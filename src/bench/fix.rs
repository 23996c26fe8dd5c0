//! `eitmesh bench fix`: the phantom scan at several resolutions (1 mm: about 80k triangles;
//! 0.3 mm: about 900k) fixed and remeshed to h, seconds per stage (median of repeats), or
//! the error where fixing fails.

use std::time::Instant;

use crate::bench::median;
use crate::surface::fix::{fix, FixParams};

#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub resolution: f64,
    pub triangles_in: usize,
    pub triangles_out: usize,
    /// Median seconds of the whole fix, and of each stage (from `fix.json`'s `seconds`).
    pub seconds: f64,
    pub stages: Vec<(String, f64)>,
    pub error: Option<String>,
}

/// Fixes the seed-1 phantom at each resolution, `repeats` times, at edge length `h`.
pub fn run(resolutions: &[f64], h: f64, repeats: usize) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for &resolution in resolutions {
        let ph = crate::phantom::generate(&crate::phantom::Params { resolution, ..Default::default() }).map_err(|e| e.to_string())?;
        let params = FixParams { h: Some(h), ..Default::default() };
        let mut totals = Vec::new();
        let mut stages: Vec<Vec<(String, f64)>> = Vec::new();
        let mut out = 0;
        let mut error = None;
        for _ in 0..repeats.max(1) {
            let start = Instant::now();
            match fix(&ph.scan, &params, None) {
                Ok((s, r)) => {
                    totals.push(start.elapsed().as_secs_f64());
                    stages.push(r.seconds);
                    out = s.f.len();
                }
                Err(e) => {
                    totals.push(start.elapsed().as_secs_f64());
                    error = Some(e.to_string());
                    break;
                }
            }
        }
        let names: Vec<String> = stages.first().map(|s| s.iter().map(|x| x.0.clone()).collect()).unwrap_or_default();
        let stages = names.iter().enumerate().map(|(k, n)| (n.clone(), median(stages.iter().map(|s| s[k].1).collect()))).collect();
        rows.push(Row { resolution, triangles_in: ph.scan.f.len(), triangles_out: out, seconds: median(totals), stages, error });
    }
    Ok(rows)
}

/// The rows as a Markdown table.
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from("| resolution mm | triangles in | triangles out | s | per stage (s) |\n|---:|---:|---:|---:|---|\n");
    for r in rows {
        let stages = match &r.error {
            Some(e) => format!("failed: {e}"),
            None => r.stages.iter().map(|(n, t)| format!("{n} {t:.2}")).collect::<Vec<_>>().join(", "),
        };
        s.push_str(&format!("| {} | {} | {} | {:.2} | {stages} |\n", r.resolution, r.triangles_in, r.triangles_out, r.seconds));
    }
    s
}
