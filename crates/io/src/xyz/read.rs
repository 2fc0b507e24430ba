//! Reading frames one by one from any stream, checking every line.

use super::comment::{parse_comment, parse_properties, Layout};
use super::{io_reason, ExpectedCount, Frame, Which, XyzError};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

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
