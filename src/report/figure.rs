//! Shared drawing for the figures: the embedded font (DejaVu Sans, so no system font is
//! needed) and a plotters canvas that becomes an RGB image.

use plotters::prelude::*;

/// The font family name the figures draw with.
pub const FONT: &str = "eitmesh-sans";

static FONT_BYTES: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");

/// Registers the embedded font once per process.
pub fn register() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_err() {
            log::warn!("the embedded font could not be read: figures are drawn without text");
        }
    });
}

/// A text style of the embedded font at `size` pixels.
pub fn text(size: f64, colour: RGBColor) -> TextStyle<'static> {
    register();
    TextStyle { color: colour.to_backend_color(), ..TextStyle::from((FONT, size).into_font()) }
}

/// An RGB buffer a plotters backend draws on, turned into an image when done.
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub buffer: Vec<u8>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: u32, height: u32) -> Canvas {
        Canvas { width, height, buffer: vec![255; (width * height * 3) as usize] }
    }

    /// A canvas holding `img`.
    pub fn from_image(img: image::RgbImage) -> Canvas {
        Canvas { width: img.width(), height: img.height(), buffer: img.into_raw() }
    }

    /// The drawing area over the whole canvas.
    pub fn area(&mut self) -> DrawingArea<BitMapBackend<'_>, plotters::coord::Shift> {
        register();
        BitMapBackend::with_buffer(&mut self.buffer, (self.width, self.height)).into_drawing_area()
    }

    pub fn into_image(self) -> image::RgbImage {
        image::RgbImage::from_raw(self.width, self.height, self.buffer).expect("the buffer is width × height × 3")
    }
}

/// A plotters error as a message (drawing on a memory buffer only fails on a bad font).
pub fn drawing_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> std::io::Error {
    std::io::Error::other(format!("drawing a figure: {e}"))
}
