//! XYZ frames: reading plain and extended XYZ, writing extended XYZ that OVITO and ASE read.
//!
//! A frame is a vertex-count line, a comment line and one row per vertex. In plain XYZ a
//! row is `X x y z` (X any species name; further columns are ignored). In extended XYZ
//! the comment line holds `key=value` pairs (values with spaces in double quotes), among
//! them `Properties=name:type:count:…`, which says what the columns are: the positions
//! are the `pos:R:3` columns wherever they stand, the species the `species:S:1` column,
//! and every other single real column (`s2:R:1`, the hinge sine) is kept by name in
//! [`Frame::scalars`]; other columns are skipped. `Time` and `Step` come back as
//! [`Frame::time`] and [`Frame::step`]. A file may hold many frames back to back:
//! [`FrameReader`] reads them one by one from any `BufRead`, so a long trajectory is never
//! held in memory; [`read_frame`] picks the first, the last or the K-th.
//!
//! Errors name the file and the line (`frame.xyz:7: expected a number in column 3, found
//! "abc"`). The writer, [`XyzWriter`], formats a whole frame before writing it and
//! flushes it at once, so an appended trajectory only ever ends in a complete frame or in
//! the part of one that a crash cut; [`Precision::Full`] writes Rust's shortest
//! round-trip form of each f64, so reading gives back the very same bits.
//!
//! To read another per-vertex column: it is already in [`Frame::scalars`] when it is a
//! single real; for other shapes, extend `Layout`.

use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use polytube_core::params::ModelParams;

/// One frame as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The comment line as written (without its line end).
    pub comment: String,
    /// The species of each vertex (`X` when the file has no species column).
    pub species: Vec<String>,
    /// The position of each vertex, in the file's units (d for this program's files).
    pub positions: Vec<[f64; 3]>,
    /// Every other single real column of an extended XYZ frame, by name, in column order.
    pub scalars: Vec<(String, Vec<f64>)>,
    /// The comment's `Time=` value, if any (τ for this program's files).
    pub time: Option<f64>,
    /// The comment's `Step=` value, if any.
    pub step: Option<u64>,
}

impl Frame {
    /// The values of the per-vertex column `name`, if the frame has it.
    pub fn scalar(&self, name: &str) -> Option<&[f64]> {
        self.scalars
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}

/// The vertex count a frame must have, and what it follows from (for the error message).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExpectedCount {
    /// The number of vertices.
    pub vertices: usize,
    /// Where the number comes from, e.g. `P = 13, N = 20`.
    pub context: String,
}

impl ExpectedCount {
    /// The count of a lattice: (2N+1)·P vertices (docs/model.md, *Vertices*).
    pub fn for_model(model: &ModelParams) -> ExpectedCount {
        ExpectedCount {
            vertices: model.vertex_count(),
            context: format!("P = {}, N = {}", model.p, model.n),
        }
    }
}

/// Which frame of a file [`read_frame`] returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// The first frame.
    First,
    /// The last frame (every frame is read and checked on the way, so a file whose last
    /// frame a crash cut short is an error naming the line where it ends).
    Last,
    /// Frame number K, counting from 0.
    Index(usize),
}

