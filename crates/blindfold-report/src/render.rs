//! Rendering a figure to SVG text or PNG bytes in memory.

use crate::style::register_fonts;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Width and height, in pixels, of every PNG (and the nominal size of every SVG).
pub const FIGURE_SIZE: (u32, u32) = (1000, 700);

/// Output format of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// Scalable vector graphics, text kept as text.
    Svg,
    /// 8-bit RGB PNG of [`FIGURE_SIZE`].
    Png,
}

impl ImageFormat {
    /// File extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Svg => "svg",
            ImageFormat::Png => "png",
        }
    }
}

/// Runs `draw` on an SVG backend of [`FIGURE_SIZE`] and returns the document.
pub(crate) fn render_svg<F>(draw: F) -> Result<String, String>
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
{
    register_fonts();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, FIGURE_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Runs `draw` on an RGB bitmap of [`FIGURE_SIZE`] and returns it encoded as PNG.
pub(crate) fn render_png<F>(draw: F) -> Result<Vec<u8>, String>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
{
    register_fonts();
    let (w, h) = FIGURE_SIZE;
    let mut pixels = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, FIGURE_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    encode_png(&pixels, w, h).map_err(|e| e.to_string())
}

/// Encodes an RGB8 buffer. Adaptive filtering with default zlib compression: a 22-insertion
/// report is about 4 MB of PNG and renders in under a second in release (fast compression
/// halves the time but doubles the size).
fn encode_png(pixels: &[u8], w: u32, h: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::with_capacity(64 * 1024);
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = enc.write_header()?;
        writer.write_image_data(pixels)?;
        writer.finish()?;
    }
    Ok(bytes)
}
