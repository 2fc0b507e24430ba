//! VTK XML output for ParaView and VisIt: one frame as PolyData (`.vtp`), a run as a
//! collection (`.pvd`) of frames with their times.
//!
//! A [`Frame`] holds the vertex positions, the triangles, and any number of named point
//! arrays (one value or vector per vertex, e.g. the hinge sine) and cell arrays (one per
//! triangle, e.g. the hinge sine and the 0/1 hinge state of the dimer the triangle belongs
//! to). [`write_vtp`] writes it; [`write_pvd`] writes the collection that lists the frame
//! files with their times, and [`Series`] does both for a run, frame after frame.
//!
//! Arrays are written either as ASCII text (readable, `{:e}` shortest round-trip
//! numbers) or inline base64 binary (little-endian, a UInt64 byte count before the data,
//! header and data encoded together as VTK's own readers and meshio expect), which is
//! exact for every value and about half the size. ASCII cannot carry NaN or infinity
//! through every reader, so in ASCII non-finite data values are an error; positions must
//! always be finite. Every file is written atomically (temporary name, then renamed).
//!
//! To add an array type, add a variant to [`Values`] with its VTK type name, its ASCII
//! formatting and its little-endian bytes in `Values::write_ascii` / `Values::bytes`.
//! To add cell kinds other than triangles (e.g. the centerline as a polyline), add a
//! `<Lines>` section: VTK orders cell data Verts, Lines, Strips, Polys, so the cell
//! arrays would then have to cover the lines first.

use std::fmt::Write as _;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Everything that can go wrong while writing VTK files.
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    /// The frame or collection is inconsistent.
    #[error("invalid VTK data: {0}")]
    Invalid(String),
    /// Writing or renaming a file failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
}

fn invalid<T>(msg: String) -> Result<T, VtkError> {
    Err(VtkError::Invalid(msg))
}

/// How data arrays are stored in a `.vtp` file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Whitespace-separated text.
    Ascii,
    /// Inline base64 of the raw little-endian bytes (exact, compact).
    #[default]
    Base64,
}

/// The values of one data array, flat (`components` values per point or cell).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Values<'a> {
    /// 64-bit floats.
    F64(&'a [f64]),
    /// 32-bit signed integers (e.g. a 0/1 state).
    I32(&'a [i32]),
    /// Bytes (e.g. a 0/1 state, compactly).
    U8(&'a [u8]),
}

impl Values<'_> {
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
            Values::U8(v) => v.len(),
        }
    }

    fn vtk_type(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::U8(_) => "UInt8",
        }
    }

    fn first_non_finite(&self) -> Option<usize> {
        match self {
            Values::F64(v) => v.iter().position(|x| !x.is_finite()),
            Values::I32(_) | Values::U8(_) => None,
        }
    }

    fn write_ascii(&self, out: &mut String) {
        match self {
            Values::F64(v) => write_rows(out, v.iter().map(|x| format!("{x:e}"))),
            Values::I32(v) => write_rows(out, v.iter().map(|x| x.to_string())),
            Values::U8(v) => write_rows(out, v.iter().map(|x| x.to_string())),
        }
    }

    fn bytes(&self) -> Vec<u8> {
        match self {
            Values::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::I32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::U8(v) => v.to_vec(),
        }
    }
}

/// A named data array attached to the points or the cells of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataArray<'a> {
    /// Array name as shown in ParaView; non-empty and unique among its kind.
    pub name: &'a str,
    /// Values per point or cell: 1 for scalars, 3 for vectors.
    pub components: usize,
    /// The values, `components × count` of them.
    pub values: Values<'a>,
}

impl<'a> DataArray<'a> {
    /// One float per point or cell.
    pub fn scalars(name: &'a str, values: &'a [f64]) -> Self {
        DataArray {
            name,
            components: 1,
            values: Values::F64(values),
        }
    }

