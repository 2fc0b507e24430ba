//! A frame of the lattice as a [`Scene`]: its triangles, edges, clamped vertices and
//! centerline.

use super::*;

use polytube_analysis::observables::centerline;
use polytube_core::lattice::EdgeKind;
use polytube_core::ForceField;
use std::collections::HashSet;

/// The colour and width (final pixels) of one kind of edge of an S-start picture.
struct EdgeStyle {
    color: Rgb,
    width: f64,
}

/// Protofilament edges (B3).
const VERTICAL: EdgeStyle = EdgeStyle {
    color: [60, 60, 60],
    width: 1.0,
};
/// Hinges (B2).
const HINGE: EdgeStyle = EdgeStyle {
    color: [60, 60, 60],
    width: 1.0,
};
/// Dimer boundaries (B1).
const BOUNDARY: EdgeStyle = EdgeStyle {
    color: [15, 15, 15],
    width: 2.5,
};
/// A hinge across the closure.
const SEAM_HINGE: EdgeStyle = EdgeStyle {
    color: [0, 150, 60],
    width: 2.0,
};
/// A dimer boundary across the closure.
const SEAM_BOUNDARY: EdgeStyle = EdgeStyle {
    color: [0, 150, 60],
    width: 4.0,
};

/// The colour of the lateral edges across the closure of an S-start picture.
pub const SEAM_COLOR: Rgb = SEAM_BOUNDARY.color;

/// What a picture of one lattice frame draws, computed from its positions: the per-vertex
/// hinge sines, one mesh's triangles, the B1, B2 and B3 edges (the diagonals left out, so
/// that the dimers read as squares), the clamped vertices and the centerline.
///
/// On the symmetric lattice (S = 0) every edge is drawn alike. On an S-start lattice the
/// edges have styles of their own ([`LatticeDrawing::with_edge_styles`]): the dimer
/// boundaries (B1) thick and black, the hinges (B2) and the protofilament edges (B3)
/// thin and grey, and the lateral edges across the closure
/// ([`Lattice::closure_edges`](polytube_core::Lattice::closure_edges)) green
/// ([`SEAM_COLOR`]) and drawn last, a dimer boundary there thick and a hinge thinner;
/// so the seam stands out, and for S odd one sees each dimer boundary of protofilament
/// P−1 meet a hinge of protofilament 0 and the reverse.
pub struct LatticeDrawing {
    s2: Vec<f64>,
    triangles: Vec<[usize; 3]>,
    edges: Vec<[usize; 2]>,
    /// One colour and one width per edge, or none (S = 0).
    edge_colors: Vec<Rgb>,
    edge_widths: Vec<f64>,
    clamped: Vec<usize>,
    /// The centerline (ring means).
    pub line: Vec<[f64; 3]>,
}

impl LatticeDrawing {
    /// The drawing of positions `x` of `ff`'s lattice with its first `clamp_rings` rings
    /// clamped; `x` must hold the lattice's vertices.
    pub fn new(ff: &ForceField, clamp_rings: usize, x: &[[f64; 3]]) -> LatticeDrawing {
        let lattice = ff.lattice();
        let to_usize = |e: &[u32; 2]| [e[0] as usize, e[1] as usize];
        let mut edges = Vec::new();
        let mut edge_colors = Vec::new();
        let mut edge_widths = Vec::new();
        if lattice.start == 0 {
            edges = lattice
                .b1
                .iter()
                .chain(&lattice.b2)
                .chain(&lattice.b3)
                .map(to_usize)
                .collect();
        } else {
            let closure = lattice.closure_edges();
            let across: HashSet<[u32; 2]> = closure.iter().map(|&(_, e)| e).collect();
            let mut push = |e: &[u32; 2], style: &EdgeStyle| {
                edges.push(to_usize(e));
                edge_colors.push(style.color);
                edge_widths.push(style.width);
            };
            for (list, style) in [
                (&lattice.b3, &VERTICAL),
                (&lattice.b2, &HINGE),
                (&lattice.b1, &BOUNDARY),
            ] {
                for e in list.iter().filter(|e| !across.contains(*e)) {
                    push(e, style);
                }
            }
            for (kind, e) in &closure {
                let style = if *kind == EdgeKind::B1 {
                    &SEAM_BOUNDARY
                } else {
                    &SEAM_HINGE
                };
                push(e, style);
            }
        }
        LatticeDrawing {
            s2: ff.vertex_hinge_sines(&ff.hinge_sines(x)),
            triangles: lattice.display_triangles(),
            edges,
            edge_colors,
            edge_widths,
            clamped: (0..lattice.clamped(clamp_rings)).collect(),
            line: centerline(x, lattice).expect("positions of the lattice's vertices"),
        }
    }

    /// The scene of positions `x` (the ones the drawing was made from).
    pub fn scene<'a>(&'a self, x: &'a [[f64; 3]]) -> Scene<'a> {
        Scene {
            positions: x,
            triangles: &self.triangles,
            scalar: &self.s2,
            clamped: &self.clamped,
            edges: &self.edges,
            centerline: &self.line,
        }
    }

    /// `opts` with the colour and width of every edge of the scene, on an S-start
    /// lattice; `opts` as they are on the symmetric one.
    pub fn with_edge_styles(&self, opts: RenderOptions) -> RenderOptions {
        if self.edge_colors.is_empty() {
            return opts;
        }
        RenderOptions {
            edge_colors: self.edge_colors.clone(),
            edge_widths: self.edge_widths.clone(),
            ..opts
        }
    }
}
