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
//!
//! The modules: `comment` (the comment line's `key=value` pairs and `Properties=`),
//! `read` ([`FrameReader`], [`read_frame`]) and `write` ([`format_frame`],
//! [`XyzWriter`]).

mod comment;
mod read;
#[cfg(test)]
mod tests;
mod write;

pub use comment::parse_comment;
pub use read::{is_cut_tail, read_frame, select, FrameReader};
pub use write::{format_frame, write_single, FrameOut, Precision, Species, XyzWriter};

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
