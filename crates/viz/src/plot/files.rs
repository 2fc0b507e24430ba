//! Output files: both backends of one description, each file written atomically; the
//! PNG encoder the renderer shares.

use super::*;
use plotters::prelude::*;
use std::fs;
use std::path::{Path, PathBuf};

pub(super) fn check_stem(stem: &str) -> Result<(), PlotError> {
    let bad = stem.is_empty()
        || stem.starts_with('.')
        || stem.contains(['/', '\\'])
        || stem.chars().any(char::is_control);
    if bad {
        Err(PlotError::Invalid {
            figure: stem.to_string(),
            reason: "the file stem must be a plain, non-empty file name".to_string(),
        })
    } else {
        Ok(())
    }
}

/// The temporary name used while `path` (ending in `.EXT`) is written: `STEM.tmp.EXT`,
/// so that encoders that choose their format by extension still see `.EXT`.
pub fn temporary_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}.tmp.{}", ext.to_string_lossy()),
        None => format!("{stem}.tmp"),
    };
    path.with_file_name(name)
}

/// Writes `bytes` to `path` atomically: to [`temporary_path`] first, then renamed. An
/// error names `path` (not the temporary, which is removed).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let tmp = temporary_path(path);
    fs::write(&tmp, bytes)
        .and_then(|()| fs::rename(&tmp, path))
        .map_err(|source| {
            let _ = fs::remove_file(&tmp);
            PlotError::Io {
                path: path.to_path_buf(),
                source,
            }
        })
}

/// Encodes an RGB buffer (`width × height × 3` bytes, rows top to bottom) as a PNG file,
/// atomically.
pub fn write_png_atomic(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), PlotError> {
    let expected = width as usize * height as usize * 3;
    if width == 0 || height == 0 || rgb.len() != expected {
        return Err(PlotError::Invalid {
            figure: path.display().to_string(),
            reason: format!(
                "an RGB buffer of {}×{} needs {expected} bytes, got {}",
                width,
                height,
                rgb.len()
            ),
        });
    }
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(PlotError::Invalid {
            figure: path.display().to_string(),
            reason: "a PNG file's name must end in .png".into(),
        });
    }
    // Encoded in memory (as plotters' bitmap backend would), so that a failed write is an
    // I/O error naming the file.
    use image::ImageEncoder as _;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(rgb, width, height, image::ColorType::Rgb8)
        .map_err(|e| PlotError::Invalid {
            figure: path.display().to_string(),
            reason: format!("cannot encode the PNG: {e}"),
        })?;
    write_atomic(path, &bytes)
}

/// Draws one description on both backends and writes `STEM.png` and `STEM.svg`.
pub(super) fn save_both(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    plot: &impl Drawable,
) -> Result<Vec<PathBuf>, PlotError> {
    check_stem(stem)?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));

    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        plot.draw(&root)?;
    }
    write_atomic(&svg, text.as_bytes())?;

    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        plot.draw(&root)?;
    }
    write_png_atomic(&png, size.0, size.1, &rgb)?;
    Ok(vec![png, svg])
}

#[cfg(test)]
/// Width and height from a PNG's IHDR, after checking the signature and every
/// chunk's CRC, and that the file ends with IEND.
pub(crate) fn png_dimensions(bytes: &[u8]) -> Result<(u32, u32), String> {
    pub(super) const SIG: [u8; 8] = [137, 80, 78, 71, 13, 10, 26, 10];
    if bytes.len() < 33 || bytes[..8] != SIG {
        return Err("not a PNG".into());
    }
    let crc_table: Vec<u32> = (0..256u32)
        .map(|n| {
            (0..8).fold(n, |c, _| {
                if c & 1 == 1 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                }
            })
        })
        .collect();
    let crc = |data: &[u8]| {
        !data.iter().fold(!0u32, |c, b| {
            crc_table[((c ^ *b as u32) & 0xff) as usize] ^ (c >> 8)
        })
    };
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let mut pos = 8;
    let mut size = None;
    let mut saw_idat = false;
    while pos + 12 <= bytes.len() {
        let len = be(&bytes[pos..]) as usize;
        let end = pos + 12 + len;
        if end > bytes.len() {
            return Err("truncated chunk".into());
        }
        let kind = &bytes[pos + 4..pos + 8];
        let body = &bytes[pos + 8..pos + 8 + len];
        if crc(&bytes[pos + 4..pos + 8 + len]) != be(&bytes[pos + 8 + len..]) {
            return Err(format!("bad CRC in {}", String::from_utf8_lossy(kind)));
        }
        match kind {
            b"IHDR" => size = Some((be(body), be(&body[4..]))),
            b"IDAT" => saw_idat = true,
            b"IEND" => {
                return match (size, saw_idat, end == bytes.len()) {
                    (Some(s), true, true) => Ok(s),
                    _ => Err("IHDR/IDAT missing or data after IEND".into()),
                }
            }
            _ => {}
        }
        pos = end;
    }
    Err("no IEND".into())
}
