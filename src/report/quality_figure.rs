//! `quality.png`: the tets' radius ratios in the first triangulation and the final mesh (the
//! paper's Figure 8 d-e), and the final mesh's least dihedral angle per tet, as labelled
//! histograms (shares of tets).

use plotters::prelude::*;

use crate::report::figure::{drawing_error, text, Canvas};

const FIRST: RGBColor = RGBColor(160, 160, 160);
const FINAL: RGBColor = RGBColor(40, 110, 200);
const GOAL: RGBColor = RGBColor(200, 40, 40);

/// The least dihedral angle the mesher keeps (degrees), marked on the figure.
pub const DIHEDRAL_GOAL: f64 = 18.0;

/// Shares (per cent) of `values` in `bins` equal bins over [lo, hi]; the last bin holds hi.
pub fn shares(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<f64> {
    let mut h = vec![0.0; bins];
    for &v in values {
        let b = ((v - lo) / (hi - lo) * bins as f64).floor();
        h[(b.max(0.0) as usize).min(bins - 1)] += 1.0;
    }
    let n = values.len().max(1) as f64;
    h.into_iter().map(|c| 100.0 * c / n).collect()
}

/// "N = …, mean …, least …" of `values`.
fn summary(values: &[f64], digits: usize) -> String {
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n.max(1) as f64;
    let least = values.iter().copied().fold(f64::INFINITY, f64::min);
    format!("N = {n}, mean {mean:.digits$}, least {least:.digits$}")
}

type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// A histogram's axes on `area`: x over `x` with `x_labels` ticks at `digits`, y in per
/// cent up to `top`.
fn axes<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    top: f64,
    (x_desc, x_labels, digits): (&str, usize, usize),
) -> Result<Chart<'a, 'b>, std::io::Error> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, text(24.0, BLACK))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x, 0.0..top)
        .map_err(drawing_error)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("share of tets (%)")
        .x_labels(x_labels)
        .x_label_formatter(&|v| format!("{v:.digits$}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(WHITE)
        .label_style(text(15.0, BLACK))
        .axis_desc_style(text(17.0, BLACK))
        .disable_x_mesh()
        .draw()
        .map_err(drawing_error)?;
    Ok(chart)
}

/// Bars of `shares` in bins `w` wide from `lo`, each over the part [from, to] of its bin.
fn bars(chart: &mut Chart, shares: &[f64], (lo, w): (f64, f64), (from, to): (f64, f64), colour: RGBColor, label: String) -> Result<(), std::io::Error> {
    chart
        .draw_series(shares.iter().enumerate().map(|(k, &s)| Rectangle::new([(lo + (k as f64 + from) * w, 0.0), (lo + (k as f64 + to) * w, s)], colour.filled())))
        .map_err(drawing_error)?
        .label(label)
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
    Ok(())
}

/// The series' legend at `position`.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, position: SeriesLabelPosition) -> Result<(), std::io::Error> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(text(15.0, BLACK))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(drawing_error)
}

/// The figure of `first` and `last` (radius ratios) and `dihedral` (degrees, per tet).
pub fn quality_figure(first: &[f64], last: &[f64], dihedral: &[f64]) -> Result<image::RgbImage, std::io::Error> {
    let mut canvas = Canvas::new(1400, 520);
    {
        let root = canvas.area();
        root.fill(&WHITE).map_err(drawing_error)?;
        let (left, right) = root.split_horizontally(720);
        let bins = 20;
        let (a, b) = (shares(first, 0.0, 1.0, bins), shares(last, 0.0, 1.0, bins));
        let top = a.iter().chain(&b).copied().fold(0.0, f64::max).max(1.0) * 1.1;
        let mut chart = axes(&left, "Tet quality: radius ratio (1 = regular tet)", 0.0..1.0, top, ("radius ratio 3·inradius / circumradius", 11, 1))?;
        let w = 1.0 / bins as f64;
        bars(&mut chart, &a, (0.0, w), (0.05, 0.5), FIRST, format!("first triangulation: {}", summary(first, 3)))?;
        bars(&mut chart, &b, (0.0, w), (0.5, 0.95), FINAL, format!("final mesh: {}", summary(last, 3)))?;
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;

        let bins = 45;
        let c = shares(dihedral, 0.0, 90.0, bins);
        let top = c.iter().copied().fold(0.0, f64::max).max(1.0) * 1.25;
        let mut chart = axes(&right, "Final mesh: least dihedral angle of each tet", 0.0..90.0, top, ("least dihedral angle (degrees)", 10, 0))?;
        let label = format!("final mesh: {}°", summary(dihedral, 1)).replace(", least", "°, least");
        bars(&mut chart, &c, (0.0, 90.0 / bins as f64), (0.05, 0.95), FINAL, label)?;
        chart
            .draw_series(LineSeries::new([(DIHEDRAL_GOAL, 0.0), (DIHEDRAL_GOAL, top)], GOAL.stroke_width(2)))
            .map_err(drawing_error)?
            .label(format!("goal: no tet under {DIHEDRAL_GOAL}°"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], GOAL.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(drawing_error)?;
    }
    Ok(canvas.into_image())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_count_each_value_once_with_the_top_in_the_last_bin() {
        let s = shares(&[0.0, 0.04, 0.05, 0.5, 0.99, 1.0, 1.2, -0.1], 0.0, 1.0, 20);
        assert_eq!(s.iter().sum::<f64>(), 100.0);
        assert_eq!((s[0], s[1], s[10], s[19]), (37.5, 12.5, 12.5, 37.5));
    }

    #[test]
    fn the_figure_has_its_words_drawn() {
        let rr: Vec<f64> = (0..1000).map(|i| 0.5 + 0.5 * (i as f64 / 1000.0)).collect();
        let angles: Vec<f64> = rr.iter().map(|r| 60.0 * r).collect();
        let img = quality_figure(&rr, &rr, &angles).expect("drawn");
        // The title band (above the charts) holds dark text pixels in both halves.
        let dark = |x0: u32, x1: u32| (x0..x1).flat_map(|x| (0..40).map(move |y| (x, y))).filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 100)).count();
        assert!(dark(0, 700) > 200 && dark(700, 1400) > 200, "{} {}", dark(0, 700), dark(700, 1400));
    }
}
