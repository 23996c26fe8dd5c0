//! Electrode stage: the marker standard (palette, codebook), detection from the colour
//! markers (frame, projection, segmentation, watershed, locate, identify), electrode
//! positions from a file, the overlay picture and the printable marker sheet.

pub mod codebook;
pub mod detect;
pub mod frame;
pub mod given;
pub mod identify;
pub mod lab;
pub mod local_chart;
pub mod locate;
pub mod overlay;
pub mod palette;
pub mod positions;
pub mod projection;
pub mod segmentation;
pub mod set;
pub mod sheet;
pub mod watershed;
