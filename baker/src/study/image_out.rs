//! Writing rendered images: tone-mapped PNG, HDR EXR, and relative-error heat maps.
//!
//! Rendered pixels are spectral radiance at 680/550/440 nm (W m⁻² sr⁻¹ nm⁻¹) times an
//! exposure, used directly as linear R, G, B (a simple approximation of a camera response).

use skylut::exr_io::{write_table_atomic, Channel, TableImage};
use skylut::Precision;
use std::path::Path;

/// Tone-maps linear RGB with 1 − e^{−x} and encodes it as 8-bit sRGB.
pub fn tone_map_srgb(pixels: &[[f32; 4]]) -> Vec<u8> {
    let encode = |linear: f32| {
        let x = 1.0 - (-linear.max(0.0)).exp();
        let s = if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
        (s.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    pixels.iter().flat_map(|p| [encode(p[0]), encode(p[1]), encode(p[2])]).collect()
}

/// A blue (0) → green → red (≥ `full_scale`) colour map of per-pixel relative errors.
pub fn heat_map(errors: &[f32], full_scale: f32) -> Vec<u8> {
    errors
        .iter()
        .flat_map(|e| {
            let t = if e.is_finite() { (e / full_scale).clamp(0.0, 1.0) } else { 1.0 };
            let r = (2.0 * t - 1.0).clamp(0.0, 1.0);
            let g = 1.0 - (2.0 * t - 1.0).abs();
            let b = (1.0 - 2.0 * t).clamp(0.0, 1.0);
            [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
        })
        .collect()
}

/// Writes 8-bit RGB as a PNG, atomically (temporary file, then rename).
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("png.tmp");
    let result = (|| -> Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes linear RGB float pixels as an EXR (lossless ZIP, float32), atomically.
pub fn write_exr(path: &Path, width: u32, height: u32, pixels: &[[f32; 4]], description: &str) -> Result<(), String> {
    let channel = |name: &str, c: usize| Channel { name: name.into(), samples: pixels.iter().map(|p| p[c]).collect() };
    let image = TableImage {
        width: width as usize,
        height: height as usize,
        precision: Precision::Float,
        channels: vec![channel("R", 0), channel("G", 1), channel("B", 2)],
        attributes: vec![("skylut.render".into(), description.into())],
    };
    write_table_atomic(path, &image).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_map_is_monotone_and_bounded() {
        let px: Vec<[f32; 4]> = [0.0, 0.01, 0.1, 1.0, 10.0, 1e6].iter().map(|&v| [v, v, v, 1.0]).collect();
        let out = tone_map_srgb(&px);
        assert_eq!(out[0], 0);
        assert!(out.chunks(3).map(|c| c[0]).collect::<Vec<_>>().windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(out[out.len() - 1], 255);
    }

    #[test]
    fn heat_map_ends() {
        assert_eq!(heat_map(&[0.0], 0.1), vec![0, 0, 255]);
        assert_eq!(heat_map(&[1.0], 0.1), vec![255, 0, 0]);
        assert_eq!(heat_map(&[f32::NAN], 0.1), vec![255, 0, 0]);
    }
}
