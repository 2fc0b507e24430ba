//! Reading and writing XYZ: layouts, errors with their lines, round trips.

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