    /// One integer per point or cell.
    pub fn integers(name: &'a str, values: &'a [i32]) -> Self {
        DataArray {
            name,
            components: 1,
            values: Values::I32(values),
        }
    }

    /// One 3-vector per point or cell (e.g. velocities or forces).
    pub fn vectors(name: &'a str, values: &'a [[f64; 3]]) -> Self {
        DataArray {
            name,
            components: 3,
            values: Values::F64(values.as_flattened()),
        }
    }
}

/// One frame: a triangulated surface with point and cell data.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame<'a> {
    /// Vertex positions.
    pub points: &'a [[f64; 3]],
    /// Triangles as vertex indices.
    pub triangles: &'a [[usize; 3]],
    /// Arrays with one entry per point.
    pub point_data: Vec<DataArray<'a>>,
    /// Arrays with one entry per triangle.
    pub cell_data: Vec<DataArray<'a>>,
}

fn write_rows(out: &mut String, items: impl Iterator<Item = String>) {
    // Twelve values a line keeps the files readable and diffable.
    for (i, item) in items.enumerate() {
        out.push_str(if i % 12 == 0 { "\n          " } else { " " });
        out.push_str(&item);
    }
    out.push_str("\n        ");
}

/// Escapes text for an XML attribute value in double quotes.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Appends one `<DataArray>` element.
fn data_array(
    out: &mut String,
    name: &str,
    components: usize,
    values: &Values,
    encoding: Encoding,
) -> Result<(), VtkError> {
    if encoding == Encoding::Ascii {
        if let Some(i) = values.first_non_finite() {
            return invalid(format!(
                "array `{name}` has a non-finite value at index {i}; ASCII cannot carry it \
                 (use the base64 encoding)"
            ));
        }
    }
    let format = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::Base64 => "binary",
    };
    // `write!` into a String cannot fail.
    let _ = write!(
        out,
        "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{components}\" format=\"{format}\">",
        values.vtk_type(),
        escape(name)
    );
    match encoding {
        Encoding::Ascii => values.write_ascii(out),
        Encoding::Base64 => {
            let data = values.bytes();
            let mut block = (data.len() as u64).to_le_bytes().to_vec();
            block.extend_from_slice(&data);
            out.push_str("\n          ");
            out.push_str(&base64(&block));
            out.push_str("\n        ");
        }
    }
    out.push_str("</DataArray>\n");
    Ok(())
}

fn check_arrays(kind: &str, arrays: &[DataArray], count: usize) -> Result<(), VtkError> {
    for (i, a) in arrays.iter().enumerate() {
        if a.name.is_empty() {
            return invalid(format!("{kind} array {i} has no name"));
        }
        if arrays[..i].iter().any(|b| b.name == a.name) {
            return invalid(format!("two {kind} arrays are named `{}`", a.name));
        }
        if a.components == 0 {
            return invalid(format!("{kind} array `{}` has zero components", a.name));
        }
        if Some(a.values.len()) != count.checked_mul(a.components) {
            return invalid(format!(
                "{kind} array `{}` has {} values, expected {count} × {}",
                a.name,
                a.values.len(),
                a.components
            ));
        }
    }
    Ok(())
}

