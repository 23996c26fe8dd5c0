//! `eitmesh bench report`: report.html opened in headless Chromium (WebGL in software, as
//! on a machine without a GPU), repeated: its size, the time from navigation to the first
//! frame drawn (the page's own `data-render-ms`), and the whole browser's run.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::bench::median;

/// One page's measures.
pub struct Row {
    pub page: PathBuf,
    pub bytes: u64,
    pub nodes_tets: String,
    /// Median over the repeats, ms.
    pub render_ms: f64,
    /// Median of the whole Chromium run (start, load, draw, quit), s.
    pub browser_s: f64,
}

/// The body tag's attribute `name` in `dom`.
fn attribute<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let start = dom.find("<body")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!("{name}=\"");
    let at = tag.find(&key)? + key.len();
    Some(&tag[at..at + tag[at..].find('"')?])
}

/// Opens `page` `repeats` times in `chromium`.
pub fn run(chromium: &Path, pages: &[PathBuf], repeats: usize) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for page in pages {
        let url = format!("file://{}", page.canonicalize().map_err(|e| format!("{}: {e}", page.display()))?.display());
        let (mut render, mut browser, mut status) = (Vec::new(), Vec::new(), String::new());
        for _ in 0..repeats.max(1) {
            let profile = std::env::temp_dir().join(format!("eitmesh-bench-chromium-{}", std::process::id()));
            let clock = Instant::now();
            let out = std::process::Command::new(chromium)
                .args([
                    "--headless=new",
                    "--no-sandbox",
                    "--enable-unsafe-swiftshader",
                    "--use-angle=swiftshader",
                    "--disable-background-networking",
                    "--disable-component-update",
                    "--disable-sync",
                    "--no-first-run",
                    "--virtual-time-budget=30000",
                    "--dump-dom",
                ])
                .arg(format!("--user-data-dir={}", profile.display()))
                .arg(&url)
                .output()
                .map_err(|e| format!("{}: cannot start: {e} (Debian's package chromium)", chromium.display()))?;
            browser.push(clock.elapsed().as_secs_f64());
            let _ = std::fs::remove_dir_all(&profile);
            let dom = String::from_utf8_lossy(&out.stdout);
            if attribute(&dom, "data-rendered") != Some("1") {
                return Err(format!("{}: the 3D view was not drawn (errors: {})", page.display(), attribute(&dom, "data-errors").unwrap_or("none reported")));
            }
            render.push(attribute(&dom, "data-render-ms").and_then(|x| x.parse().ok()).unwrap_or(f64::NAN));
            status = dom.split("<div id=\"status\">").nth(1).and_then(|s| s.split('<').next()).unwrap_or("").to_string();
        }
        let bytes = std::fs::metadata(page).map_err(|e| format!("{}: {e}", page.display()))?.len();
        rows.push(Row { page: page.clone(), bytes, nodes_tets: status, render_ms: median(render), browser_s: median(browser) });
    }
    Ok(rows)
}

/// The rows as a table.
pub fn table(rows: &[Row], repeats: usize) -> String {
    let mut s = format!("report.html in headless Chromium (SwiftShader WebGL), medians of {repeats}\n");
    s += &format!("{:<40} {:>9} {:>14} {:>14}  {}\n", "page", "MB", "first frame ms", "browser run s", "mesh");
    for r in rows {
        s += &format!("{:<40} {:>9.2} {:>14.0} {:>14.2}  {}\n", r.page.display(), r.bytes as f64 / 1e6, r.render_ms, r.browser_s, r.nodes_tets);
    }
    s
}
