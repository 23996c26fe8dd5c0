//! A printable sheet of markers: true scale (SVG in millimetres), the ID beside each.

use crate::electrodes::codebook::code_of;

/// The SVG text of a sheet of the markers `ids` at `diameter` mm, on A4-wide paper.
/// Sectors go counter-clockwise as printed (SVG's y axis points down, so angles are negated).
pub fn sheet_svg(ids: &[u32], diameter: f64) -> String {
    let r = diameter / 2.0;
    let pitch = diameter * 2.0 + 4.0;
    let width = 210.0;
    let cols = ((width - 20.0) / pitch).floor().max(1.0) as usize;
    let rows = ids.len().div_ceil(cols);
    let height = (rows as f64 * pitch + 20.0).max(40.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}mm\" height=\"{height}mm\" viewBox=\"0 0 {width} {height}\">\n<title>eitmesh markers, {diameter} mm: print at 100 % scale</title>\n"
    );
    for (k, &id) in ids.iter().enumerate() {
        let Some(code) = code_of(id) else { continue };
        let cx = 10.0 + pitch * (k % cols) as f64 + r + 1.0;
        let cy = 10.0 + pitch * (k / cols) as f64 + r + 1.0;
        s.push_str(&format!("<g id=\"marker-{id}\">\n"));
        for (q, colour) in code.iter().enumerate() {
            let (a0, a1) = ((q as f64) * 90f64.to_radians(), (q as f64 + 1.0) * 90f64.to_radians());
            let (x0, y0) = (cx + r * a0.cos(), cy - r * a0.sin());
            let (x1, y1) = (cx + r * a1.cos(), cy - r * a1.sin());
            let [red, green, blue] = colour.rgb();
            // sweep-flag 0: counter-clockwise on the page.
            s.push_str(&format!(
                "<path d=\"M {cx:.3} {cy:.3} L {x0:.3} {y0:.3} A {r:.3} {r:.3} 0 0 0 {x1:.3} {y1:.3} Z\" fill=\"rgb({red},{green},{blue})\"/>\n"
            ));
        }
        s.push_str(&format!(
            "<circle cx=\"{cx:.3}\" cy=\"{cy:.3}\" r=\"{r:.3}\" fill=\"none\" stroke=\"rgb(200,200,200)\" stroke-width=\"0.1\"/>\n<text x=\"{:.3}\" y=\"{:.3}\" font-family=\"sans-serif\" font-size=\"3.5\">{id}</text>\n</g>\n",
            cx + r + 1.0,
            cy + r
        ));
    }
    s.push_str("</svg>\n");
    s
}
