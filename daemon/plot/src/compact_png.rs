//! RGB pixels saved as a PNG at the best compression: flat colours and
//! text, as in a heat map, take about half the bytes of plotters' own save.

use std::io::BufWriter;
use std::path::Path;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ColorType, ImageEncoder};

/// Writes `pixels` (8-bit RGB, row by row, `size` = width × height) to `path`.
pub fn write(path: &Path, pixels: &[u8], (width, height): (u32, u32)) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let encoder = PngEncoder::new_with_quality(
        BufWriter::new(file),
        CompressionType::Best,
        FilterType::Adaptive,
    );
    encoder
        .write_image(pixels, width, height, ColorType::Rgb8)
        .map_err(|e| e.to_string())
}
