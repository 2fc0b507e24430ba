//! `polytube render`, `polytube movie` and `polytube export-vtk` end to end on a short run: the PNG has the
//! requested size and shows the tube (decoded here, with a small inflater), and the VTK
//! series has the right frames, listed in the `.pvd`, with the lattice's vertex sets and
//! each triangle's hinge.

mod common;
use common::{ok, polytube, s};

use polytube_core::ground_state::{curved_minimum, is_curved};
use std::path::Path;

/// A short clamped run, P = 13, N = 3: 7 rings, 91 vertices, 4 frames (steps 0 … 300).
fn short_run(dir: &Path) {
    run_with(dir, &["dynamics.steps=300", "output.trajectory_every=100"]);
}

/// A clamped run of the wobble preset at N = 3 with the given `--set`s.
fn run_with(dir: &Path, sets: &[&str]) {
    let out = s(dir);
    let mut args = vec![
        "run",
        "--preset",
        "wobble",
        "--set",
        "model.N=3",
        "--out",
        &out,
    ];
    for kv in sets {
        args.extend(["--set", kv]);
    }
    ok(&polytube(&args));
}

// ---- a minimal PNG decoder (zlib inflate + row filters), for 8-bit RGB images ----

struct Bits<'a> {
    data: &'a [u8],
    pos: usize,
    bit: u32,
}

impl Bits<'_> {
    fn get(&mut self, n: u32) -> u32 {
        let mut v = 0;
        for i in 0..n {
            let byte = self.data[self.pos];
            v |= ((byte >> self.bit) as u32 & 1) << i;
            self.bit += 1;
            if self.bit == 8 {
                self.bit = 0;
                self.pos += 1;
            }
        }
        v
    }
}

/// A canonical Huffman code: (counts per length, symbols in code order).
struct Huffman {
    counts: [u16; 16],
    symbols: Vec<u16>,
}

impl Huffman {
    fn new(lengths: &[u8]) -> Huffman {
        let mut counts = [0u16; 16];
        for &l in lengths {
            counts[l as usize] += 1;
        }
        counts[0] = 0;
        let mut offs = [0u16; 16];
        for i in 1..16 {
            offs[i] = offs[i - 1] + counts[i - 1];
        }
        let mut symbols = vec![0; lengths.len()];
        for (sym, &l) in lengths.iter().enumerate() {
            if l != 0 {
                symbols[offs[l as usize] as usize] = sym as u16;
                offs[l as usize] += 1;
            }
        }
        Huffman { counts, symbols }
    }

    fn decode(&self, b: &mut Bits) -> u16 {
        let (mut code, mut first, mut index) = (0i32, 0i32, 0i32);
        for len in 1..16 {
            code |= b.get(1) as i32;
            let count = self.counts[len] as i32;
            if code - count < first {
                return self.symbols[(index + (code - first)) as usize];
            }
            index += count;
            first += count;
            first <<= 1;
            code <<= 1;
        }
        panic!("bad Huffman code");
    }
}

fn inflate(data: &[u8]) -> Vec<u8> {
    const LBASE: [u16; 29] = [
        3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115,
        131, 163, 195, 227, 258,
    ];
    const LEXT: [u8; 29] = [
        0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
    ];
    const DBASE: [u16; 30] = [
        1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537,
        2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577,
    ];
    const DEXT: [u8; 30] = [
        0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12,
        13, 13,
    ];
    let mut out = Vec::new();
    let mut b = Bits {
        data: &data[2..],
        pos: 0,
        bit: 0,
    };
    loop {
        let last = b.get(1);
        let kind = b.get(2);
        match kind {
            0 => {
                if b.bit != 0 {
                    b.bit = 0;
                    b.pos += 1;
                }
                let len = u16::from_le_bytes([b.data[b.pos], b.data[b.pos + 1]]) as usize;
                b.pos += 4;
                out.extend_from_slice(&b.data[b.pos..b.pos + len]);
                b.pos += len;
            }
            1 | 2 => {
                let (lit, dist) = if kind == 1 {
                    let mut l = [8u8; 288];
                    l[144..256].fill(9);
                    l[256..280].fill(7);
                    (Huffman::new(&l), Huffman::new(&[5u8; 30]))
                } else {
                    let hlit = b.get(5) as usize + 257;
                    let hdist = b.get(5) as usize + 1;
                    let hclen = b.get(4) as usize + 4;
                    const ORDER: [usize; 19] = [
                        16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15,
                    ];
                    let mut cl = [0u8; 19];
                    for &o in ORDER.iter().take(hclen) {
                        cl[o] = b.get(3) as u8;
                    }
                    let clh = Huffman::new(&cl);
                    let mut lengths = Vec::with_capacity(hlit + hdist);
                    while lengths.len() < hlit + hdist {
                        let sym = clh.decode(&mut b);
                        match sym {
                            0..=15 => lengths.push(sym as u8),
                            16 => {
                                let prev = *lengths.last().unwrap();
                                for _ in 0..3 + b.get(2) {
                                    lengths.push(prev);
                                }
                            }
                            17 => lengths.extend(std::iter::repeat_n(0, 3 + b.get(3) as usize)),
                            _ => lengths.extend(std::iter::repeat_n(0, 11 + b.get(7) as usize)),
                        }
                    }
                    (
                        Huffman::new(&lengths[..hlit]),
                        Huffman::new(&lengths[hlit..]),
                    )
                };
                loop {
                    let sym = lit.decode(&mut b) as usize;
                    if sym < 256 {
                        out.push(sym as u8);
                    } else if sym == 256 {
                        break;
                    } else {
                        let i = sym - 257;
                        let len = LBASE[i] as usize + b.get(LEXT[i] as u32) as usize;
                        let di = dist.decode(&mut b) as usize;
                        let d = DBASE[di] as usize + b.get(DEXT[di] as u32) as usize;
                        let start = out.len() - d;
                        for k in 0..len {
                            out.push(out[start + k]);
                        }
                    }
                }
            }
            _ => panic!("bad block type"),
        }
        if last == 1 {
            return out;
        }
    }
}

