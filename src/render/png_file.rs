//! PNG writing (atomic: a crash never leaves half an image).

use crate::atomic_file::write_atomic;
use std::path::Path;

fn encode(width: u32, height: u32, color: png::ColorType, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().expect("PNG header into memory");
        w.write_image_data(data).expect("PNG data into memory");
    }
    out
}

/// Encode an RGB8 buffer `[height × width × 3]` as PNG bytes.
pub fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
    encode(width, height, png::ColorType::Rgb, rgb)
}

/// Write an RGB8 image as a PNG file.
pub fn write_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> std::io::Result<()> {
    write_atomic(path, &encode_rgb(width, height, rgb))
}

/// Encode an RGBA8 buffer `[height × width × 4]` as PNG bytes.
pub fn encode_rgba(width: u32, height: u32, rgba: &[u8]) -> Vec<u8> {
    encode(width, height, png::ColorType::Rgba, rgba)
}

/// Write an RGBA8 image as a PNG file.
pub fn write_rgba(path: &Path, width: u32, height: u32, rgba: &[u8]) -> std::io::Result<()> {
    write_atomic(path, &encode_rgba(width, height, rgba))
}
