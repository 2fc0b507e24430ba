use super::*;
use polytube_core::lattice::EdgeKind;
use polytube_core::{Diagonals, Lattice, ModelParams};
use std::f64::consts::PI;

/// The reference cylinder of P columns and N sections (2N + 1 rings): its positions and
/// the triangles of the uniform split (every square split rising).
fn cylinder(p: usize, n: usize) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let lattice = Lattice::of_model(&ModelParams {
        p,
        n,
        diagonals: Diagonals::Uniform,
        ..ModelParams::default()
    });
    (lattice.reference.clone(), lattice.display_triangles())
}

fn plain(width: u32, height: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        view: View {
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
            zoom: 1.0,
        },
        legend: false,
        draw_edges: false,
        specular: 0.0,
        supersample: 1,
        ..RenderOptions::default()
    }
}

fn is_background(c: Rgb) -> bool {
    c == [255, 255, 255]
}

#[test]
fn cylinder_fills_a_symmetric_box() {
    let (pos, tris) = cylinder(13, 4);
    let scalar = vec![0.0; pos.len()];
    let scene = Scene {
        positions: &pos,
        triangles: &tris,
        scalar: &scalar,
        ..Scene::default()
    };
    let img = render(&scene, &plain(400, 400)).unwrap();
    assert_eq!(
        (img.width, img.height, img.data.len()),
        (400, 400, 400 * 400 * 3)
    );
    // The tube covers the centre, not the corners.
    assert!(!is_background(img.pixel(200, 200).unwrap()));
    assert!(is_background(img.pixel(2, 2).unwrap()));
    // Seen along +X at elevation 0 the tube is mirror symmetric left to right: the
    // covered pixels of every row are mirror images.
    let mut asym = 0;
    let mut covered = 0;
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (u32::MAX, 0, u32::MAX, 0);
    for y in 0..400 {
        for x in 0..400 {
            let here = !is_background(img.pixel(x, y).unwrap());
            let mirror = !is_background(img.pixel(399 - x, y).unwrap());
            if here {
                covered += 1;
                (xmin, xmax, ymin, ymax) = (xmin.min(x), xmax.max(x), ymin.min(y), ymax.max(y));
            }
            if here != mirror {
                asym += 1;
            }
        }
    }
    assert!(asym * 1000 <= covered, "{asym} asymmetric of {covered}");
    // The covered box has the tube's projected aspect: height 8, width 2R·max sin θ.
    let r = 1.0 / (2.0 * (PI / 13.0).sin());
    let half_width = (0..13)
        .map(|j| r * (2.0 * PI * j as f64 / 13.0).sin())
        .fold(0.0f64, f64::max);
    let expected = 8.0 / (2.0 * half_width);
    let got = (ymax - ymin + 1) as f64 / (xmax - xmin + 1) as f64;
    assert!(
        (got / expected - 1.0).abs() < 0.02,
        "aspect {got} vs {expected}"
    );
    // And it fills the box nearly completely (a projected cylinder is a rectangle).
    let box_area = ((xmax - xmin + 1) * (ymax - ymin + 1)) as f64;
    assert!(covered as f64 > 0.98 * box_area);
}

