//! A frame of the lattice as a [`Scene`]: its triangles, edges, clamped vertices and
//! centerline.

use super::*;

use polytube_analysis::observables::centerline;
use polytube_core::ForceField;

/// What a picture of one lattice frame draws, computed from its positions: the per-vertex
/// hinge sines, one mesh's triangles, the B1, B2 and B3 edges (the diagonals left out, so
/// that the dimers read as squares), the clamped vertices and the centerline.
pub struct LatticeDrawing {
    s2: Vec<f64>,
    triangles: Vec<[usize; 3]>,
    edges: Vec<[usize; 2]>,
    clamped: Vec<usize>,
    /// The centerline (ring means).
    pub line: Vec<[f64; 3]>,
}

impl LatticeDrawing {
    /// The drawing of positions `x` of `ff`'s lattice with its first `clamp_rings` rings
    /// clamped; `x` must hold the lattice's vertices.
    pub fn new(ff: &ForceField, clamp_rings: usize, x: &[[f64; 3]]) -> LatticeDrawing {
        let lattice = ff.lattice();
        LatticeDrawing {
            s2: ff.vertex_hinge_sines(&ff.hinge_sines(x)),
            triangles: lattice.display_triangles(),
            edges: lattice
                .b1
                .iter()
                .chain(&lattice.b2)
                .chain(&lattice.b3)
                .map(|e| [e[0] as usize, e[1] as usize])
                .collect(),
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
}
