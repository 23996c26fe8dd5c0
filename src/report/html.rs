//! `report.html`: the whole result on one self-contained page (no network: the mesh, the
//! figures, the viewer's code and its styles are all inline). A 3D view of the boundary
//! (electrodes coloured and labelled, the deviation map as a toggle, a clipping plane showing
//! the tets it crosses coloured by radius ratio), the electrode tables, the figures, the
//! fix's steps, the forward check and the stages' times.

use std::fmt::Write as _;
use std::io::Write as _;

use base64::Engine as _;

use crate::mesh::{ElectrodeSet, TetMesh};

/// What the page shows, gathered by the pipeline.
pub struct Page<'a> {
    /// The mesh (mm), its boundary faces tagged with electrode IDs.
    pub mesh: &'a TetMesh,
    /// Per tet.
    pub radius_ratio: &'a [f64],
    /// Per node of `mesh` (NaN where not measured), with the summary; none without a scan.
    pub deviation: Option<(Vec<f64>, serde_json::Value)>,
    pub electrodes: &'a ElectrodeSet,
    /// report.json as written (quality, electrodes' areas, forward check, deviation).
    pub report: &'a serde_json::Value,
    /// fix.json, when the mesh was made from a scan in this run.
    pub fix: Option<serde_json::Value>,
    /// PNG or JPEG files to show, with their captions.
    pub figures: Vec<(String, Vec<u8>)>,
    /// The command line.
    pub command: String,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Bytes of little-endian values, appended to `blob`; returns (offset, count).
fn push<T: Copy>(blob: &mut Vec<u8>, values: &[T], bytes: impl Fn(T) -> Vec<u8>) -> (usize, usize) {
    // Each array starts on a multiple of 4 bytes, as typed arrays over one buffer need.
    while blob.len() % 4 != 0 {
        blob.push(0);
    }
    let at = blob.len();
    for &v in values {
        blob.extend(bytes(v));
    }
    (at, values.len())
}