#[test]
fn colours_follow_the_scalar_and_clamping() {
    let (pos, tris) = cylinder(13, 4);
    // Upper half red (s2 = +1), lower half blue (−1), rings 0 and 1 (z < 2) clamped.
    let scalar: Vec<f64> = pos
        .iter()
        .map(|x| if x[2] >= 4.0 { 1.0 } else { -1.0 })
        .collect();
    let clamped: Vec<usize> = (0..pos.len()).filter(|&i| pos[i][2] < 2.0).collect();
    let scene = Scene {
        positions: &pos,
        triangles: &tris,
        scalar: &scalar,
        clamped: &clamped,
        ..Scene::default()
    };
    let img = render(&scene, &plain(300, 600)).unwrap();
    // Find the tube's vertical extent along the centre column.
    let col: Vec<Rgb> = (0..600).map(|y| img.pixel(150, y).unwrap()).collect();
    let top = col.iter().position(|c| !is_background(*c)).unwrap() as f64;
    let bottom = col.iter().rposition(|c| !is_background(*c)).unwrap() as f64;
    let at = |z: f64| col[(bottom - z / 8.0 * (bottom - top)).round() as usize];
    let red = at(7.0);
    let blue = at(2.5);
    let grey = at(0.5);
    assert!(red[0] > red[2] + 60, "{red:?}");
    assert!(blue[2] > blue[0] + 60, "{blue:?}");
    let spread = grey.iter().max().unwrap() - grey.iter().min().unwrap();
    assert!(spread < 10 && grey[0] < 120, "{grey:?}");
}

#[test]
fn z_buffer_keeps_the_nearest_surface() {
    // Two squares facing the camera (+X), the nearer one (x = 1) red, drawn first or last.
    let pos = vec![
        [0.0, -1.0, -1.0],
        [0.0, 1.0, -1.0],
        [0.0, 1.0, 1.0],
        [0.0, -1.0, 1.0],
        [1.0, -0.5, -0.5],
        [1.0, 0.5, -0.5],
        [1.0, 0.5, 0.5],
        [1.0, -0.5, 0.5],
    ];
    let scalar = vec![-1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0];
    for far_first in [true, false] {
        let far = [[0, 1, 2], [0, 2, 3]];
        let near = [[4, 5, 6], [4, 6, 7]];
        let tris: Vec<[usize; 3]> = if far_first {
            far.iter().chain(&near).copied().collect()
        } else {
            near.iter().chain(&far).copied().collect()
        };
        let scene = Scene {
            positions: &pos,
            triangles: &tris,
            scalar: &scalar,
            ..Scene::default()
        };
        let img = render(&scene, &plain(200, 200)).unwrap();
        let c = img.pixel(100, 100).unwrap();
        assert!(c[0] > c[2] + 60, "centre should be red, got {c:?}");
        let c = img.pixel(100, 30).unwrap();
        assert!(c[2] > c[0] + 60, "rim should be blue, got {c:?}");
    }
}

#[test]
fn hidden_edges_stay_hidden() {
    let (pos, tris) = cylinder(13, 4);
    let scene = Scene {
        positions: &pos,
        triangles: &tris,
        ..Scene::default()
    };
    let without = render(&scene, &plain(300, 300)).unwrap();
    let opts = RenderOptions {
        draw_edges: true,
        edge_width: 1.5,
        ..plain(300, 300)
    };
    let with = render(&scene, &opts).unwrap();
    let darker = without
        .data
        .iter()
        .zip(&with.data)
        .filter(|(a, b)| (**b as i32) + 20 < **a as i32)
        .count()
        / 3;
    assert!(darker > 500, "edges should show, {darker} darker pixels");
    // Seen from 30° above, the back half of the tube is hidden by the front (except
    // where the open top shows the inside): far fewer edge pixels than the same edges
    // drawn with no surface to hide them.
    let top = RenderOptions {
        view: View {
            azimuth_deg: 0.0,
            elevation_deg: 30.0,
            zoom: 1.0,
        },
        ..opts
    };
    let shaded = render(&scene, &top).unwrap();
    let edges_only = {
        let mut c = Canvas::new(300, 300, [255, 255, 255]);
        let layout = Layout::new(&top, false);
        let cam = place_camera(&scene, &top, &layout);
        let p: Vec<_> = pos.iter().map(|v| cam.project(*v)).collect();
        for t in &tris {
            for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                c.line(p[u], p[v], 0.75, f64::INFINITY, [40.0; 3], 1.0);
            }
        }
        c.downsample(1)
    };
    let dark = |img: &RgbImage| {
        img.data
            .chunks(3)
            .filter(|c| c.iter().all(|v| *v < 90))
            .count()
    };
    assert!(
        dark(&shaded) < dark(&edges_only) * 3 / 4,
        "{} vs {}",
        dark(&shaded),
        dark(&edges_only)
    );
}

