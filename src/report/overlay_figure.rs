//! `overlay.png` as a figure: the markers detection saw (the electrodes' overlay), with a
//! caption naming the view, the image's axes in scan coordinates, a legend, a scale bar in
//! mm and each rejected marker's reason.

use plotters::prelude::*;

use crate::electrodes::detect::{short_reason, Detection};
use crate::electrodes::overlay::overlay;
use crate::report::figure::{drawing_error, text, Canvas};

/// "+x", "-z", … for the scan axis nearest `d`, with the vector itself.
fn axis_name(d: [f64; 3]) -> String {
    let k = (0..3).max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs())).unwrap_or(0);
    let sign = if d[k] >= 0.0 { "+" } else { "-" };
    format!("{sign}{} (x, y, z = {:.2}, {:.2}, {:.2})", ["x", "y", "z"][k], d[0], d[1], d[2])
}

/// A round length near `target` (1, 2 or 5 times a power of ten).
fn round_length(target: f64) -> f64 {
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|&l| l <= target).unwrap_or(p)
}

/// The overlay of `det` with its caption, legend, axes and scale bar drawn round it.
pub fn overlay_figure(det: &Detection) -> Result<image::RgbImage, std::io::Error> {
    let picture = overlay(det);
    let (w, h) = (picture.width(), picture.height());
    let s = (h as f64 / 1000.0).clamp(0.7, 3.0);
    let (top, panel) = ((70.0 * s) as u32, (430.0 * s) as u32);
    let mut frame = image::RgbImage::from_pixel(w + panel, h + top, image::Rgb([255, 255, 255]));
    image::imageops::replace(&mut frame, &picture, 0, top as i64);
    let mut canvas = Canvas::from_image(frame);
    {
        let root = canvas.area();
        let px = |v: f64| (v * s) as i32;
        let black = text(22.0 * s, BLACK);
        root.draw_text("Electrode markers found on the scan", &text(28.0 * s, BLACK), (px(12.0), px(8.0))).map_err(drawing_error)?;
        root.draw_text(
            "seen from outside along the breast's axis (azimuthal equidistant projection about the apex)",
            &text(17.0 * s, BLACK),
            (px(12.0), px(42.0)),
        )
        .map_err(drawing_error)?;

        // The image's axes, from its lower left corner.
        let (ox, oy) = (px(30.0), (top + h) as i32 - px(30.0));
        let arrow = px(70.0);
        let white = ShapeStyle { color: WHITE.to_rgba(), filled: true, stroke_width: (3.0 * s) as u32 };
        root.draw(&PathElement::new([(ox, oy), (ox + arrow, oy)], white)).map_err(drawing_error)?;
        root.draw(&PathElement::new([(ox, oy), (ox, oy - arrow)], white)).map_err(drawing_error)?;
        root.draw(&Polygon::new([(ox + arrow + px(12.0), oy), (ox + arrow, oy - px(7.0)), (ox + arrow, oy + px(7.0))], WHITE.filled())).map_err(drawing_error)?;
        root.draw(&Polygon::new([(ox, oy - arrow - px(12.0)), (ox - px(7.0), oy - arrow), (ox + px(7.0), oy - arrow)], WHITE.filled())).map_err(drawing_error)?;
        root.draw_text("e1", &text(18.0 * s, WHITE), (ox + arrow + px(14.0), oy - px(10.0))).map_err(drawing_error)?;
        root.draw_text("e2", &text(18.0 * s, WHITE), (ox + px(8.0), oy - arrow - px(22.0))).map_err(drawing_error)?;

        // Each rejected marker's reason beside its '?'.
        let img = &det.image;
        let mut sums: Vec<([f64; 3], [f64; 2], f64)> = vec![([0.0; 3], [0.0; 2], 0.0); det.region_id.len()];
        for (i, &l) in det.labels.iter().enumerate() {
            if det.region_id.get(l as usize).copied().flatten() != Some(0) {
                continue;
            }
            let q = img.point[i];
            let e = &mut sums[l as usize];
            (0..3).for_each(|k| e.0[k] += q[k] as f64);
            e.1[0] += (i % img.width) as f64;
            e.1[1] += (i / img.width) as f64;
            e.2 += 1.0;
        }
        let red = text(18.0 * s, RGBColor(255, 90, 90));
        for (p, xy, n) in sums.iter().filter(|x| x.2 > 0.0) {
            let c = p.map(|v| v / n);
            let nearest = det.rejected.iter().min_by(|a, b| {
                let d = |r: [f64; 3]| (0..3).map(|k| (r[k] - c[k]).powi(2)).sum::<f64>();
                d(a.centre).total_cmp(&d(b.centre))
            });
            if let Some(r) = nearest {
                let (x, y) = ((xy[0] / n) as i32 + px(14.0), (xy[1] / n) as i32 + top as i32 + px(8.0));
                root.draw_text(short_reason(&r.reason), &red, (x, y)).map_err(drawing_error)?;
            }
        }

        // The panel: legend, axes, scale bar.
        let x0 = w as i32 + px(20.0);
        let mut y = top as i32 + px(10.0);
        let line = px(34.0);
        root.draw_text("Legend", &text(24.0 * s, BLACK), (x0, y)).map_err(drawing_error)?;
        y += line + px(4.0);
        let outline = |colour: RGBColor| ShapeStyle { color: colour.to_rgba(), filled: false, stroke_width: (3.0 * s) as u32 };
        let entries: [(ShapeStyle, String); 3] = [
            (outline(RGBColor(0, 200, 0)), format!("identified, with its ID ({})", det.electrodes.len())),
            (outline(RGBColor(255, 0, 0)), format!("? rejected, with its reason ({})", det.rejected.len())),
            (RGBColor(40, 40, 40).filled(), "no scan: a hole or beyond the edge".to_string()),
        ];
        for (style, label) in entries {
            root.draw(&Rectangle::new([(x0, y), (x0 + px(26.0), y + px(20.0))], style)).map_err(drawing_error)?;
            root.draw_text(&label, &black, (x0 + px(36.0), y)).map_err(drawing_error)?;
            y += line;
        }
        y += px(10.0);
        root.draw_text("Axes (scan coordinates)", &text(24.0 * s, BLACK), (x0, y)).map_err(drawing_error)?;
        y += line + px(4.0);
        let small = text(17.0 * s, BLACK);
        for (name, d) in [("e1, right:", det.frame.e1), ("e2, up:", det.frame.e2), ("axis, to you:", det.frame.axis)] {
            root.draw_text(name, &black, (x0, y)).map_err(drawing_error)?;
            y += px(26.0);
            root.draw_text(&axis_name(d), &small, (x0 + px(16.0), y)).map_err(drawing_error)?;
            y += line;
        }
        let apex = det.frame.apex;
        root.draw_text(&format!("centre: the apex ({:.1}, {:.1}, {:.1})", apex[0], apex[1], apex[2]), &small, (x0, y)).map_err(drawing_error)?;
        y += line + px(10.0);
        root.draw_text("Scale", &text(24.0 * s, BLACK), (x0, y)).map_err(drawing_error)?;
        y += line + px(4.0);
        let length = round_length(0.6 * panel as f64 * img.pixel);
        let bar = (length / img.pixel) as i32;
        root.draw(&Rectangle::new([(x0, y), (x0 + bar, y + px(10.0))], BLACK.filled())).map_err(drawing_error)?;
        y += px(18.0);
        root.draw_text(&format!("{length} mm, at the apex"), &small, (x0, y)).map_err(drawing_error)?;
        root.present().map_err(drawing_error)?;
    }
    Ok(canvas.into_image())
}