/// The mesh arrays, deflated and in base64, and the header saying where each one is.
fn mesh_data(page: &Page) -> (String, serde_json::Value) {
    let m = page.mesh;
    let mut blob = Vec::new();
    let nodes: Vec<f32> = m.p.iter().flat_map(|p| p.map(|x| x as f32)).collect();
    let faces: Vec<u32> = m.faces.iter().flatten().copied().collect();
    let tags: Vec<u8> = m.face_tag.iter().map(|&t| t.clamp(0, 255) as u8).collect();
    let tets: Vec<u32> = m.t.iter().flatten().copied().collect();
    let rr: Vec<u8> = page.radius_ratio.iter().map(|&r| (r.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
    let mut arrays = serde_json::Map::new();
    let mut put = |name: &str, kind: &str, (at, n): (usize, usize)| {
        arrays.insert(name.into(), serde_json::json!({ "type": kind, "offset": at, "length": n }));
    };
    put("nodes", "f32", push(&mut blob, &nodes, |x| x.to_le_bytes().to_vec()));
    put("faces", "u32", push(&mut blob, &faces, |x| x.to_le_bytes().to_vec()));
    put("tags", "u8", push(&mut blob, &tags, |x| vec![x]));
    put("tets", "u32", push(&mut blob, &tets, |x| x.to_le_bytes().to_vec()));
    put("radius_ratio", "u8", push(&mut blob, &rr, |x| vec![x]));
    if let Some((d, _)) = &page.deviation {
        let d: Vec<f32> = d.iter().map(|&x| x as f32).collect();
        put("deviation", "f32", push(&mut blob, &d, |x| x.to_le_bytes().to_vec()));
    }
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(&blob).expect("deflating into memory does not fail");
    let packed = z.finish().expect("deflating into memory does not fail");
    let electrodes: Vec<serde_json::Value> =
        page.electrodes.electrodes.iter().map(|e| serde_json::json!({ "id": e.id, "centre": e.centre, "normal": e.normal, "radius": e.radius })).collect();
    let header = serde_json::json!({
        "bytes": blob.len(),
        "arrays": arrays,
        "electrodes": electrodes,
        "deviation": page.deviation.as_ref().map(|(_, s)| s.clone()),
    });
    (base64::engine::general_purpose::STANDARD.encode(packed), header)
}

fn number(v: &serde_json::Value, digits: usize) -> String {
    match v.as_f64() {
        Some(x) if v.is_f64() => format!("{x:.digits$}"),
        Some(_) => v.to_string(),
        None => match v {
            serde_json::Value::String(s) => escape(s),
            serde_json::Value::Null => "–".into(),
            other => escape(&other.to_string()),
        },
    }
}

/// A two-column table of the scalar fields of `v` (nested objects flattened as a.b).
fn key_values(out: &mut String, v: &serde_json::Value, prefix: &str) {
    if let Some(map) = v.as_object() {
        for (k, x) in map {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match x {
                serde_json::Value::Object(_) => key_values(out, x, &key),
                serde_json::Value::Array(a) if a.len() > 12 => {
                    let _ = writeln!(out, "<tr><th>{}</th><td>{} values</td></tr>", escape(&key), a.len());
                }
                serde_json::Value::Array(a) => {
                    let items: Vec<String> = a.iter().map(|y| if y.is_object() || y.is_array() { escape(&y.to_string()) } else { number(y, 3) }).collect();
                    let _ = writeln!(out, "<tr><th>{}</th><td>{}</td></tr>", escape(&key), items.join(", "));
                }
                _ => {
                    let _ = writeln!(out, "<tr><th>{}</th><td>{}</td></tr>", escape(&key), number(x, 4));
                }
            }
        }
    }
}

/// The page as one string.
pub fn report_html(page: &Page) -> String {
    let r = page.report;
    let q = &r["quality"];
    let (data, header) = mesh_data(page);
    let set = page.electrodes;
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now());
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>eitmesh report</title>\n<style>{}</style></head>\n<body data-rendered=\"0\">\n",
        include_str!("report.css")
    );
    let _ = writeln!(h, "<header><h1>eitmesh report</h1><p>made {now} by eitmesh {}: <code>{}</code></p></header>", env!("CARGO_PKG_VERSION"), escape(&page.command));

    // The verdict first.
    let area_max = r["electrodes"].as_array().map(|a| a.iter().filter_map(|e| e["error_percent"].as_f64()).fold(0.0, |m: f64, x| m.max(x.abs())));
    let _ = writeln!(h, "<section><h2>Summary</h2><table class=\"kv\">");
    let _ = writeln!(
        h,
        "<tr><th>electrodes</th><td><span id=\"electrode-count\">{}</span> identified{}, {} rejected</td></tr>",
        set.electrodes.len(),
        if set.complete { " (complete)" } else { "" },
        set.rejected.len()
    );
    let _ = writeln!(h, "<tr><th>mesh</th><td>{} nodes, {} tets, h = {} mm</td></tr>", number(&r["nodes"], 0), number(&r["tets"], 0), number(&r["h"], 3));
    let _ = writeln!(
        h,
        "<tr><th>radius ratio</th><td>mean {}, least {} (goal: mean at least 0.90)</td></tr>",
        number(&q["radius_ratio_mean"], 3),
        number(&q["radius_ratio_min"], 3)
    );
    let _ = writeln!(h, "<tr><th>least dihedral angle</th><td>{}° (goal: none under 18°)</td></tr>", number(&q["dihedral_min"], 1));
    if let Some(a) = area_max {
        let _ = writeln!(h, "<tr><th>electrode area error</th><td>at most {a:.2} % (goal: 1 %)</td></tr>");
    }
    if let Some((_, s)) = &page.deviation {
        let _ = writeln!(
            h,
            "<tr><th>distance to the scan</th><td>mesh boundary at most {} mm, mean {} mm (allowed {} mm)</td></tr>",
            number(&s["max"], 3),
            number(&s["mean"], 3),
            number(&s["allowed"], 3)
        );
    }
    if let Some(f) = r.get("forward") {
        let _ = writeln!(h, "<tr><th>forward check</th><td>{}</td></tr>", number(&f["verdict"], 0));
    }
    let _ = writeln!(h, "</table></section>");

    // The 3D view.
    let _ = writeln!(
        h,
        r#"<section><h2>The mesh</h2>
<div id="view"><canvas id="gl" width="960" height="640"></canvas><div id="labels"></div><div id="status">loading…</div></div>
<div class="controls">colour <select id="colour"><option value="electrodes">electrodes</option>{}</select>
<label><input type="checkbox" id="ids" checked> IDs</label>
<label><input type="checkbox" id="clip"> clip through the tets</label> along <select id="axis"><option>x</option><option>y</option><option selected>z</option></select>
<input type="range" id="cut" min="0" max="1000" value="500"> <span id="legend"></span></div>
<p class="hint">Drag to rotate, shift-drag to move, wheel to zoom. Skin in beige, each electrode in its own colour; the clipped tets coloured by radius ratio.</p></section>"#,
        if page.deviation.is_some() { r#"<option value="deviation">distance to the scan</option>"# } else { "" }
    );

    // Electrodes.
    let areas: std::collections::HashMap<u64, &serde_json::Value> =
        r["electrodes"].as_array().map(|a| a.iter().filter_map(|e| Some((e["id"].as_u64()?, e))).collect()).unwrap_or_default();
    let _ = writeln!(h, "<section><h2>Electrodes</h2><table id=\"electrodes\"><tr><th>ID</th><th>code</th><th>centre (mm)</th><th>radius (mm)</th><th>area error</th><th>confidence</th></tr>");
    for e in &set.electrodes {
        let area = areas.get(&(e.id as u64)).and_then(|a| a["error_percent"].as_f64()).map_or("–".into(), |x| format!("{x:.2} %"));
        let _ = writeln!(
            h,
            "<tr class=\"electrode\"><td>{}</td><td>{}</td><td>{:.2}, {:.2}, {:.2}</td><td>{:.2}</td><td>{area}</td><td>{:.2}</td></tr>",
            e.id,
            escape(&e.code),
            e.centre[0],
            e.centre[1],
            e.centre[2],
            e.radius,
            e.confidence
        );
    }
    let _ = writeln!(h, "</table>");
    if !set.rejected.is_empty() {
        let _ = writeln!(h, "<h3>Rejected</h3><table><tr><th>where (mm)</th><th>colours read</th><th>why</th></tr>");
        for x in &set.rejected {
            let _ = writeln!(
                h,
                "<tr><td>{:.1}, {:.1}, {:.1}</td><td>{}</td><td>{}</td></tr>",
                x.centre[0],
                x.centre[1],
                x.centre[2],
                escape(&x.colours_read),
                escape(&x.reason)
            );
        }
        let _ = writeln!(h, "</table>");
    }
    let _ = writeln!(h, "</section>");

    // Figures.
    let _ = writeln!(h, "<section><h2>Figures</h2>");
    for (caption, png) in &page.figures {
        let _ = writeln!(
            h,
            "<figure><img alt=\"{0}\" src=\"data:image/{2};base64,{1}\"><figcaption>{0}</figcaption></figure>",
            escape(caption),
            base64::engine::general_purpose::STANDARD.encode(png),
            if png.starts_with(&[0xff, 0xd8]) { "jpeg" } else { "png" }
        );
    }
    let _ = writeln!(h, "</section>");

    // The fix, the mesh's report, the forward check: every number.
    if let Some(fix) = &page.fix {
        let _ = writeln!(h, "<section><h2>The fixed surface</h2><table class=\"kv\">");
        key_values(&mut h, fix, "");
        let _ = writeln!(h, "</table></section>");
    }
    let _ = writeln!(h, "<section><h2>The mesh's report</h2><table class=\"kv\">");
    key_values(&mut h, r, "");
    let _ = writeln!(h, "</table></section>");

    let _ = writeln!(h, "<script id=\"mesh-header\" type=\"application/json\">{}</script>", header.to_string().replace("</", "<\\/"));
    let _ = writeln!(h, "<script id=\"mesh-data\" type=\"application/octet-stream\">{data}</script>");
    let _ = writeln!(h, "<script>\n{}\n</script>\n</body></html>", include_str!("viewer.js"));
    h
}