/// Why a frame could not be read or written: every variant displays as one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum XyzError {
    /// The file could not be opened or read.
    #[error("cannot read `{path}`: {reason}")]
    Read {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The file could not be created or written.
    #[error("cannot write `{path}`: {reason}")]
    Write {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A line that is not what the format requires.
    #[error("{origin}:{line}: {message}")]
    Parse {
        /// The file's name.
        origin: String,
        /// The line, counting from 1.
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// A frame the file does not have.
    #[error("{origin}: {message}")]
    Missing {
        /// The file's name.
        origin: String,
        /// Which frame was asked for and what the file holds.
        message: String,
    },
    /// Frame data that cannot be written (lengths that differ, a bad column name).
    #[error("cannot write frame: {0}")]
    Frame(String),
}

fn io_reason(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// Splits an extended XYZ comment line into `key=value` pairs, ASE's way: values may be
/// double-quoted (with `\"` and `\\` escapes) or bracketed (`{…}`, `[…]`); a key with no
/// `=` is a flag, given the value `T`. Never fails: an unclosed quote runs to the end.
pub fn parse_comment(comment: &str) -> Vec<(String, String)> {
    let chars: Vec<char> = comment.chars().collect();
    let mut i = 0;
    let mut pairs = Vec::new();
    let skip_ws = |i: &mut usize| {
        while *i < chars.len() && chars[*i].is_whitespace() {
            *i += 1;
        }
    };
    loop {
        skip_ws(&mut i);
        if i >= chars.len() {
            break;
        }
        let start = i;
        while i < chars.len() && !chars[i].is_whitespace() && chars[i] != '=' {
            i += 1;
        }
        let key: String = chars[start..i].iter().collect();
        let after_key = i;
        skip_ws(&mut i);
        if i < chars.len() && chars[i] == '=' {
            i += 1;
            skip_ws(&mut i);
            let mut value = String::new();
            match chars.get(i) {
                Some('"') => {
                    i += 1;
                    while i < chars.len() && chars[i] != '"' {
                        if chars[i] == '\\' && i + 1 < chars.len() {
                            i += 1;
                        }
                        value.push(chars[i]);
                        i += 1;
                    }
                    i += 1; // the closing quote (past the end if unclosed)
                }
                Some(&open @ ('{' | '[')) => {
                    let close = if open == '{' { '}' } else { ']' };
                    i += 1;
                    while i < chars.len() && chars[i] != close {
                        value.push(chars[i]);
                        i += 1;
                    }
                    i += 1;
                }
                _ => {
                    while i < chars.len() && !chars[i].is_whitespace() {
                        value.push(chars[i]);
                        i += 1;
                    }
                }
            }
            if !key.is_empty() {
                pairs.push((key, value));
            }
        } else {
            i = after_key;
            if key.is_empty() {
                // A stray `=`: step over it.
                i += 1;
            } else {
                pairs.push((key, "T".to_string()));
            }
        }
    }
    pairs
}

/// What the columns of a row are.
#[derive(Debug, Clone, PartialEq)]
enum Layout {
    /// `X x y z …`: at least four columns.
    Plain,
    /// From `Properties=`: the total column count, where each part starts.
    Extended {
        columns: usize,
        species: Option<usize>,
        pos: usize,
        scalars: Vec<(String, usize)>,
    },
}

fn parse_properties(spec: &str) -> Result<Layout, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let triples = parts.chunks_exact(3);
    if parts.is_empty() || !triples.remainder().is_empty() {
        return Err(format!(
            "Properties=`{spec}`: expected name:type:count triples"
        ));
    }
    let (mut columns, mut species, mut pos, mut scalars) = (0usize, None, None, Vec::new());
    for triple in triples {
        let (name, kind, count) = (triple[0], triple[1], triple[2]);
        let count: usize = match count.parse() {
            Ok(c) if (1..=1_000_000).contains(&c) => c,
            _ => {
                return Err(format!(
                    "Properties=`{spec}`: expected a column count ≥ 1 for `{name}`, found `{count}`"
                ))
            }
        };
        if !matches!(kind, "S" | "R" | "I" | "L") {
            return Err(format!(
                "Properties=`{spec}`: expected type S, R, I or L for `{name}`, found `{kind}`"
            ));
        }
        match (name, kind, count) {
            ("pos", "R", 3) => pos = Some(columns),
            ("pos", ..) => {
                return Err(format!(
                    "Properties=`{spec}`: expected pos:R:3, found pos:{kind}:{count}"
                ))
            }
            ("species", "S", 1) => species = Some(columns),
            (_, "R", 1) => scalars.push((name.to_string(), columns)),
            _ => {}
        }
        columns += count;
    }
    let pos = pos.ok_or_else(|| format!("Properties=`{spec}`: no pos:R:3 column"))?;
    Ok(Layout::Extended {
        columns,
        species,
        pos,
        scalars,
    })
}

/// Reads the frames of one stream one by one; each item is a frame or the first error,
/// after which the iteration ends.
pub struct FrameReader<R> {
    input: R,
    origin: String,
    expected: Option<ExpectedCount>,
    line: usize,
    frames: usize,
    done: bool,
    buf: String,
}

impl FrameReader<BufReader<File>> {
    /// Opens a file for reading frame by frame.
    pub fn open(
        path: impl AsRef<Path>,
        expected: Option<ExpectedCount>,
    ) -> Result<FrameReader<BufReader<File>>, XyzError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file = File::open(path).map_err(|e| XyzError::Read {
            path: name.clone(),
            reason: io_reason(&e),
        })?;
        Ok(FrameReader::new(BufReader::new(file), &name, expected))
    }
}

impl<R: BufRead> FrameReader<R> {
    /// Reads frames from `input`; `origin` names it in errors; every frame must have
    /// `expected` vertices, when given.
    pub fn new(input: R, origin: &str, expected: Option<ExpectedCount>) -> FrameReader<R> {
        FrameReader {
            input,
            origin: origin.to_string(),
            expected,
            line: 0,
            frames: 0,
            done: false,
            buf: String::new(),
        }
    }

    /// How many frames have been read so far.
    pub fn frames_read(&self) -> usize {
        self.frames
    }

    fn err(&self, line: usize, message: String) -> XyzError {
        XyzError::Parse {
            origin: self.origin.clone(),
            line,
            message,
        }
    }

    /// The next line without its line end, or None at the end of the input.
    fn next_line(&mut self) -> Result<Option<String>, XyzError> {
        self.buf.clear();
        match self.input.read_line(&mut self.buf) {
            Ok(0) => Ok(None),
            Ok(_) => {
                self.line += 1;
                Ok(Some(self.buf.trim_end_matches(['\n', '\r']).to_string()))
            }
            Err(e) => Err(self.err(self.line + 1, format!("cannot read: {}", io_reason(&e)))),
        }
    }

    fn read_frame(&mut self) -> Result<Option<Frame>, XyzError> {
        // Blank lines between frames and at the end are allowed.
        let count_line = loop {
            match self.next_line()? {
                None => return Ok(None),
                Some(l) if l.trim().is_empty() => continue,
                Some(l) => break l,
            }
        };
        let start = self.line;
        let n: usize = count_line.trim().parse().map_err(|_| {
            self.err(
                start,
                format!(
                    "expected the vertex count (an integer ≥ 0), found \"{}\"",
                    count_line.trim()
                ),
            )
        })?;
        if let Some(e) = &self.expected {
            if n != e.vertices {
                return Err(self.err(
                    start,
                    format!(
                        "expected {} vertices for {}, found {n}",
                        e.vertices, e.context
                    ),
                ));
            }
        }
        let truncated = |me: &Self, read: usize| {
            me.err(
                me.line + 1,
                format!(
                    "file ends after {read} of the {n}+2 lines of frame {} (from line {start})",
                    me.frames
                ),
            )
        };
        let comment = match self.next_line()? {
            Some(c) => c,
            None => return Err(truncated(self, 1)),
        };
        let pairs = parse_comment(&comment);
        let get = |key: &str| {
            pairs
                .iter()
                .find(|(k, _)| k.eq_ignore_ascii_case(key))
                .map(|(_, v)| v.as_str())
        };
        let layout = match get("Properties") {
            Some(spec) => parse_properties(spec).map_err(|m| self.err(start + 1, m))?,
            None => Layout::Plain,
        };
        let extended = layout != Layout::Plain;
        let time = match get("Time") {
            Some(t) => match t.parse::<f64>() {
                Ok(v) => Some(v),
                Err(_) if extended => {
                    return Err(self.err(start + 1, format!("Time=`{t}`: expected a number")))
                }
                Err(_) => None,
            },
            None => None,
        };
        let step = match get("Step") {
            Some(s) => match s.parse::<u64>() {
                Ok(v) => Some(v),
                Err(_) if extended => {
                    return Err(self.err(start + 1, format!("Step=`{s}`: expected an integer ≥ 0")))
                }
                Err(_) => None,
            },
            None => None,
        };

        // Never trust the count for an allocation: a corrupt file may claim 10^18.
        let cap = n.min(1 << 16);
        let mut species = Vec::with_capacity(cap);
        let mut positions = Vec::with_capacity(cap);
        let mut scalars: Vec<(String, Vec<f64>)> = match &layout {
            Layout::Extended { scalars, .. } => scalars
                .iter()
                .map(|(name, _)| (name.clone(), Vec::with_capacity(cap)))
                .collect(),
            Layout::Plain => Vec::new(),
        };
        for i in 0..n {
            let row = match self.next_line()? {
                Some(r) => r,
                None => return Err(truncated(self, 2 + i)),
            };
            let tokens: Vec<&str> = row.split_whitespace().collect();
            let line = self.line;
            let number = |col: usize| -> Result<f64, XyzError> {
                let t = tokens.get(col).copied().unwrap_or_default();
                match t.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(self.err(
                        line,
                        format!(
                            "expected a finite number in column {}, found \"{t}\"",
                            col + 1
                        ),
                    )),
                }
            };
            let (sp, pos) = match &layout {
                Layout::Plain => {
                    if tokens.len() < 4 {
                        return Err(self.err(
                            line,
                            format!(
                                "expected a vertex row `X x y z`, found {} columns",
                                tokens.len()
                            ),
                        ));
                    }
                    (Some(0), 1)
                }
                Layout::Extended {
                    columns,
                    species,
                    pos,
                    ..
                } => {
                    if tokens.len() != *columns {
                        return Err(self.err(
                            line,
                            format!(
                                "expected {columns} columns (from Properties), found {}",
                                tokens.len()
                            ),
                        ));
                    }
                    (*species, *pos)
                }
            };
            species.push(sp.map_or("X", |c| tokens[c]).to_string());
            positions.push([number(pos)?, number(pos + 1)?, number(pos + 2)?]);
            if let Layout::Extended { scalars: cols, .. } = &layout {
                for ((_, col), (_, values)) in cols.iter().zip(scalars.iter_mut()) {
                    let t = tokens[*col];
                    let v = t.parse::<f64>().map_err(|_| {
                        self.err(
                            line,
                            format!("expected a number in column {}, found \"{t}\"", col + 1),
                        )
                    })?;
                    values.push(v);
                }
            }
        }
        self.frames += 1;
        Ok(Some(Frame {
            comment,
            species,
            positions,
            scalars,
            time,
            step,
        }))
    }
}

