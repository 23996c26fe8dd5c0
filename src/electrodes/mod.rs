//! Electrode stage: the marker standard (palette, codebook); detection to come.

pub mod codebook;
pub mod palette;
