//! PNG files, the figures' one image format, through the `png` crate alone: an
//! image-processing stack (decoders for a dozen formats, colour management) would only
//! cost build time for 8-bit RGB in and out.

use std::io::BufReader;
use std::path::Path;

use anyhow::{ensure, Context};

/// An 8-bit RGB picture read back from a PNG (row-major, 3 bytes per pixel).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes, rows top to bottom.
    pub rgb: Vec<u8>,
}

impl RgbImage {
    /// Every pixel, rows top to bottom.
    pub fn pixels(&self) -> impl Iterator<Item = [u8; 3]> + '_ {
        self.rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]])
    }

    /// The pixel at column `x`, row `y` (None outside the picture).
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }
}

/// Encodes an RGB buffer as PNG (fast deflate, adaptive filters) and writes it atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> anyhow::Result<()> {
    ensure!(
        rgb.len() == 3 * width as usize * height as usize,
        "{}: {} bytes for a {width}x{height} RGB picture",
        path.display(),
        rgb.len()
    );
    svin_worlds::fs::atomic_write(path, |w| {
        let mut encoder = png::Encoder::new(w, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        encoder.set_filter(png::Filter::Adaptive);
        let mut writer = encoder.write_header().context("encoding PNG")?;
        writer.write_image_data(rgb).context("encoding PNG")?;
        writer.finish().context("encoding PNG")
    })
}

/// Reads an 8-bit PNG (grey, grey + alpha, RGB or RGBA; palettes expanded) as RGB, alpha
/// dropped.
pub fn read_png(path: &Path) -> anyhow::Result<RgbImage> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder
        .read_info()
        .with_context(|| format!("{}: not a PNG", path.display()))?;
    let mut buf = vec![0; reader.output_buffer_size().unwrap_or(0)];
    let frame = reader
        .next_frame(&mut buf)
        .with_context(|| format!("{}: reading PNG data", path.display()))?;
    let channels = match frame.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => anyhow::bail!("{}: palette left unexpanded", path.display()),
    };
    let rgb = buf[..frame.buffer_size()]
        .chunks_exact(frame.line_size)
        .flat_map(|line| line[..frame.width as usize * channels].chunks_exact(channels))
        .flat_map(|p| match channels {
            1 | 2 => [p[0], p[0], p[0]],
            _ => [p[0], p[1], p[2]],
        })
        .collect();
    Ok(RgbImage {
        width: frame.width,
        height: frame.height,
        rgb,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_then_read_gives_the_pixels_back() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.png");
        let (w, h) = (5u32, 3u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 17 % 251) as u8).collect();
        write_png(&p, w, h, &rgb).unwrap();
        let im = read_png(&p).unwrap();
        assert_eq!((im.width, im.height), (w, h));
        assert_eq!(im.rgb, rgb);
        assert_eq!(im.pixel(1, 0), Some([51, 68, 85]));
        assert_eq!(im.pixel(5, 0), None);
        assert_eq!(im.pixels().count(), 15);
    }

    #[test]
    fn a_wrong_buffer_size_or_a_non_png_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.png");
        let e = write_png(&p, 2, 2, &[0; 11]).unwrap_err().to_string();
        assert!(e.contains("11 bytes for a 2x2"), "{e}");
        assert!(!p.exists());
        std::fs::write(&p, b"not a picture").unwrap();
        let e = read_png(&p).unwrap_err().to_string();
        assert!(e.contains("not a PNG"), "{e}");
    }
}