impl<R: BufRead> Iterator for FrameReader<R> {
    type Item = Result<Frame, XyzError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.read_frame() {
            Ok(Some(f)) => Some(Ok(f)),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}

/// Reads one frame of a file: the first, the last, or number K (from 0). Every frame up
/// to the one returned is checked (for [`Which::Last`], every frame of the file).
pub fn read_frame(
    path: impl AsRef<Path>,
    which: Which,
    expected: Option<ExpectedCount>,
) -> Result<Frame, XyzError> {
    let path = path.as_ref();
    let reader = FrameReader::open(path, expected)?;
    select(reader, which)
}

/// [`read_frame`] on any stream.
pub fn select<R: BufRead>(mut reader: FrameReader<R>, which: Which) -> Result<Frame, XyzError> {
    let wanted = match which {
        Which::First => Some(0),
        Which::Index(k) => Some(k),
        Which::Last => None,
    };
    let mut last = None;
    for (i, frame) in reader.by_ref().enumerate() {
        let frame = frame?;
        if Some(i) == wanted {
            return Ok(frame);
        }
        last = Some(frame);
    }
    let count = reader.frames_read();
    let message = match (which, last) {
        (Which::Last, Some(frame)) => return Ok(frame),
        (_, None) => "no frame in the file".to_string(),
        (Which::Index(k), Some(_)) => format!(
            "frame {k} asked for, but the file has {count} frame{} (0 … {})",
            if count == 1 { "" } else { "s" },
            count - 1
        ),
        (_, Some(_)) => "no frame in the file".to_string(),
    };
    Err(XyzError::Missing {
        origin: reader.origin.clone(),
        message,
    })
}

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

/// Whether `e`, an error reading a frame of the file at `path` (of frames of `vertices`
/// vertices), is in its last frame, one the file ends before completing (a frame that a
/// run killed while writing it left cut short), rather than in the middle of the file.
pub fn is_cut_tail(e: &XyzError, path: &Path, vertices: usize) -> bool {
    let XyzError::Parse { line, .. } = e else {
        return false;
    };
    let Ok(f) = File::open(path) else {
        return false;
    };
    let mut lines = 0usize;
    let mut r = BufReader::new(f);
    let mut buf = Vec::new();
    while let Ok(n) = r.read_until(b'\n', &mut buf) {
        if n == 0 {
            break;
        }
        lines += 1;
        buf.clear();
    }
    line + vertices + 2 > lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn reader(text: &str, expected: Option<ExpectedCount>) -> FrameReader<Cursor<&[u8]>> {
        FrameReader::new(Cursor::new(text.as_bytes()), "frame.xyz", expected)
    }

    fn first_err(text: &str, expected: Option<ExpectedCount>) -> String {
        match reader(text, expected).find_map(Result::err) {
            Some(e) => e.to_string(),
            None => panic!("no error reading {text:?}"),
        }
    }

    /// A small pseudo-random lattice of awkward numbers.
    fn awkward(n: usize) -> (Vec<[f64; 3]>, Vec<f64>) {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Mantissa bits of all kinds, exponents from 1e-12 to 1e12, both signs.
            let m = (state >> 11) as f64 / (1u64 << 53) as f64;
            let e = ((state % 25) as i32) - 12;
            let s = if state & 1 == 0 { 1.0 } else { -1.0 };
            s * m * 10f64.powi(e)
        };
        let mut pos: Vec<[f64; 3]> = (0..n).map(|_| [next(), next(), next()]).collect();
        pos[0] = [-0.0, f64::MIN_POSITIVE, 5e-324];
        pos[1] = [0.1 + 0.2, f64::MAX, -f64::MAX];
        let s2 = (0..n).map(|_| next()).collect();
        (pos, s2)
    }