/// The `.vtp` document of a frame.
pub fn vtp_string(frame: &Frame, encoding: Encoding) -> Result<String, VtkError> {
    let n = frame.points.len();
    if n == 0 {
        return invalid("a frame needs at least one point".into());
    }
    if let Some(i) = frame
        .points
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return invalid(format!(
            "point {i} has a non-finite position {:?}",
            frame.points[i]
        ));
    }
    if let Some(t) = frame
        .triangles
        .iter()
        .position(|t| t.iter().any(|&v| v >= n))
    {
        return invalid(format!(
            "triangle {t} {:?} refers to a point beyond the {n} given",
            frame.triangles[t]
        ));
    }
    check_arrays("point", &frame.point_data, n)?;
    check_arrays("cell", &frame.cell_data, frame.triangles.len())?;

    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    out.push_str("  <PolyData>\n");
    let _ = writeln!(
        out,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">",
        frame.triangles.len()
    );
    for (tag, arrays) in [
        ("PointData", &frame.point_data),
        ("CellData", &frame.cell_data),
    ] {
        if arrays.is_empty() {
            continue;
        }
        // Marks the first scalar array as the active one, so ParaView colours by it.
        let first_scalar = arrays.iter().find(|a| a.components == 1);
        match first_scalar {
            Some(a) => {
                let _ = writeln!(out, "      <{tag} Scalars=\"{}\">", escape(a.name));
            }
            None => {
                let _ = writeln!(out, "      <{tag}>");
            }
        }
        for a in arrays.iter() {
            data_array(&mut out, a.name, a.components, &a.values, encoding)?;
        }
        let _ = writeln!(out, "      </{tag}>");
    }
    out.push_str("      <Points>\n");
    data_array(
        &mut out,
        "Points",
        3,
        &Values::F64(frame.points.as_flattened()),
        encoding,
    )?;
    out.push_str("      </Points>\n");
    out.push_str("      <Polys>\n");
    let connectivity: Vec<i64> = frame
        .triangles
        .iter()
        .flat_map(|t| t.iter().map(|&v| v as i64))
        .collect();
    let offsets: Vec<i64> = (1..=frame.triangles.len() as i64).map(|k| 3 * k).collect();
    for (name, values) in [("connectivity", &connectivity), ("offsets", &offsets)] {
        int64_array(&mut out, name, values, encoding);
    }
    out.push_str("      </Polys>\n");
    out.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    Ok(out)
}

/// Appends an Int64 `<DataArray>` (cell connectivity and offsets).
fn int64_array(out: &mut String, name: &str, values: &[i64], encoding: Encoding) {
    let format = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::Base64 => "binary",
    };
    let _ = write!(
        out,
        "        <DataArray type=\"Int64\" Name=\"{name}\" format=\"{format}\">"
    );
    match encoding {
        Encoding::Ascii => write_rows(out, values.iter().map(|v| v.to_string())),
        Encoding::Base64 => {
            let mut block = ((values.len() * 8) as u64).to_le_bytes().to_vec();
            block.extend(values.iter().flat_map(|v| v.to_le_bytes()));
            out.push_str("\n          ");
            out.push_str(&base64(&block));
            out.push_str("\n        ");
        }
    }
    out.push_str("</DataArray>\n");
}

/// Writes a frame to `path` (conventionally ending in `.vtp`), atomically.
pub fn write_vtp(path: &Path, frame: &Frame, encoding: Encoding) -> Result<(), VtkError> {
    let text = vtp_string(frame, encoding)?;
    write_atomic(path, text.as_bytes())
}

/// One entry of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulation time of the frame (in τ).
    pub time: f64,
    /// The frame's file, as a path relative to the `.pvd` file.
    pub file: String,
}

/// The `.pvd` document listing the frames in the given order.
pub fn pvd_string(entries: &[PvdEntry]) -> Result<String, VtkError> {
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    out.push_str("  <Collection>\n");
    for (i, e) in entries.iter().enumerate() {
        if !e.time.is_finite() {
            return invalid(format!("collection entry {i} has a non-finite time"));
        }
        if e.file.is_empty() {
            return invalid(format!("collection entry {i} has no file"));
        }
        let _ = writeln!(
            out,
            "    <DataSet timestep=\"{:e}\" group=\"\" part=\"0\" file=\"{}\"/>",
            e.time,
            escape(&e.file)
        );
    }
    out.push_str("  </Collection>\n</VTKFile>\n");
    Ok(out)
}

/// Writes a `.pvd` collection to `path`, atomically.
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> Result<(), VtkError> {
    let text = pvd_string(entries)?;
    write_atomic(path, text.as_bytes())
}

