//! Texture images (PNG, JPEG, BMP) to and from [`Texture`].

use std::path::Path;

use crate::io::atomic::write_atomic;
use crate::io::error::{At, IoError};
use crate::mesh::Texture;

/// Reads a texture image; a missing or undecodable file is an error naming it.
pub fn read_texture(path: &Path) -> Result<Texture, IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    let img = image::load_from_memory(&bytes).map_err(|e| IoError::malformed(path, At::Whole, format!("not a readable PNG, JPEG or BMP image: {e}")))?;
    Ok(Texture { image: img.to_rgb8(), source: Some(path.to_path_buf()) })
}

/// Image formats a texture can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ImageFormat {
    /// PNG.
    Png,
    /// JPEG.
    Jpeg,
    /// BMP.
    Bmp,
}

impl ImageFormat {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Jpeg => "jpg",
            ImageFormat::Bmp => "bmp",
        }
    }
}

/// Writes an RGB image atomically; JPEG at quality 92.
pub fn write_image(path: &Path, img: &image::RgbImage, format: ImageFormat) -> Result<(), IoError> {
    write_image_at(path, img, format, 92)
}

/// [`write_image`] with the JPEG quality given (1-100).
pub fn write_image_at(path: &Path, img: &image::RgbImage, format: ImageFormat, jpeg_quality: u8) -> Result<(), IoError> {
    write_atomic(path, |w| {
        let res = match format {
            ImageFormat::Png => img.write_with_encoder(image::codecs::png::PngEncoder::new(w)),
            ImageFormat::Jpeg => img.write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(w, jpeg_quality)),
            ImageFormat::Bmp => img.write_with_encoder(image::codecs::bmp::BmpEncoder::new(w)),
        };
        res.map_err(std::io::Error::other)
    })
}
