//! What a person reads: the labelled figures and the one-page `report.html`.

pub mod deviation_figure;
pub mod figure;
pub mod html;
pub mod quality_figure;
pub mod overlay_figure;