/// A time series being written: frames `STEM_000000.vtp`, … in a directory, and on
/// [`Series::finish`] the collection `STEM.pvd` that lists them.
#[derive(Debug, Clone)]
pub struct Series {
    dir: PathBuf,
    stem: String,
    encoding: Encoding,
    entries: Vec<PvdEntry>,
}

impl Series {
    /// Starts a series in an existing directory.
    pub fn new(dir: &Path, stem: &str, encoding: Encoding) -> Result<Self, VtkError> {
        if stem.is_empty() || stem.contains(['/', '\\']) || stem.starts_with('.') {
            return invalid(format!("`{stem}` is not a plain file stem"));
        }
        if !dir.is_dir() {
            return invalid(format!("{} is not a directory", dir.display()));
        }
        Ok(Series {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            encoding,
            entries: Vec::new(),
        })
    }

    /// Writes the next frame, taken at `time`, and returns its path. Times must
    /// increase.
    pub fn write_frame(&mut self, time: f64, frame: &Frame) -> Result<PathBuf, VtkError> {
        if !time.is_finite() {
            return invalid(format!("frame time {time} is not finite"));
        }
        if let Some(last) = self.entries.last() {
            if time <= last.time {
                return invalid(format!(
                    "frame time {time} does not follow the previous {}",
                    last.time
                ));
            }
        }
        let file = format!("{}_{:06}.vtp", self.stem, self.entries.len());
        let path = self.dir.join(&file);
        write_vtp(&path, frame, self.encoding)?;
        self.entries.push(PvdEntry { time, file });
        Ok(path)
    }

    /// The frames written so far.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Writes `STEM.pvd` listing every frame written and returns its path. May be called
    /// again after more frames (it rewrites the collection).
    pub fn finish(&self) -> Result<PathBuf, VtkError> {
        let path = self.dir.join(format!("{}.pvd", self.stem));
        write_pvd(&path, &self.entries)?;
        Ok(path)
    }
}

