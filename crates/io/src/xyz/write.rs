//! Writing extended XYZ: a whole frame formatted, then written and flushed at once.

use super::{io_reason, XyzError};
use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

/// How many digits the writer gives each number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// Rust's shortest form that reads back to the same f64, bit for bit (final frames,
    /// restarts).
    Full,
    /// A fixed number of decimals (trajectories: 6 is ample for d-sized lattices).
    Decimals(usize),
}

/// The species of the vertices of a frame to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Species<'a> {
    /// One species for every vertex (e.g. `C`).
    All(&'a str),
    /// One species per vertex (e.g. `B` for the clamped ones, `C` for the others).
    PerVertex(&'a [&'a str]),
}

/// One frame to write.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOut<'a> {
    /// Vertex positions, in d.
    pub positions: &'a [[f64; 3]],
    /// Vertex species.
    pub species: Species<'a>,
    /// An extra per-vertex real column: its name (e.g. `s2`) and one value per vertex.
    pub scalar: Option<(&'a str, &'a [f64])>,
    /// Simulated time, in τ (`Time=` on the comment line).
    pub time: f64,
    /// Step number (`Step=` on the comment line).
    pub step: u64,
}

fn is_column_name(name: &str) -> bool {
    // ASE's key pattern: [A-Za-z_][A-Za-z0-9_-]*
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

fn is_species(s: &str) -> bool {
    !s.is_empty() && !s.chars().any(|c| c.is_whitespace() || c == '"' || c == ':')
}

fn push_number(out: &mut String, x: f64, precision: Precision) {
    let _ = match precision {
        Precision::Full => write!(out, " {x:?}"),
        Precision::Decimals(p) => write!(out, " {x:.p$}"),
    };
}

/// The text of one extended XYZ frame, ending in a newline. The comment line reads
/// `Properties=species:S:1:pos:R:3[:name:R:1] Time=… Step=… pbc="F F F"`.
pub fn format_frame(frame: &FrameOut, precision: Precision) -> Result<String, XyzError> {
    let n = frame.positions.len();
    match frame.species {
        Species::All(s) if !is_species(s) => {
            return Err(XyzError::Frame(format!(
                "species `{s}` is empty or holds a space, quote or colon"
            )))
        }
        Species::PerVertex(list) => {
            if list.len() != n {
                return Err(XyzError::Frame(format!(
                    "{n} positions but {} species",
                    list.len()
                )));
            }
            if let Some(s) = list.iter().find(|s| !is_species(s)) {
                return Err(XyzError::Frame(format!(
                    "species `{s}` is empty or holds a space, quote or colon"
                )));
            }
        }
        Species::All(_) => {}
    }
    if let Some((name, values)) = frame.scalar {
        if !is_column_name(name) || name == "pos" || name == "species" {
            return Err(XyzError::Frame(format!(
                "column name `{name}` is not a name of letters, digits, `_` and `-` \
                 (other than pos and species)"
            )));
        }
        if values.len() != n {
            return Err(XyzError::Frame(format!(
                "{n} positions but {} values of `{name}`",
                values.len()
            )));
        }
    }
    let mut out = String::with_capacity(64 + n * 80);
    let _ = writeln!(out, "{n}");
    out.push_str("Properties=species:S:1:pos:R:3");
    if let Some((name, _)) = frame.scalar {
        let _ = write!(out, ":{name}:R:1");
    }
    // `{:?}` always writes a point or an exponent, so ASE reads Time back as a float.
    let _ = writeln!(
        out,
        " Time={:?} Step={} pbc=\"F F F\"",
        frame.time, frame.step
    );
    for (i, p) in frame.positions.iter().enumerate() {
        out.push_str(match frame.species {
            Species::All(s) => s,
            Species::PerVertex(list) => list[i],
        });
        for &x in p {
            push_number(&mut out, x, precision);
        }
        if let Some((_, values)) = frame.scalar {
            push_number(&mut out, values[i], precision);
        }
        out.push('\n');
    }
    Ok(out)
}

/// Writes extended XYZ frames to a stream, each one complete and flushed.
pub struct XyzWriter<W: Write> {
    out: W,
    precision: Precision,
    origin: String,
}

impl XyzWriter<File> {
    /// Creates (or empties) the file `path`.
    pub fn create(
        path: impl AsRef<Path>,
        precision: Precision,
    ) -> Result<XyzWriter<File>, XyzError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|e| XyzError::Write {
            path: path.display().to_string(),
            reason: io_reason(&e),
        })?;
        Ok(XyzWriter::new(file, precision, &path.display().to_string()))
    }

    /// Opens `path` for appending frames after those it holds (creating it if need be):
    /// a restarted run continues its trajectory.
    pub fn append(
        path: impl AsRef<Path>,
        precision: Precision,
    ) -> Result<XyzWriter<File>, XyzError> {
        let path = path.as_ref();
        let file = OpenOptions::new()
            .append(true)
            .create(true)
            .open(path)
            .map_err(|e| XyzError::Write {
                path: path.display().to_string(),
                reason: io_reason(&e),
            })?;
        Ok(XyzWriter::new(file, precision, &path.display().to_string()))
    }
}

impl<W: Write> XyzWriter<W> {
    /// Writes to `out`; `origin` names it in errors.
    pub fn new(out: W, precision: Precision, origin: &str) -> XyzWriter<W> {
        XyzWriter {
            out,
            precision,
            origin: origin.to_string(),
        }
    }

    /// Formats the whole frame, writes it in one piece and flushes.
    pub fn write_frame(&mut self, frame: &FrameOut) -> Result<(), XyzError> {
        let text = format_frame(frame, self.precision)?;
        self.out
            .write_all(text.as_bytes())
            .and_then(|()| self.out.flush())
            .map_err(|e| XyzError::Write {
                path: self.origin.clone(),
                reason: io_reason(&e),
            })
    }

    /// The stream, back.
    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Writes a single-frame file at full precision, atomically: to `path` with `.tmp`
/// appended, then renamed over `path`, so that `path` never holds half a frame.
pub fn write_single(path: impl AsRef<Path>, frame: &FrameOut) -> Result<(), XyzError> {
    let path = path.as_ref();
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let mut w = XyzWriter::create(&tmp, Precision::Full)?;
    w.write_frame(frame)?;
    w.into_inner().sync_all().map_err(|e| XyzError::Write {
        path: tmp.display().to_string(),
        reason: io_reason(&e),
    })?;
    std::fs::rename(&tmp, path).map_err(|e| XyzError::Write {
        path: path.display().to_string(),
        reason: io_reason(&e),
    })
}