#[test]
fn writes_a_png_of_the_right_size() {
    let (pos, tris) = cylinder(13, 4);
    let scalar: Vec<f64> = (0..pos.len())
        .map(|i| ((i % 13) as f64 - 6.0) / 6.0)
        .collect();
    let centerline: Vec<[f64; 3]> = (0..9).map(|k| [0.0, 0.0, k as f64]).collect();
    let scene = Scene {
        positions: &pos,
        triangles: &tris,
        scalar: &scalar,
        centerline: &centerline,
        ..Scene::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tube.png");
    let opts = RenderOptions {
        width: 320,
        height: 240,
        title: "reference cylinder".into(),
        ..RenderOptions::default()
    };
    render_png(&scene, &opts, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(plot::png_dimensions(&bytes).unwrap(), (320, 240));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn colour_bar_ticks() {
    assert_eq!(format_tick(0.35, 0.35), "0.35");
    assert_eq!(format_tick(-0.175, 0.35), "−0.175");
    assert_eq!(format_tick(-0.0, 0.35), "0");
    assert_eq!(format_tick(20.0, 40.0), "20");
}

#[test]
fn bad_input_is_an_error() {
    let (pos, tris) = cylinder(5, 1);
    let ok = Scene {
        positions: &pos,
        triangles: &tris,
        ..Scene::default()
    };
    let o = plain(64, 64);
    assert!(render(&ok, &o).is_ok());
    let bad_tri = [[0, 1, 99]];
    let s = Scene {
        triangles: &bad_tri,
        ..ok
    };
    assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
    let mut nan = pos.clone();
    nan[3][1] = f64::NAN;
    let s = Scene {
        positions: &nan,
        ..ok
    };
    assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
    let short = [1.0, 2.0];
    let s = Scene {
        scalar: &short,
        ..ok
    };
    assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
    let s = Scene {
        clamped: &[1000],
        ..ok
    };
    assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
    let s = Scene {
        edges: &[[0, 1000]],
        ..ok
    };
    assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
    let s = Scene {
        triangles: &[],
        ..ok
    };
    assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
    for bad in [
        RenderOptions {
            width: 0,
            ..o.clone()
        },
        RenderOptions {
            supersample: 0,
            ..o.clone()
        },
        RenderOptions {
            width: 16000,
            height: 16000,
            supersample: 4,
            ..o.clone()
        },
        RenderOptions {
            color_range: Some(0.0),
            ..o.clone()
        },
        RenderOptions {
            light: [0.0; 3],
            ..o.clone()
        },
        RenderOptions {
            view: View {
                zoom: -1.0,
                ..o.view
            },
            ..o.clone()
        },
        RenderOptions {
            view: View {
                elevation_deg: 91.0,
                ..o.view
            },
            ..o.clone()
        },
        RenderOptions {
            framing: Framing::Fixed {
                center: [0.0; 3],
                half_height: 0.0,
            },
            ..o.clone()
        },
    ] {
        assert!(
            matches!(render(&ok, &bad), Err(RenderError::Options(_))),
            "{bad:?}"
        );
    }
    // Degenerate triangles (all vertices at one point) draw nothing but do not fail.
    let same = vec![[1.0, 1.0, 1.0]; 3];
    let s = Scene {
        positions: &same,
        triangles: &[[0, 1, 2]],
        ..ok
    };
    assert!(render(&s, &o).is_ok());
}

#[test]
fn fixed_framing_is_independent_of_the_data() {
    let (pos, tris) = cylinder(13, 4);
    let opts = RenderOptions {
        framing: Framing::Fixed {
            center: [0.0, 0.0, 4.0],
            half_height: 10.0,
        },
        ..plain(200, 200)
    };
    let short: Vec<[usize; 3]> = tris[..13 * 2].to_vec();
    let a = render(
        &Scene {
            positions: &pos,
            triangles: &tris,
            ..Scene::default()
        },
        &opts,
    )
    .unwrap();
    let b = render(
        &Scene {
            positions: &pos,
            triangles: &short,
            ..Scene::default()
        },
        &opts,
    )
    .unwrap();
    // The bottom ring row (z = 0 … 1) lands on the same pixels in both images.
    let (cam_y0, cam_y1) = (100.0 + 4.0 * 10.0, 100.0 + 3.0 * 10.0);
    let y = (0.5 * (cam_y0 + cam_y1)) as u32;
    assert_eq!(a.pixel(100, y), b.pixel(100, y));
    assert!(!is_background(a.pixel(100, y).unwrap()));
    // Half height 10 over 100 pixels: the tube (8 tall) spans about 80 pixels.
    let rows = (0..200)
        .filter(|&y| !is_background(a.pixel(100, y).unwrap()))
        .count();
    assert!((78..=82).contains(&rows), "{rows}");
}

/// A drawing of a lattice frame takes its vertex sets from the lattice: the clamped
/// vertices are those of the first rings, `ring(k)`, the centerline is each ring's mean,
/// and the triangles are the lattice's display triangles.
#[test]
fn a_lattice_drawing_takes_its_rings_from_the_lattice() {
    for (p, n, clamp) in [(5, 2, 2), (13, 3, 1), (7, 1, 0)] {
        let model = ModelParams {
            p,
            n,
            ..ModelParams::default()
        };
        let ff = polytube_core::ForceField::new(&model).unwrap();
        let lattice = ff.lattice();
        // A bent, twisted frame: every vertex moved by its own amount.
        let x: Vec<[f64; 3]> = lattice
            .reference
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let w = 0.01 * ((i * 37) % 11) as f64;
                [r[0] + 0.02 * r[2] * r[2] + w, r[1] - w, r[2] + 0.5 * w]
            })
            .collect();
        let drawing = LatticeDrawing::new(&ff, clamp, &x);
        let scene = drawing.scene(&x);
        let mut want: Vec<usize> = (0..clamp)
            .flat_map(|k| lattice.ring(k).iter().map(|&v| v as usize))
            .collect();
        want.sort_unstable();
        let mut got = scene.clamped.to_vec();
        got.sort_unstable();
        assert_eq!(got, want);
        assert_eq!(scene.triangles, lattice.display_triangles().as_slice());
        assert_eq!(scene.centerline.len(), lattice.rings());
        for (k, c) in scene.centerline.iter().enumerate() {
            let ring = lattice.ring(k);
            for a in 0..3 {
                let mean = ring.iter().map(|&v| x[v as usize][a]).sum::<f64>() / ring.len() as f64;
                assert!((c[a] - mean).abs() < 1e-12, "P {p}: ring {k}");
            }
        }
    }
}

/// The pixels of exactly the seam's colour in the picture of the reference of a 13-column
/// lattice with start number `start`, seen along the closure (as docs/model.md's picture),
/// with the drawing's options and edges.
fn seam_pixels(start: usize) -> (usize, LatticeDrawing, RenderOptions) {
    let model = ModelParams {
        p: 13,
        n: 4,
        start,
        ..ModelParams::default()
    };
    let ff = polytube_core::ForceField::new(&model).unwrap();
    let x = ff.lattice().reference.clone();
    let drawing = LatticeDrawing::new(&ff, 2, &x);
    let opts = drawing.with_edge_styles(RenderOptions {
        draw_edges: true,
        view: View {
            azimuth_deg: -14.0,
            elevation_deg: 10.0,
            zoom: 1.0,
        },
        ..plain(300, 480)
    });
    let image = render(&drawing.scene(&x), &opts).unwrap();
    let count = (0..image.height)
        .flat_map(|y| (0..image.width).map(move |x| (x, y)))
        .filter(|&(x, y)| image.pixel(x, y) == Some(SEAM_COLOR))
        .count();
    (count, drawing, opts)
}

/// On the 13_3 lattice the lateral edges across the closure are drawn in the seam's
/// colour (a dimer boundary wider than a hinge) and every dimer boundary wider than every
/// hinge; the symmetric lattice's picture has no seam and keeps the single edge style.
#[test]
fn the_seam_is_drawn_for_s_odd_and_absent_for_s_0() {
    let (count, drawing, opts) = seam_pixels(3);
    assert!(count > 200, "{count} pixels of the seam's colour");
    let ff = polytube_core::ForceField::new(&ModelParams {
        p: 13,
        n: 4,
        start: 3,
        ..ModelParams::default()
    })
    .unwrap();
    let lattice = ff.lattice();
    let x = lattice.reference.clone();
    let scene = drawing.scene(&x);
    assert_eq!(opts.edge_colors.len(), scene.edges.len());
    assert_eq!(opts.edge_widths.len(), scene.edges.len());
    let style = |e: [u32; 2]| {
        let i = scene
            .edges
            .iter()
            .position(|&d| d == [e[0] as usize, e[1] as usize])
            .unwrap_or_else(|| panic!("edge {e:?} not drawn"));
        (opts.edge_colors[i], opts.edge_widths[i])
    };
    let closure = lattice.closure_edges();
    for &(kind, e) in &closure {
        let (color, width) = style(e);
        assert_eq!(color, SEAM_COLOR, "{kind:?} {e:?}");
        let other = closure.iter().find(|c| c.0 != kind).unwrap().1;
        assert_eq!(kind == EdgeKind::B1, width > style(other).1);
    }
    let seam: Vec<[u32; 2]> = closure.iter().map(|c| c.1).collect();
    let inner = |list: &[[u32; 2]]| -> Vec<[u32; 2]> {
        list.iter().copied().filter(|e| !seam.contains(e)).collect()
    };
    let narrowest_boundary = inner(&lattice.b1)
        .into_iter()
        .map(|e| style(e).1)
        .fold(f64::INFINITY, f64::min);
    for e in inner(&lattice.b2).into_iter().chain(inner(&lattice.b3)) {
        let (color, width) = style(e);
        assert_ne!(color, SEAM_COLOR);
        assert!(width < narrowest_boundary, "{e:?}");
    }
    assert_eq!(
        scene.edges.len(),
        lattice.b1.len() + lattice.b2.len() + lattice.b3.len()
    );

    let (count, _, opts) = seam_pixels(0);
    assert_eq!(count, 0);
    assert!(opts.edge_colors.is_empty() && opts.edge_widths.is_empty());
}

#[test]
fn edge_styles_need_one_entry_per_edge() {
    let (pos, tris) = cylinder(5, 1);
    let edges = [[0, 1], [1, 2]];
    let scene = Scene {
        positions: &pos,
        triangles: &tris,
        edges: &edges,
        ..Scene::default()
    };
    let styled = RenderOptions {
        draw_edges: true,
        edge_colors: vec![[0, 0, 0]; 2],
        edge_widths: vec![1.0, 3.0],
        ..plain(64, 64)
    };
    assert!(render(&scene, &styled).is_ok());
    for bad in [
        RenderOptions {
            edge_widths: vec![1.0],
            ..styled.clone()
        },
        RenderOptions {
            edge_colors: vec![[0, 0, 0]; 3],
            ..styled.clone()
        },
        RenderOptions {
            edge_widths: vec![1.0, f64::NAN],
            ..styled.clone()
        },
    ] {
        assert!(matches!(render(&scene, &bad), Err(RenderError::Options(_))));
    }
}
