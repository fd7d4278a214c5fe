//! A file's bytes, gunzipped when the file is gzip (by its magic bytes, whatever its name):
//! `net.onnx.gz` and `prop.vnnlib.gz` read as their plain forms, as VNN-COMP ships them.

use flate2::read::GzDecoder;
use std::io::Read;
use std::path::Path;

const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];
/// Most bytes a gzip file may expand to (a guard against decompression bombs).
pub const MAX_EXPANDED: u64 = 1 << 31;

/// The file's contents, decompressed if it is gzip.
pub fn read(path: &Path) -> std::io::Result<Vec<u8>> {
    let bytes = std::fs::read(path)?;
    if !bytes.starts_with(&GZIP_MAGIC) {
        return Ok(bytes);
    }
    let mut out = Vec::new();
    GzDecoder::new(bytes.as_slice())
        .take(MAX_EXPANDED + 1)
        .read_to_end(&mut out)
        .map_err(|e| std::io::Error::new(e.kind(), format!("not a valid gzip file: {e}")))?;
    if out.len() as u64 > MAX_EXPANDED {
        return Err(std::io::Error::other(format!("expands beyond {MAX_EXPANDED} bytes")));
    }
    Ok(out)
}

/// The file name without a trailing `.gz` (to decide the format by its real extension).
pub fn plain_name(path: &Path) -> std::path::PathBuf {
    match path.extension() {
        Some(e) if e.eq_ignore_ascii_case("gz") => path.with_extension(""),
        _ => path.to_path_buf(),
    }
}
