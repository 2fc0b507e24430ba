//! Tables of numbers as CSV files: a header line and rows, written atomically, numbers at
//! full precision (the shortest text that reads back to the same f64).

use crate::fsio::write_atomic;
use anyhow::Result;
use std::path::Path;

/// Writes a CSV file atomically: a header line and rows of numbers or strings.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<()> {
    let mut text = header.join(",");
    text.push('\n');
    for r in rows {
        text.push_str(&r.join(","));
        text.push('\n');
    }
    write_atomic(path, text.as_bytes())
}

/// A number for CSV and JSON: full precision, `nan` written as empty.
pub fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        String::new()
    }
}