    #[test]
    fn full_precision_round_trips_bit_for_bit() {
        let (pos, s2) = awkward(200);
        let frame = FrameOut {
            positions: &pos,
            species: Species::All("C"),
            scalar: Some(("s2", &s2)),
            time: 0.1 + 0.2,
            step: 300,
        };
        let text = format_frame(&frame, Precision::Full).unwrap();
        let back = select(reader(&text, None), Which::First).unwrap();
        assert_eq!(back.positions.len(), pos.len());
        for (a, b) in back.positions.iter().zip(&pos) {
            for k in 0..3 {
                assert_eq!(a[k].to_bits(), b[k].to_bits(), "{a:?} vs {b:?}");
            }
        }
        let s2_back = back.scalar("s2").unwrap();
        assert!(s2_back
            .iter()
            .zip(&s2)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(back.time.unwrap().to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(back.step, Some(300));
        assert!(back.species.iter().all(|s| s == "C"));
    }

    #[test]
    fn compact_precision_rounds_to_its_decimals() {
        let pos = [[1.234_567_89, -0.000_000_4, 10.0]];
        let frame = FrameOut {
            positions: &pos,
            species: Species::All("C"),
            scalar: None,
            time: 2.0,
            step: 2000,
        };
        let text = format_frame(&frame, Precision::Decimals(6)).unwrap();
        assert_eq!(
            text,
            "1\nProperties=species:S:1:pos:R:3 Time=2.0 Step=2000 pbc=\"F F F\"\n\
             C 1.234568 -0.000000 10.000000\n"
        );
        let back = select(reader(&text, None), Which::Last).unwrap();
        assert_eq!(back.positions[0], [1.234568, -0.0, 10.0]);
    }

    #[test]
    fn comment_line_follows_the_extxyz_conventions() {
        let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let frame = FrameOut {
            positions: &pos,
            species: Species::PerVertex(&["B", "C"]),
            scalar: Some(("s2", &[0.0, -0.5])),
            time: 0.5,
            step: 500,
        };
        let text = format_frame(&frame, Precision::Full).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[1],
            "Properties=species:S:1:pos:R:3:s2:R:1 Time=0.5 Step=500 pbc=\"F F F\""
        );
        assert_eq!(lines[2], "B 0.0 0.0 0.0 0.0");
        assert_eq!(lines[3], "C 1.0 0.0 0.0 -0.5");
        let pairs = parse_comment(lines[1]);
        assert_eq!(
            pairs,
            vec![
                ("Properties".into(), "species:S:1:pos:R:3:s2:R:1".into()),
                ("Time".into(), "0.5".into()),
                ("Step".into(), "500".into()),
                ("pbc".into(), "F F F".into()),
            ]
        );
    }

    #[test]
    fn parses_ase_and_ovito_style_comments() {
        let c = r#"Lattice="10 0 0 0 10 0 0 0 10" Properties=species:S:1:pos:R:3 energy=-1.5 pbc="T T T" flag name="a \"q\" b" v = 3 arr=[1, 2]"#;
        let p = parse_comment(c);
        let get = |k: &str| p.iter().find(|(a, _)| a == k).map(|(_, v)| v.as_str());
        assert_eq!(get("Lattice"), Some("10 0 0 0 10 0 0 0 10"));
        assert_eq!(get("pbc"), Some("T T T"));
        assert_eq!(get("flag"), Some("T"));
        assert_eq!(get("name"), Some("a \"q\" b"));
        assert_eq!(get("v"), Some("3"));
        assert_eq!(get("arr"), Some("1, 2"));
        // Never panics on odd input.
        for odd in ["", "=", "a=\"open", "=x", "a= ", "\"", "x=[", "é=ü"] {
            let _ = parse_comment(odd);
        }
    }

    #[test]
    fn extended_columns_are_taken_from_properties() {
        // pos after two other columns, an integer column and a vector column to skip.
        let text = "2\nProperties=id:I:1:species:S:1:force:R:3:pos:R:3:s2:R:1 Time=1.5 Step=7\n\
                    1 Si 9 9 9 1.0 2.0 3.0 0.25\n\
                    2 O 9 9 9 4.0 5.0 6.0 -0.75\n";
        let f = select(reader(text, None), Which::First).unwrap();
        assert_eq!(f.positions, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(f.species, vec!["Si", "O"]);
        assert_eq!(f.scalar("s2"), Some(&[0.25, -0.75][..]));
        assert_eq!((f.time, f.step), (Some(1.5), Some(7)));
    }

    /// Output of ASE 3's `ase.io.write(..., format="extxyz")` for two atoms with a cell.
    #[test]
    fn reads_what_ase_writes() {
        let text = "2\n\
            Lattice=\"10.0 0.0 0.0 0.0 10.0 0.0 0.0 0.0 12.0\" \
            Properties=species:S:1:pos:R:3:s2:R:1 Time=1.5 Step=1500 pbc=\"F F T\"\n\
            C        0.10000000       0.20000000       0.30000000       0.25000000\n\
            O        1.50000000      -2.25000000       0.00100000      -0.50000000\n";
        let f = select(reader(text, None), Which::Last).unwrap();
        assert_eq!(f.positions, vec![[0.1, 0.2, 0.3], [1.5, -2.25, 0.001]]);
        assert_eq!(f.species, vec!["C", "O"]);
        assert_eq!(f.scalar("s2"), Some(&[0.25, -0.5][..]));
        assert_eq!((f.time, f.step), (Some(1.5), Some(1500)));
    }

    #[test]
    fn plain_xyz_reads() {
        let text = "2\nanything at all: Time=x\nC 1 2 3 extra\nN -1e-3 0 2.5\n";
        let f = select(reader(text, None), Which::First).unwrap();
        assert_eq!(f.positions, vec![[1.0, 2.0, 3.0], [-1e-3, 0.0, 2.5]]);
        assert_eq!(f.species, vec!["C", "N"]);
        assert_eq!((f.time, f.step), (None, None));
        assert!(f.scalars.is_empty());
    }

    fn frames(k: usize, n: usize) -> String {
        let mut s = String::new();
        for i in 0..k {
            let pos: Vec<[f64; 3]> = (0..n).map(|j| [i as f64, j as f64, 0.5]).collect();
            let f = FrameOut {
                positions: &pos,
                species: Species::All("C"),
                scalar: None,
                time: i as f64 * 0.5,
                step: i as u64 * 500,
            };
            s.push_str(&format_frame(&f, Precision::Decimals(6)).unwrap());
        }
        s
    }

    #[test]
    fn multi_frame_selection_and_lazy_iteration() {
        let text = frames(5, 3);
        let steps: Vec<u64> = reader(&text, None)
            .map(|f| f.unwrap().step.unwrap())
            .collect();
        assert_eq!(steps, vec![0, 500, 1000, 1500, 2000]);
        assert_eq!(
            select(reader(&text, None), Which::Last).unwrap().step,
            Some(2000)
        );
        assert_eq!(
            select(reader(&text, None), Which::Index(2)).unwrap().step,
            Some(1000)
        );
        assert_eq!(
            select(reader(&text, None), Which::First).unwrap().step,
            Some(0)
        );
        let e = select(reader(&text, None), Which::Index(5))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "frame.xyz: frame 5 asked for, but the file has 5 frames (0 … 4)"
        );
        let e = select(reader("", None), Which::Last)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "frame.xyz: no frame in the file");
        // Trailing blank lines are fine.
        let padded = format!("{text}\n\n  \n");
        assert_eq!(reader(&padded, None).count(), 5);
        // Frames are read one by one: an error in frame 3 comes after frames 0-2.
        let broken = text.replacen("C 3.000000 1.000000 0.500000", "C 3.000000 oops 0.5", 1);
        let results: Vec<_> = reader(&broken, None).collect();
        assert_eq!(results.len(), 4);
        assert!(results[..3].iter().all(Result::is_ok));
        assert_eq!(
            results[3].as_ref().unwrap_err().to_string(),
            "frame.xyz:19: expected a finite number in column 3, found \"oops\""
        );
    }