/// Decodes an 8-bit RGB or RGBA PNG into (width, height, RGB bytes).
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let (mut pos, mut w, mut h, mut channels) = (8, 0, 0, 0);
    let mut idat = Vec::new();
    let mut ended = false;
    while pos + 12 <= bytes.len() {
        let len = be(&bytes[pos..]) as usize;
        let kind = &bytes[pos + 4..pos + 8];
        let body = &bytes[pos + 8..pos + 8 + len];
        match kind {
            b"IHDR" => {
                w = be(body);
                h = be(&body[4..]);
                assert_eq!(body[8], 8, "bit depth");
                channels = match body[9] {
                    2 => 3,
                    6 => 4,
                    c => panic!("colour type {c}"),
                };
                assert_eq!(body[12], 0, "interlaced");
            }
            b"IDAT" => idat.extend_from_slice(body),
            b"IEND" => ended = true,
            _ => {}
        }
        pos += 12 + len;
    }
    assert!(ended, "no IEND");
    let raw = inflate(&idat);
    let stride = w as usize * channels;
    assert_eq!(raw.len(), h as usize * (stride + 1), "decoded size");
    let mut img = vec![0u8; h as usize * stride];
    for y in 0..h as usize {
        let filter = raw[y * (stride + 1)];
        for x in 0..stride {
            let v = raw[y * (stride + 1) + 1 + x];
            let a = if x >= channels {
                img[y * stride + x - channels]
            } else {
                0
            };
            let up = if y > 0 { img[(y - 1) * stride + x] } else { 0 };
            let c = if x >= channels && y > 0 {
                img[(y - 1) * stride + x - channels]
            } else {
                0
            };
            let pred = match filter {
                0 => 0,
                1 => a,
                2 => up,
                3 => ((a as u16 + up as u16) / 2) as u8,
                4 => {
                    let p = a as i16 + up as i16 - c as i16;
                    let (pa, pb, pc) = (
                        (p - a as i16).abs(),
                        (p - up as i16).abs(),
                        (p - c as i16).abs(),
                    );
                    if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        up
                    } else {
                        c
                    }
                }
                f => panic!("filter {f}"),
            };
            img[y * stride + x] = v.wrapping_add(pred);
        }
    }
    let rgb = img
        .chunks(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (w, h, rgb)
}