/// Writes `bytes` to `path` through `path.tmp` and a rename. An error names `path`, and
/// leaves neither the temporary nor a partial `path` behind.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), VtkError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    fs::write(&tmp, bytes)
        .and_then(|()| fs::rename(&tmp, path))
        .map_err(|source| {
            let _ = fs::remove_file(&tmp);
            VtkError::Io {
                path: path.to_path_buf(),
                source,
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// A parsed XML element: name, attributes, text, children.
    #[derive(Debug, Default)]
    struct Element {
        name: String,
        attrs: HashMap<String, String>,
        text: String,
        children: Vec<Element>,
    }

    impl Element {
        fn find_all<'e>(&'e self, name: &str, out: &mut Vec<&'e Element>) {
            if self.name == name {
                out.push(self);
            }
            for c in &self.children {
                c.find_all(name, out);
            }
        }

        fn child(&self, name: &str) -> &Element {
            self.children
                .iter()
                .find(|c| c.name == name)
                .unwrap_or_else(|| panic!("no <{name}> in <{}>", self.name))
        }
    }

    fn unescape(s: &str) -> String {
        s.replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&apos;", "'")
            .replace("&amp;", "&")
    }

    /// A strict little parser for the XML subset we write: a declaration, elements
    /// with double-quoted attributes, text. Fails on any mismatch.
    fn parse(xml: &str) -> Result<Element, String> {
        let rest = xml.trim_start();
        let rest = rest
            .strip_prefix("<?xml version=\"1.0\"?>")
            .ok_or("missing declaration")?;
        let mut stack: Vec<Element> = vec![Element::default()];
        let mut s = rest;
        while !s.is_empty() {
            let lt = s.find('<').unwrap_or(s.len());
            let text = &s[..lt];
            if text.contains('>') || text.contains('&') && !text.contains(';') {
                return Err(format!("stray markup in text {text:?}"));
            }
            stack.last_mut().ok_or("empty stack")?.text.push_str(text);
            if lt == s.len() {
                break;
            }
            let gt = s[lt..].find('>').ok_or("unclosed tag")? + lt;
            let tag = &s[lt + 1..gt];
            s = &s[gt + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                let done = stack.pop().ok_or("unbalanced")?;
                if done.name != name.trim() {
                    return Err(format!("</{name}> closes <{}>", done.name));
                }
                stack
                    .last_mut()
                    .ok_or("closed the root")?
                    .children
                    .push(done);
                continue;
            }
            let (tag, self_closing) = match tag.strip_suffix('/') {
                Some(t) => (t, true),
                None => (tag, false),
            };
            let mut parts = tag.splitn(2, char::is_whitespace);
            let name = parts.next().ok_or("empty tag")?.to_string();
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric()) {
                return Err(format!("bad tag name {name:?}"));
            }
            let mut el = Element {
                name,
                ..Element::default()
            };
            let mut attrs = parts.next().unwrap_or("").trim();
            while !attrs.is_empty() {
                let eq = attrs
                    .find("=\"")
                    .ok_or(format!("bad attribute in {attrs:?}"))?;
                let key = attrs[..eq].trim().to_string();
                let after = &attrs[eq + 2..];
                let end = after.find('"').ok_or("unterminated attribute")?;
                let value = &after[..end];
                if value.contains('<') || key.is_empty() {
                    return Err(format!("bad attribute {key}={value:?}"));
                }
                if el.attrs.insert(key.clone(), unescape(value)).is_some() {
                    return Err(format!("duplicate attribute {key}"));
                }
                attrs = after[end + 1..].trim_start();
            }
            if self_closing {
                stack.last_mut().ok_or("empty stack")?.children.push(el);
            } else {
                stack.push(el);
            }
        }
        let mut root = stack.pop().ok_or("empty")?;
        if !stack.is_empty() || root.children.len() != 1 || !root.text.trim().is_empty() {
            return Err("not exactly one root element".into());
        }
        Ok(root.children.remove(0))
    }

    fn unbase64(s: &str) -> Vec<u8> {
        let value = |c: u8| match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("bad base64 {c}"),
        };
        let bytes: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
        assert_eq!(bytes.len() % 4, 0);
        let mut out = Vec::new();
        for q in bytes.chunks(4) {
            let pad = q.iter().filter(|&&c| c == b'=').count();
            let n = q
                .iter()
                .map(|&c| if c == b'=' { 0 } else { value(c) as u32 })
                .fold(0u32, |n, v| n << 6 | v);
            let three = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
            out.extend_from_slice(&three[..3 - pad]);
        }
        out
    }

    /// The numbers of a DataArray, as f64, whatever the encoding and type.
    fn numbers(el: &Element) -> Vec<f64> {
        let ty = el.attrs["type"].as_str();
        match el.attrs["format"].as_str() {
            "ascii" => el
                .text
                .split_whitespace()
                .map(|t| t.parse::<f64>().unwrap())
                .collect(),
            "binary" => {
                let raw = unbase64(el.text.trim());
                let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
                let data = &raw[8..];
                assert_eq!(len, data.len(), "header byte count");
                match ty {
                    "Float64" => data
                        .chunks(8)
                        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                        .collect(),
                    "Int64" => data
                        .chunks(8)
                        .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
                        .collect(),
                    "Int32" => data
                        .chunks(4)
                        .map(|c| i32::from_le_bytes(c.try_into().unwrap()) as f64)
                        .collect(),
                    "UInt8" => data.iter().map(|&b| b as f64).collect(),
                    other => panic!("type {other}"),
                }
            }
            other => panic!("format {other}"),
        }
    }

    fn arrays(root: &Element) -> HashMap<String, (&Element, Vec<f64>)> {
        let mut all = Vec::new();
        root.find_all("DataArray", &mut all);
        all.into_iter()
            .map(|e| (e.attrs["Name"].clone(), (e, numbers(e))))
            .collect()
    }

    struct Fixture {
        points: Vec<[f64; 3]>,
        triangles: Vec<[usize; 3]>,
        sine: Vec<f64>,
        cell_sine: Vec<f64>,
        state: Vec<i32>,
        velocity: Vec<[f64; 3]>,
    }

    fn fixture() -> Fixture {
        // A strip of 4 points and 2 triangles with awkward numbers.
        Fixture {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0 / 3.0, -2.5e-300, 1e300],
                [std::f64::consts::PI, 1.0, -0.0],
                [1.0, 1.0 + f64::EPSILON, 7.0],
            ],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
            sine: vec![0.1, -0.2, 0.3, 1e-17],
            cell_sine: vec![-0.45, 0.45],
            state: vec![1, 0],
            velocity: vec![
                [1.0, 2.0, 3.0],
                [4.0, 5.0, 6.0],
                [7.0, 8.0, 9.0],
                [0.5, 0.25, 0.125],
            ],
        }
    }

    fn frame(f: &Fixture) -> Frame<'_> {
        Frame {
            points: &f.points,
            triangles: &f.triangles,
            point_data: vec![
                DataArray::scalars("hinge sine", &f.sine),
                DataArray::vectors("velocity", &f.velocity),
            ],
            cell_data: vec![
                DataArray::scalars("hinge sine", &f.cell_sine),
                DataArray::integers("hinge state", &f.state),
            ],
        }
    }

    #[test]
    fn vtp_is_well_formed_and_round_trips() {
        let f = fixture();
        for encoding in [Encoding::Ascii, Encoding::Base64] {
            let xml = vtp_string(&frame(&f), encoding).unwrap();
            let root = parse(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
            assert_eq!(root.name, "VTKFile");
            assert_eq!(root.attrs["type"], "PolyData");
            let piece = root.child("PolyData").child("Piece");
            assert_eq!(piece.attrs["NumberOfPoints"], "4");
            assert_eq!(piece.attrs["NumberOfPolys"], "2");
            assert_eq!(piece.child("PointData").attrs["Scalars"], "hinge sine");
            let a = arrays(&root);
            let flat: Vec<f64> = f.points.iter().flatten().copied().collect();
            let points = &a["Points"].1;
            assert_eq!(points.len(), 12);
            for (x, y) in points.iter().zip(&flat) {
                assert_eq!(x.to_bits(), y.to_bits(), "{encoding:?}: {x} vs {y}");
            }
            assert_eq!(a["connectivity"].1, vec![0.0, 1.0, 2.0, 1.0, 3.0, 2.0]);
            assert_eq!(a["offsets"].1, vec![3.0, 6.0]);
            let velocity = &a["velocity"];
            assert_eq!(velocity.0.attrs["NumberOfComponents"], "3");
            assert_eq!(
                velocity.1,
                f.velocity.iter().flatten().copied().collect::<Vec<_>>()
            );
            // Point and cell arrays share a name; look them up in their sections.
            let cells = arrays(piece.child("CellData"));
            assert_eq!(cells["hinge sine"].1, f.cell_sine);
            assert_eq!(cells["hinge state"].1, vec![1.0, 0.0]);
            assert_eq!(cells["hinge state"].0.attrs["type"], "Int32");
            let points_data = arrays(piece.child("PointData"));
            assert_eq!(points_data["hinge sine"].1, f.sine);
        }
    }

    #[test]
    fn base64_matches_known_vectors() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        let all: Vec<u8> = (0..=255).collect();
        assert_eq!(unbase64(&base64(&all)), all);
    }

    #[test]
    fn names_are_escaped() {
        let f = fixture();
        let mut fr = frame(&f);
        fr.point_data[0].name = "a<b & \"c\"";
        let xml = vtp_string(&fr, Encoding::Ascii).unwrap();
        let root = parse(&xml).unwrap();
        assert!(arrays(&root).contains_key("a<b & \"c\""));
    }

    #[test]
    fn inconsistent_frames_are_errors() {
        let f = fixture();
        let base = frame(&f);
        let check =
            |fr: &Frame, enc| assert!(matches!(vtp_string(fr, enc), Err(VtkError::Invalid(_))));
        let bad_tri = [[0, 1, 4]];
        check(
            &Frame {
                triangles: &bad_tri,
                cell_data: vec![],
                ..base.clone()
            },
            Encoding::Base64,
        );
        check(
            &Frame {
                points: &[],
                ..base.clone()
            },
            Encoding::Base64,
        );
        let nan_points = [[f64::NAN, 0.0, 0.0]; 4];
        check(
            &Frame {
                points: &nan_points,
                ..base.clone()
            },
            Encoding::Base64,
        );
        let short = [0.0; 3];
        let mut fr = base.clone();
        fr.point_data.push(DataArray::scalars("short", &short));
        check(&fr, Encoding::Base64);
        let mut fr = base.clone();
        fr.cell_data
            .push(DataArray::integers("hinge state", &[0, 1]));
        check(&fr, Encoding::Base64);
        let mut fr = base.clone();
        fr.point_data[0].name = "";
        check(&fr, Encoding::Base64);
        // A NaN in the data: exact in base64, refused in ASCII.
        let nan = [0.0, f64::NAN, 0.0, 0.0];
        let mut fr = base.clone();
        fr.point_data[0] = DataArray::scalars("hinge sine", &nan);
        check(&fr, Encoding::Ascii);
        let xml = vtp_string(&fr, Encoding::Base64).unwrap();
        let root = parse(&xml).unwrap();
        let pd = arrays(root.child("PolyData").child("Piece").child("PointData"));
        assert!(pd["hinge sine"].1[1].is_nan());
    }

    #[test]
    fn series_writes_frames_and_collection() {
        let dir = tempfile::tempdir().unwrap();
        let f = fixture();
        let mut series = Series::new(dir.path(), "run", Encoding::Base64).unwrap();
        for t in [0.0, 0.5, 1.25] {
            series.write_frame(t, &frame(&f)).unwrap();
        }
        assert!(
            series.write_frame(1.0, &frame(&f)).is_err(),
            "time must increase"
        );
        let pvd = series.finish().unwrap();
        let root = parse(&fs::read_to_string(&pvd).unwrap()).unwrap();
        assert_eq!(root.attrs["type"], "Collection");
        let sets = &root.child("Collection").children;
        assert_eq!(sets.len(), 3);
        let times: Vec<f64> = sets
            .iter()
            .map(|d| d.attrs["timestep"].parse().unwrap())
            .collect();
        assert_eq!(times, vec![0.0, 0.5, 1.25]);
        for d in sets {
            let file = dir.path().join(&d.attrs["file"]);
            let xml = fs::read_to_string(&file).unwrap();
            parse(&xml).unwrap();
        }
        assert_eq!(sets[2].attrs["file"], "run_000002.vtp");
        // Exactly the three frames and the collection, no temporary files.
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 4);
        assert!(Series::new(dir.path(), "../x", Encoding::Ascii).is_err());
        assert!(Series::new(&dir.path().join("missing"), "x", Encoding::Ascii).is_err());
        assert!(pvd_string(&[PvdEntry {
            time: f64::NAN,
            file: "a.vtp".into()
        }])
        .is_err());
    }

    #[test]
    fn parser_rejects_broken_xml() {
        assert!(parse("<?xml version=\"1.0\"?>\n<a><b></a></b>").is_err());
        assert!(parse("<?xml version=\"1.0\"?>\n<a x=\"1></a>").is_err());
        assert!(parse("<?xml version=\"1.0\"?>\n<a></a><b/>").is_err());
        assert!(parse("<?xml version=\"1.0\"?>\n<a><b/></a>").is_ok());
    }
}