    #[test]
    fn errors_name_the_line() {
        let model = ModelParams::default();
        let e = first_err(&frames(1, 500), Some(ExpectedCount::for_model(&model)));
        assert_eq!(
            e,
            "frame.xyz:1: expected 533 vertices for P = 13, N = 20, found 500"
        );
        // The count of the second frame is checked as well.
        let two = format!("{}{}", frames(1, 533), frames(1, 532));
        let e = first_err(&two, Some(ExpectedCount::for_model(&model)));
        assert!(e.starts_with("frame.xyz:536: expected 533 vertices"), "{e}");

        let text = "3\nplain\nC 0 0 0\nC 1 0 0\nC 1 abc 0\n";
        assert_eq!(
            first_err(text, None),
            "frame.xyz:5: expected a finite number in column 3, found \"abc\""
        );
        let e = first_err("3\nplain\nC 0 0 nan\n", None);
        assert_eq!(
            e,
            "frame.xyz:3: expected a finite number in column 4, found \"nan\""
        );
        let e = first_err("3\nplain\nC 0 0 0\nC 1 0 0\n", None);
        assert_eq!(
            e,
            "frame.xyz:5: file ends after 4 of the 3+2 lines of frame 0 (from line 1)"
        );
        let e = first_err("3\n", None);
        assert_eq!(
            e,
            "frame.xyz:2: file ends after 1 of the 3+2 lines of frame 0 (from line 1)"
        );
        let e = first_err(&format!("{}2\nc\nC 0 0 0\n", frames(1, 1)), None);
        assert_eq!(
            e,
            "frame.xyz:7: file ends after 3 of the 2+2 lines of frame 1 (from line 4)"
        );
        let e = first_err("x3\nc\n", None);
        assert_eq!(
            e,
            "frame.xyz:1: expected the vertex count (an integer ≥ 0), found \"x3\""
        );
        let e = first_err("1\nc\nC 0 0\n", None);
        assert_eq!(
            e,
            "frame.xyz:3: expected a vertex row `X x y z`, found 3 columns"
        );
        let e = first_err("1\nProperties=species:S:1:pos:R:3\nC 0 0 0 7\n", None);
        assert_eq!(
            e,
            "frame.xyz:3: expected 4 columns (from Properties), found 5"
        );
        let e = first_err("1\nProperties=species:S:1\nC\n", None);
        assert_eq!(
            e,
            "frame.xyz:2: Properties=`species:S:1`: no pos:R:3 column"
        );
        let e = first_err("1\nProperties=species:S:1:pos:R\nC\n", None);
        assert!(
            e.starts_with("frame.xyz:2: Properties=`species:S:1:pos:R`: expected name:type:count"),
            "{e}"
        );
        let e = first_err("1\nProperties=pos:R:x\nC\n", None);
        assert!(
            e.contains("expected a column count ≥ 1 for `pos`, found `x`"),
            "{e}"
        );
        let e = first_err("1\nProperties=pos:R:3 Time=soon\n0 0 0\n", None);
        assert_eq!(e, "frame.xyz:2: Time=`soon`: expected a number");
        let e = first_err("1\nProperties=pos:R:3 Step=-1\n0 0 0\n", None);
        assert_eq!(e, "frame.xyz:2: Step=`-1`: expected an integer ≥ 0");
        let e = first_err("1\nProperties=pos:R:3:s2:R:1\n0 0 0 x\n", None);
        assert_eq!(e, "frame.xyz:3: expected a number in column 4, found \"x\"");
        // A huge claimed count is an error at the end of the file, not an allocation.
        let e = first_err("1000000000000000000\nc\nC 0 0 0\n", None);
        assert!(
            e.starts_with("frame.xyz:4: file ends after 3 of the 1000000000000000000+2"),
            "{e}"
        );
    }