#[test]
fn render_draws_the_tube_at_the_requested_size() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    short_run(&run);
    let png = d.path().join("tube.png");
    // The model comes from the run directory's config.toml.
    let out = ok(&polytube(&[
        "render",
        &s(&run.join("trajectory.xyz")),
        "--out",
        &s(&png),
        "--width",
        "320",
        "--height",
        "400",
        "--frame",
        "2",
    ]));
    assert!(out.contains("320×400"), "{out}");
    let (w, h, rgb) = decode_png(&std::fs::read(&png).unwrap());
    assert_eq!((w, h), (320, 400));
    // Tube pixels: the middle column of the drawing area (left of the colour bar) crosses
    // the tube from top to bottom, and the tube is neither white nor a single colour.
    let px = |x: u32, y: u32| {
        let i = 3 * (y * w + x) as usize;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    let non_white = (0..w)
        .flat_map(|x| (0..h).map(move |y| (x, y)))
        .filter(|&(x, y)| px(x, y).iter().any(|&c| c < 235))
        .count();
    let frac = non_white as f64 / (w * h) as f64;
    assert!(frac > 0.05 && frac < 0.8, "non-white fraction {frac}");
    // The clamped base is dark grey near the bottom of the tube.
    let dark_low = (0..w)
        .flat_map(|x| (h / 2..h).map(move |y| (x, y)))
        .filter(|&(x, y)| px(x, y).iter().all(|&c| c < 110))
        .count();
    assert!(
        dark_low > 50,
        "no clamped base drawn ({dark_low} dark pixels)"
    );

    // A frame of another model: a vertex count that does not match is one line, status 2.
    let o = polytube(&[
        "render",
        &s(&run.join("final.xyz")),
        "--out",
        &s(&d.path().join("x.png")),
        "--set",
        "model.N=4",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&o.stderr).lines().count(), 1);
    let o = polytube(&[
        "render",
        &s(&run.join("final.xyz")),
        "--out",
        &s(&d.path().join("x.png")),
        "--zoom",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// The value of attribute `name` in the first tag of `xml` that has it.
fn attr<'a>(xml: &'a str, name: &str) -> &'a str {
    let key = format!("{name}=\"");
    let start = xml.find(&key).unwrap_or_else(|| panic!("no {name}")) + key.len();
    &xml[start..start + xml[start..].find('"').unwrap()]
}

/// The whitespace-separated values of the `DataArray` named `name` in `section`.
fn array_values(xml: &str, section: &str, name: &str) -> Vec<f64> {
    let sec = &xml[xml.find(&format!("<{section}")).unwrap()..];
    let sec = &sec[..sec.find(&format!("</{section}>")).unwrap()];
    let tag = format!("Name=\"{name}\"");
    let at = sec
        .find(&tag)
        .unwrap_or_else(|| panic!("no {name} in {section}"));
    let body = &sec[at..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
    body.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn export_vtk_writes_the_series() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    short_run(&run);
    let out_dir = d.path().join("vtk");
    let out = ok(&polytube(&[
        "export-vtk",
        &s(&run),
        "--out",
        &s(&out_dir),
        "--every",
        "2",
        "--ascii",
    ]));
    assert!(out.contains("2 frames"), "{out}");
    let mut vtp: Vec<String> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".vtp"))
        .collect();
    vtp.sort();
    assert_eq!(vtp, ["trajectory_000000.vtp", "trajectory_000001.vtp"]);
    let pvd = std::fs::read_to_string(out_dir.join("trajectory.pvd")).unwrap();
    for f in &vtp {
        assert!(pvd.contains(&format!("file=\"{f}\"")), "{pvd}");
    }
    // Frames 0 and 2 of the trajectory: t = 0 and 0.2 τ.
    assert!(
        pvd.contains("timestep=\"0e0\"") && pvd.contains("timestep=\"2e-1\""),
        "{pvd}"
    );
    let (vertices, triangles) = (7 * 13, 4 * 3 * 13);
    let config = polytube_io::config::RunConfig::from_file(run.join("config.toml")).unwrap();
    let ff = polytube_core::ForceField::new(&config.model).unwrap();
    let lattice = ff.lattice();
    let sc = curved_minimum(config.model.a, config.model.b, config.model.c);
    for f in &vtp {
        let xml = std::fs::read_to_string(out_dir.join(f)).unwrap();
        assert_eq!(attr(&xml, "NumberOfPoints"), vertices.to_string());
        assert_eq!(attr(&xml, "NumberOfPolys"), triangles.to_string());
        assert_eq!(array_values(&xml, "PointData", "s2").len(), vertices);
        let clamped = array_values(&xml, "PointData", "clamped");
        assert_eq!(clamped.iter().sum::<f64>(), 2.0 * 13.0, "two clamped rings");
        let cs = array_values(&xml, "CellData", "s2");
        let state = array_values(&xml, "CellData", "curved");
        assert_eq!((cs.len(), state.len()), (triangles, triangles));
        assert!(state.iter().all(|&v| v == 0.0 || v == 1.0));
        // Every vertex set comes from the lattice's tables: the clamped vertices are those
        // of rings 0 and 1, the triangles the display triangles, and each triangle carries
        // the sine and state of its square's hinge, computed again from the points.
        let points = array_values(&xml, "Points", "Points");
        assert_eq!(points.len(), 3 * vertices);
        let x: Vec<[f64; 3]> = points.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let mut want_clamped = vec![0.0; vertices];
        for k in 0..2 {
            for &v in lattice.ring(k) {
                want_clamped[v as usize] = 1.0;
            }
        }
        assert_eq!(clamped, want_clamped);
        let connectivity = array_values(&xml, "Polys", "connectivity");
        let display: Vec<f64> = lattice
            .display_triangles()
            .iter()
            .flatten()
            .map(|&v| v as f64)
            .collect();
        assert_eq!(connectivity, display);
        let hs = ff.hinge_sines(&x);
        for (t, &h) in lattice.display_triangle_hinges().iter().enumerate() {
            assert_eq!(cs[t], hs[h], "triangle {t}");
            assert_eq!(state[t], f64::from(u8::from(is_curved(hs[h], sc))));
        }
    }
    // Not a run directory: one line, status 2.
    let o = polytube(&["export-vtk", &s(d.path())]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr).lines().count(), 1);
}