    #[test]
    fn missing_and_binary_files() {
        let e = read_frame("/nonexistent/frame.xyz", Which::First, None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cannot read `/nonexistent/frame.xyz`: No such file or directory"
        );
        let bytes: &[u8] = b"1\nc\nC 0 \xff 0\n";
        let e = FrameReader::new(Cursor::new(bytes), "bin.xyz", None)
            .find_map(Result::err)
            .unwrap()
            .to_string();
        assert!(e.starts_with("bin.xyz:3: cannot read: "), "{e}");
    }

    #[test]
    fn writer_refuses_inconsistent_frames() {
        let pos = [[0.0; 3]; 2];
        let mut f = FrameOut {
            positions: &pos,
            species: Species::PerVertex(&["C"]),
            scalar: None,
            time: 0.0,
            step: 0,
        };
        let e = format_frame(&f, Precision::Full).unwrap_err().to_string();
        assert_eq!(e, "cannot write frame: 2 positions but 1 species");
        f.species = Species::All("C C");
        assert!(format_frame(&f, Precision::Full).is_err());
        f.species = Species::All("C");
        f.scalar = Some(("s2", &[1.0]));
        let e = format_frame(&f, Precision::Full).unwrap_err().to_string();
        assert_eq!(e, "cannot write frame: 2 positions but 1 values of `s2`");
        for bad in ["", "s 2", "2s", "pos", "a:b", "x=y"] {
            f.scalar = Some((bad, &[1.0, 2.0]));
            assert!(format_frame(&f, Precision::Full).is_err(), "{bad}");
        }
    }

    #[test]
    fn append_writer_and_single_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("traj.xyz");
        let pos = [[1.0, 2.0, 3.0]];
        for step in 0..3u64 {
            // Reopened each time, as a restarted run does.
            let mut w = XyzWriter::append(&path, Precision::Decimals(6)).unwrap();
            w.write_frame(&FrameOut {
                positions: &pos,
                species: Species::All("C"),
                scalar: None,
                time: step as f64,
                step,
            })
            .unwrap();
            // Flushed: readable at once, while the writer is still open.
            let n = FrameReader::open(&path, None).unwrap().count();
            assert_eq!(n, step as usize + 1);
        }
        let last = read_frame(
            &path,
            Which::Last,
            Some(ExpectedCount {
                vertices: 1,
                context: "one bead".into(),
            }),
        )
        .unwrap();
        assert_eq!(last.step, Some(2));
        // create() empties the file.
        let mut w = XyzWriter::create(&path, Precision::Full).unwrap();
        w.write_frame(&FrameOut {
            positions: &pos,
            species: Species::All("C"),
            scalar: None,
            time: 9.0,
            step: 9,
        })
        .unwrap();
        assert_eq!(FrameReader::open(&path, None).unwrap().count(), 1);

        let single = dir.path().join("final.xyz");
        let (big, s2) = awkward(50);
        let frame = FrameOut {
            positions: &big,
            species: Species::All("C"),
            scalar: Some(("s2", &s2)),
            time: 1.0,
            step: 1000,
        };
        write_single(&single, &frame).unwrap();
        write_single(&single, &frame).unwrap();
        let back = read_frame(&single, Which::Last, None).unwrap();
        assert!(back
            .positions
            .iter()
            .flatten()
            .zip(big.iter().flatten())
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(!dir.path().join("final.xyz.tmp").exists());
        let e = write_single(dir.path().join("no/such/dir/final.xyz"), &frame).unwrap_err();
        assert!(e.to_string().starts_with("cannot write `"), "{e}");
    }
}