/// Dark pixels (every channel below 110) of the lower half of an image.
fn dark_lower_half(w: u32, h: u32, rgb: &[u8]) -> std::collections::BTreeSet<(u32, u32)> {
    (0..w)
        .flat_map(|x| (h / 2..h).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let i = 3 * (y * w + x) as usize;
            rgb[i..i + 3].iter().all(|&c| c < 110)
        })
        .collect()
}

#[test]
fn movie_draws_the_chosen_frames_with_one_framing() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    // A hot run from the straight cylinder, so that the tube's outline changes.
    run_with(
        &run,
        &[
            "dynamics.T=30",
            "dynamics.steps=3000",
            "output.trajectory_every=1000",
            "dynamics.initial=\"cylinder\"",
        ],
    );
    let traj = run.join("trajectory.xyz");
    let out = d.path().join("movie");
    // Frames 0 … 3, every 3rd → frames 0 (the straight cylinder) and 3.
    let text = ok(&polytube(&[
        "movie",
        &s(&traj),
        "--out",
        &s(&out),
        "--first",
        "0",
        "--every",
        "3",
        "--width",
        "200",
        "--height",
        "300",
    ]));
    assert!(
        text.contains("2 pictures") && text.contains("frames 0 … 3"),
        "{text}"
    );
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["frame-00000.png", "frame-00001.png"]);
    let pics: Vec<(u32, u32, Vec<u8>)> = names
        .iter()
        .map(|n| decode_png(&std::fs::read(out.join(n)).unwrap()))
        .collect();
    for (w, h, _) in &pics {
        assert_eq!((*w, *h), (200, 300));
    }
    assert_ne!(pics[0].2, pics[1].2, "the frames differ");
    // One camera and framing: the clamped base, which does not move, is drawn on the same
    // pixels in both pictures (the dark pixels of the lower half also hold edges of the
    // moving rings above it: 0.90 here, against 0.50 when each picture is framed alone).
    let (a, b) = (
        dark_lower_half(200, 300, &pics[0].2),
        dark_lower_half(200, 300, &pics[1].2),
    );
    assert!(a.len() > 30, "{} dark pixels", a.len());
    let common = a.intersection(&b).count() as f64;
    let union = a.union(&b).count() as f64;
    assert!(common / union > 0.8, "base overlap {}", common / union);

    // Without --every, --count pictures spread over the whole trajectory: 2 of frames
    // 0 … 3 are frames 0 and 2, not the first two.
    let spread = d.path().join("spread");
    let text = ok(&polytube(&[
        "movie",
        &s(&traj),
        "--out",
        &s(&spread),
        "--count",
        "2",
        "--width",
        "100",
        "--height",
        "150",
    ]));
    assert!(
        text.contains("2 pictures") && text.contains("frames 0 … 2"),
        "{text}"
    );
    assert!(!text.contains("--count to draw more"), "{text}");

    // Bad input: one line, status 2, nothing half-written.
    for args in [
        vec!["--every", "0"],
        vec!["--count", "0"],
        vec!["--first", "10"],
    ] {
        let bad = d.path().join("bad");
        let mut all = vec!["movie", "--out"];
        let bad_s = s(&bad);
        let traj_s = s(&traj);
        all.push(&bad_s);
        all.push(&traj_s);
        all.extend(args.iter().copied());
        let o = polytube(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!bad.exists(), "{args:?} created the output folder");
    }
    let file = d.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = polytube(&["movie", &s(&traj), "--out", &s(&file)]);
    assert_eq!(o.status.code(), Some(2));
}
