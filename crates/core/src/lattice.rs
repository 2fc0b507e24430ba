//! The tubular lattice (docs/model.md): vertices, the four edge types, the triangulated
//! meshes and their interior (bending) edges, built once.
//!
//! Vertex (k, j), ring k = 0…2N, column j = 0…P−1, has index `k·P + j`. Even rings are
//! dimer boundaries, odd ring 2n+1 carries the hinges of dimer n. Each square (k, j)
//! between rings k, k+1 and columns j, j+1 is split by a rising or a falling diagonal;
//! the `diagonals` parameter says which, or both (`crossed`: two meshes).
//!
//! With a helical start number S > 0 (docs/model.md, *The S-start lattice and its seam*)
//! column j is raised by j·S/P monomers and the last protofilament closes onto column 0,
//! S rings higher: the right partner of (k, P−1) is (k+S, 0), and column 0 carries S
//! extra vertices k = 2N+1…2N+S, indexed after the others. Every edge, square and
//! triangle joins a vertex to its right partner where the symmetric lattice joins it to
//! (k, j+1); so vertex ring k is a helical band, and the B3 edges of column 0 below ring S
//! and above ring 2N, beside one protofilament only, are rim edges (stretching only).
//!
//! A [`Mesh`] is one triangulation of the whole tube. Its interior edges are stored as
//! [`BendEdge`]s with their two wing vertices, oriented as docs/model.md requires (u → v in
//! the cyclic order of triangle a), grouped by type. Hinges (B2) are indexed `n·P + j`;
//! their neighbours along the protofilament and across the ring, which the cooperativity
//! and the lateral coupling couple, are a table ([`HingeNeighbours`]). To add a new split: build its triangle list in [`Lattice::with_start`]; the
//! interior edges and their orientation follow from the triangles.

use crate::params::Diagonals;

/// The four edge types (docs/model.md, *Edges*).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EdgeKind {
    /// Lateral edge on an even ring (dimer boundary). Rest length d (S = 0; the
    /// reference length otherwise, [`Lattice::rest_lengths`]).
    B1,
    /// Lateral edge on an odd ring: the hinge of a dimer. Rest length d (S = 0).
    B2,
    /// Vertical edge along a protofilament. Rest length d.
    B3,
    /// Diagonal of a square. Rest length √2·d (S = 0).
    B4,
}

/// An interior edge u → v of a mesh with its two triangles a = (u, v, wa) and
/// b = (v, u, wb) (cyclic orders), by vertex index and triangle index in the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BendEdge {
    /// Tail vertex u.
    pub u: u32,
    /// Head vertex v.
    pub v: u32,
    /// Third vertex of triangle a (the one in which the edge runs u → v).
    pub wa: u32,
    /// Third vertex of triangle b (the one in which the edge runs v → u).
    pub wb: u32,
    /// Index of triangle a in the mesh.
    pub ta: u32,
    /// Index of triangle b in the mesh.
    pub tb: u32,
}

/// The hinges next to a hinge, by hinge index: along its protofilament (the hinge of the
/// dimer above and below) and across to the neighbouring protofilaments of its hinge ring
/// (right: the next column, the tube's last closing onto its first; left: the previous).
/// `None` where there is none (the ends of a protofilament).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HingeNeighbours {
    /// The hinge of the next dimer of the protofilament.
    pub above: Option<u32>,
    /// The hinge of the previous dimer of the protofilament.
    pub below: Option<u32>,
    /// The hinge of the next protofilament in the same hinge ring.
    pub right: Option<u32>,
    /// The hinge of the previous protofilament in the same hinge ring.
    pub left: Option<u32>,
}

/// One triangulation of the tube, with its interior edges by type.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Triangles [a, b, c], ordered so that (b−a)×(c−a) points outward on the reference.
    pub triangles: Vec<[u32; 3]>,
    /// Interior B1 edges (even rings 2…2N−2).
    pub b1: Vec<BendEdge>,
    /// Hinges, index `n·P + j` for the hinge of dimer (n, j).
    pub b2: Vec<BendEdge>,
    /// Interior B3 edges: all, but for column 0's rim edges below ring S and above ring 2N
    /// of an S-start lattice (the tube is closed around).
    pub b3: Vec<BendEdge>,
    /// This mesh's diagonals (each interior to its square).
    pub b4: Vec<BendEdge>,
}

/// The lattice: sizes, reference geometry, edges for stretching, and the mesh(es).
#[derive(Debug, Clone)]
pub struct Lattice {
    /// Protofilaments P.
    pub p: usize,
    /// Sections N.
    pub n: usize,
    /// The helical start number S (0 ≤ S < P, S ≤ 2N; 0 for the symmetric lattice).
    pub start: usize,
    /// The split of the squares.
    pub diagonals: Diagonals,
    /// Tube radius R = d / (2 sin(π/P)).
    pub radius: f64,
    /// Reference (straight cylinder) positions, in vertex order.
    pub reference: Vec<[f64; 3]>,
    /// B1 edges (k, j)–r(k, j), k even: (N+1)·P.
    pub b1: Vec<[u32; 2]>,
    /// B2 edges (2n+1, j)–r(2n+1, j), index n·P + j: N·P.
    pub b2: Vec<[u32; 2]>,
    /// B3 edges (k, j)–(k+1, j): 2N·P, then column 0's S above ring 2N.
    pub b3: Vec<[u32; 2]>,
    /// B4 diagonals: 2N·P, or 4N·P for crossed (the rising mesh's first).
    pub b4: Vec<[u32; 2]>,
    /// The rest length of every edge, in the order of [`Lattice::edges`].
    rest: Vec<f64>,
    /// One mesh (zigzag, uniform) or two (crossed: rising, then falling).
    pub meshes: Vec<Mesh>,
    /// The neighbours of every hinge, by hinge index (the same in every mesh).
    pub hinge_neighbours: Vec<HingeNeighbours>,
    /// The vertices of every vertex ring k = 0…2N, in column order, ring after ring.
    ring_vertices: Vec<Vec<u32>>,
    /// The hinges of every hinge ring n = 0…N−1, in column order.
    ring_hinges: Vec<Vec<u32>>,
    /// The vertices of every column j = 0…P−1, from ring 0 up (column 0's 2N+1+S).
    columns: Vec<Vec<u32>>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Split {
    Rising,
    Falling,
}

impl Lattice {
    /// Builds the symmetric lattice (S = 0) for P ≥ 3 columns and N ≥ 1 sections (the
    /// model itself asks P ≥ 5: see [`crate::ModelParams::validate`]).
    pub fn new(p: usize, n: usize, diagonals: Diagonals) -> Lattice {
        Lattice::with_start(p, n, 0, diagonals)
    }

    /// The lattice of the model `m` (its P, N, start and split). Every consumer that has a
    /// model and no [`ForceField`](crate::ForceField) builds its lattice here.
    pub fn of_model(m: &crate::ModelParams) -> Lattice {
        Lattice::with_start(m.p, m.n, m.start, m.diagonals)
    }

    /// Builds the S-start lattice (docs/model.md) for P ≥ 3 columns, N ≥ 1 sections and
    /// the helical start number `start` = S, 0 ≤ S < P and S ≤ 2N; S = 0 is [`Lattice::new`].
    pub fn with_start(p: usize, n: usize, start: usize, diagonals: Diagonals) -> Lattice {
        assert!(p >= 3 && n >= 1, "lattice needs P ≥ 3 and N ≥ 1");
        assert!(
            start < p && start <= 2 * n,
            "lattice needs 0 ≤ S < P and S ≤ 2N"
        );
        let rings = 2 * n + 1;
        let top = 2 * n;
        let radius = 1.0 / (2.0 * (std::f64::consts::PI / p as f64).sin());
        // Vertex (k, j): rings 0…2N of every column, then column 0's rings 2N+1…2N+S.
        let idx = |k: usize, j: usize| -> u32 {
            let j = j % p;
            if k <= top {
                (k * p + j) as u32
            } else {
                debug_assert!(j == 0 && k <= top + start);
                (rings * p + (k - top - 1)) as u32
            }
        };
        // The right partner r(k, j): (k, j+1), and (k+S, 0) across the last protofilament.
        let right = |k: usize, j: usize| -> u32 {
            let j = j % p;
            if j + 1 < p {
                idx(k, j + 1)
            } else {
                idx(k + start, 0)
            }
        };
        let mut reference = Vec::with_capacity(rings * p + start);
        let rise = |j: usize| (j * start) as f64 / p as f64;
        for k in 0..rings {
            for j in 0..p {
                let th = 2.0 * std::f64::consts::PI * j as f64 / p as f64;
                reference.push([radius * th.cos(), radius * th.sin(), k as f64 + rise(j)]);
            }
        }
        for k in rings..rings + start {
            reference.push([radius, 0.0, k as f64]);
        }
        let mut b1 = Vec::new();
        let mut b2 = Vec::new();
        for k in 0..rings {
            for j in 0..p {
                let e = [idx(k, j), right(k, j)];
                if k % 2 == 0 {
                    b1.push(e);
                } else {
                    b2.push(e);
                }
            }
        }
        let mut b3 = Vec::new();
        for k in 0..2 * n {
            for j in 0..p {
                b3.push([idx(k, j), idx(k + 1, j)]);
            }
        }
        for k in top..top + start {
            b3.push([idx(k, 0), idx(k + 1, 0)]);
        }
        let splits: Vec<Box<dyn Fn(usize) -> Split>> = match diagonals {
            Diagonals::Crossed => vec![Box::new(|_| Split::Rising), Box::new(|_| Split::Falling)],
            Diagonals::Zigzag => vec![Box::new(|k| {
                if k % 2 == 0 {
                    Split::Rising
                } else {
                    Split::Falling
                }
            })],
            Diagonals::Uniform => vec![Box::new(|_| Split::Rising)],
        };
        // Rest lengths, the reference's: a lateral edge climbs S/P, a rising diagonal
        // 1 + S/P, a falling one 1 − S/P (at S = 0 exactly d and √2 d).
        let q = start as f64 / p as f64;
        let lateral = (1.0 + q * q).sqrt();
        let (rising, falling) = (
            (1.0 + (1.0 + q).powi(2)).sqrt(),
            (1.0 + (1.0 - q).powi(2)).sqrt(),
        );
        let mut b4 = Vec::new();
        let mut b4_rest = Vec::new();
        let mut meshes = Vec::new();
        for split_of in &splits {
            let mut triangles = Vec::with_capacity(4 * n * p);
            let mut diag = Vec::with_capacity(2 * n * p);
            for k in 0..2 * n {
                for j in 0..p {
                    let (a, b, c, d) = (idx(k, j), right(k, j), right(k + 1, j), idx(k + 1, j));
                    match split_of(k) {
                        Split::Rising => {
                            triangles.push([a, b, c]);
                            triangles.push([a, c, d]);
                            diag.push([a, c]);
                            b4_rest.push(rising);
                        }
                        Split::Falling => {
                            triangles.push([a, b, d]);
                            triangles.push([b, c, d]);
                            diag.push([d, b]);
                            b4_rest.push(falling);
                        }
                    }
                }
            }
            // Directed edge → (triangle, third vertex), from each triangle's cyclic order:
            // the edges out of each vertex, listed by tail (a vertex has a few).
            let nv = reference.len();
            let mut first = vec![0usize; nv + 1];
            for tri in &triangles {
                for &x in tri {
                    first[x as usize + 1] += 1;
                }
            }
            for i in 0..nv {
                first[i + 1] += first[i];
            }
            let mut fill = first.clone();
            let mut out_edges = vec![(0u32, 0u32, 0u32); first[nv]];
            for (t, tri) in triangles.iter().enumerate() {
                for r in 0..3 {
                    let (x, y, w) = (tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]);
                    out_edges[fill[x as usize]] = (y, t as u32, w);
                    fill[x as usize] += 1;
                }
            }
            let find = |(u, v): (u32, u32)| -> Option<(u32, u32)> {
                let list = &out_edges[first[u as usize]..first[u as usize + 1]];
                debug_assert!(list.iter().filter(|e| e.0 == v).count() <= 1);
                list.iter().find(|e| e.0 == v).map(|e| (e.1, e.2))
            };
            // An edge is interior (a bending edge) where two triangles meet on it.
            let bend = |list: &[[u32; 2]]| -> Vec<BendEdge> {
                list.iter()
                    .filter_map(|&[u, v]| {
                        let (ta, wa) = find((u, v))?;
                        let (tb, wb) = find((v, u))?;
                        Some(BendEdge {
                            u,
                            v,
                            wa,
                            wb,
                            ta,
                            tb,
                        })
                    })
                    .collect()
            };
            let mesh = Mesh {
                b1: bend(&b1),
                b2: bend(&b2),
                b3: bend(&b3),
                b4: bend(&diag),
                triangles,
            };
            debug_assert_eq!(mesh.b2.len(), n * p);
            debug_assert_eq!(mesh.b3.len(), 2 * n * p - start);
            debug_assert_eq!(mesh.b4.len(), 2 * n * p);
            debug_assert_eq!(mesh.b1.len(), (n - 1) * p);
            b4.extend_from_slice(&diag);
            meshes.push(mesh);
        }
        let rest = std::iter::repeat_n(lateral, b1.len() + b2.len())
            .chain(std::iter::repeat_n(1.0, b3.len()))
            .chain(b4_rest)
            .collect();
        let hinge = |nn: usize, j: usize| (nn * p + j % p) as u32;
        // Across the last protofilament, hinge (n, P−1) meets hinge (n + S/2, 0) at a vertex
        // only for S even (for S odd it meets a dimer boundary: the seam).
        let across = |nn: usize| -> Option<usize> {
            (start.is_multiple_of(2) && nn + start / 2 < n).then_some(nn + start / 2)
        };
        let hinge_neighbours = (0..n)
            .flat_map(|nn| {
                (0..p).map(move |j| HingeNeighbours {
                    above: (nn + 1 < n).then(|| hinge(nn + 1, j)),
                    below: (nn > 0).then(|| hinge(nn - 1, j)),
                    right: if j + 1 < p {
                        Some(hinge(nn, j + 1))
                    } else {
                        across(nn).map(|m| hinge(m, 0))
                    },
                    left: if j > 0 {
                        Some(hinge(nn, j - 1))
                    } else {
                        (start.is_multiple_of(2) && nn >= start / 2)
                            .then(|| hinge(nn - start / 2, p - 1))
                    },
                })
            })
            .collect();
        let ring_vertices = (0..rings)
            .map(|k| (0..p).map(|j| idx(k, j)).collect())
            .collect();
        let ring_hinges = (0..n)
            .map(|nn| (0..p).map(|j| hinge(nn, j)).collect())
            .collect();
        let columns = (0..p)
            .map(|j| {
                let height = if j == 0 { rings + start } else { rings };
                (0..height).map(|k| idx(k, j)).collect()
            })
            .collect();
        Lattice {
            p,
            n,
            start,
            diagonals,
            radius,
            reference,
            b1,
            b2,
            b3,
            b4,
            rest,
            meshes,
            hinge_neighbours,
            ring_vertices,
            ring_hinges,
            columns,
        }
    }

    /// The vertices of vertex ring k (k = 0…2N), in column order j = 0…P−1.
    pub fn ring(&self, k: usize) -> &[u32] {
        &self.ring_vertices[k]
    }

    /// The vertex rings k = 0…2N, each its vertices in column order.
    pub fn rings_iter(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.ring_vertices.iter().map(Vec::as_slice)
    }

    /// The vertices of the free end, ring 2N, in column order.
    pub fn end_ring(&self) -> &[u32] {
        self.ring(2 * self.n)
    }

    /// The hinges of hinge ring n (n = 0…N−1), in column order.
    pub fn hinge_ring(&self, n: usize) -> &[u32] {
        &self.ring_hinges[n]
    }

    /// The hinge rings n = 0…N−1, each its hinges in column order.
    pub fn hinge_rings(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.ring_hinges.iter().map(Vec::as_slice)
    }

    /// How many vertices the first `rings` vertex rings hold (at most all of them): they
    /// are the first in vertex order, the clamped vertices of `clamp_rings = rings` (the
    /// vertices with k < `rings` in every column; column 0's rings above 2N are never
    /// clamped, since `clamp_rings` ≤ 2N+1).
    pub fn clamped(&self, rings: usize) -> usize {
        self.ring_vertices.iter().take(rings).map(Vec::len).sum()
    }

    /// Number of hinges (per mesh), N·P.
    pub fn hinge_count(&self) -> usize {
        self.hinge_neighbours.len()
    }

    /// Number of vertex rings, 2N+1.
    pub fn rings(&self) -> usize {
        2 * self.n + 1
    }

    /// Number of vertices, (2N+1)·P + S.
    pub fn vertex_count(&self) -> usize {
        self.reference.len()
    }

    /// Index of vertex (k, j), k = 0…2N (and, in column 0, up to 2N+S); j is taken mod P.
    pub fn vertex(&self, k: usize, j: usize) -> usize {
        self.columns[j % self.p][k] as usize
    }

    /// The right partner r(k, j) of vertex (k, j), across protofilament j: (k, j+1), and
    /// (k+S, 0) for the last protofilament (j = P−1).
    pub fn right_partner(&self, k: usize, j: usize) -> usize {
        let j = j % self.p;
        if j + 1 < self.p {
            self.vertex(k, j + 1)
        } else {
            self.vertex(k + self.start, 0)
        }
    }

    /// The vertices of column j, from ring 0 up: 2N+1, and 2N+1+S for column 0.
    pub fn column(&self, j: usize) -> &[u32] {
        &self.columns[j % self.p]
    }

    /// The rest length of every edge, in the order of [`Lattice::edges`]: the edge's
    /// length on the reference cylinder.
    pub fn rest_lengths(&self) -> &[f64] {
        &self.rest
    }

    /// The triangles to draw (the first mesh's), as vertex indices.
    pub fn display_triangles(&self) -> Vec<[usize; 3]> {
        self.meshes[0]
            .triangles
            .iter()
            .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
            .collect()
    }

    /// Every edge with its type, in the order B1, B2, B3, B4.
    pub fn edges(&self) -> impl Iterator<Item = (EdgeKind, [u32; 2])> + '_ {
        let tag = |kind: EdgeKind| move |e: &[u32; 2]| (kind, *e);
        self.b1
            .iter()
            .map(tag(EdgeKind::B1))
            .chain(self.b2.iter().map(tag(EdgeKind::B2)))
            .chain(self.b3.iter().map(tag(EdgeKind::B3)))
            .chain(self.b4.iter().map(tag(EdgeKind::B4)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    #[test]
    fn counts_match_spec() {
        for (p, n) in [(13, 3), (5, 2), (13, 1)] {
            for d in [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform] {
                let l = Lattice::new(p, n, d);
                let m = d.meshes();
                assert_eq!(l.vertex_count(), (2 * n + 1) * p);
                assert_eq!(l.b1.len(), (n + 1) * p);
                assert_eq!(l.b2.len(), n * p);
                assert_eq!(l.b3.len(), 2 * n * p);
                assert_eq!(l.b4.len(), 2 * n * p * m);
                let tris: usize = l.meshes.iter().map(|x| x.triangles.len()).sum();
                assert_eq!(tris, 4 * n * p * m);
                for mesh in &l.meshes {
                    assert_eq!(mesh.b1.len(), (n - 1) * p);
                    assert_eq!(mesh.b2.len(), n * p);
                }
            }
        }
    }

    #[test]
    fn reference_edges_have_rest_lengths_and_normals_point_out() {
        let l = Lattice::new(13, 3, Diagonals::Crossed);
        let r = &l.reference;
        for (kind, [u, v]) in l.edges() {
            let d = sub(r[v as usize], r[u as usize]);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let want = if kind == EdgeKind::B4 {
                2f64.sqrt()
            } else {
                1.0
            };
            assert!((len - want).abs() < 1e-12, "{kind:?} {len}");
        }
        for mesh in &l.meshes {
            for t in &mesh.triangles {
                let [a, b, c] = t.map(|i| r[i as usize]);
                let nrm = cross(sub(b, a), sub(c, a));
                let centre = [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0];
                assert!(nrm[0] * centre[0] + nrm[1] * centre[1] > 0.0);
            }
        }
    }

    #[test]
    fn hinge_neighbours_are_the_protofilament_and_the_ring() {
        let l = Lattice::new(5, 3, Diagonals::Zigzag);
        let nb = &l.hinge_neighbours;
        assert_eq!(l.hinge_count(), 15);
        // Hinge (1, 4): above (2, 4), below (0, 4), right (1, 0) across the tube, left (1, 3).
        let h = nb[5 + 4];
        assert_eq!(h.above, Some(14));
        assert_eq!(h.below, Some(4));
        assert_eq!(h.right, Some(5));
        assert_eq!(h.left, Some(8));
        assert_eq!((nb[2].below, nb[12].above), (None, None));
        for (i, h) in nb.iter().enumerate() {
            let i = i as u32;
            assert_eq!(nb[h.right.unwrap() as usize].left, Some(i));
            if let Some(a) = h.above {
                assert_eq!(nb[a as usize].below, Some(i));
            }
        }
    }

    #[test]
    fn rings_and_clamped_vertices_come_from_the_tables() {
        let l = Lattice::new(5, 2, Diagonals::Crossed);
        assert_eq!(l.rings_iter().len(), 5);
        assert_eq!(l.ring(3), &[15, 16, 17, 18, 19]);
        assert_eq!(l.end_ring(), &[20, 21, 22, 23, 24]);
        assert_eq!(l.hinge_ring(1), &[5, 6, 7, 8, 9]);
        assert_eq!((l.clamped(0), l.clamped(2), l.clamped(9)), (0, 10, 25));
        for (k, ring) in l.rings_iter().enumerate() {
            for (j, &v) in ring.iter().enumerate() {
                assert_eq!(l.reference[v as usize][2], k as f64);
                assert_eq!(l.vertex(k, j), v as usize);
            }
        }
    }

    #[test]
    fn zigzag_diagonals_meet_at_the_right_end_of_the_hinge() {
        // Both diagonals of dimer (0, j) end at (1, j+1).
        let l = Lattice::new(13, 2, Diagonals::Zigzag);
        let lower = l.b4[0];
        let upper = l.b4[13];
        let hinge_right = l.vertex(1, 1) as u32;
        assert!(lower.contains(&hinge_right) && upper.contains(&hinge_right));
    }
}

/// The tables the consumers of the lattice (analysis, exports, pictures) read, written in
/// terms of the ones above.
impl Lattice {
    /// The hinge of every display triangle ([`Lattice::display_triangles`]), by hinge
    /// index: the hinge of the dimer whose square the triangle lies in, which is that
    /// square's top edge (the lower square of the dimer) or its bottom edge (the upper
    /// one). Read off the first mesh: a hinge's two triangles, and the triangle that
    /// shares each one's square (across its diagonal).
    pub fn display_triangle_hinges(&self) -> Vec<usize> {
        let mesh = &self.meshes[0];
        let mut across = vec![0u32; mesh.triangles.len()];
        for e in &mesh.b4 {
            across[e.ta as usize] = e.tb;
            across[e.tb as usize] = e.ta;
        }
        let mut hinge = vec![usize::MAX; mesh.triangles.len()];
        for (h, e) in mesh.b2.iter().enumerate() {
            for t in [e.ta, e.tb] {
                hinge[t as usize] = h;
                hinge[across[t as usize] as usize] = h;
            }
        }
        debug_assert!(hinge.iter().all(|&h| h < self.hinge_count()));
        hinge
    }

    /// The lateral edges across the last protofilament, where the tube closes: for every
    /// ring k = 0…2N the edge from (k, P−1) to its right partner r(k, P−1) = (k+S, 0),
    /// with its kind (B1 on even k, B2 on odd k), from ring 0 up. For S odd each joins a
    /// dimer boundary of protofilament P−1 to a hinge ring of column 0, or a hinge to a
    /// dimer boundary: the seam (docs/model.md). For S = 0 they are lateral edges like any
    /// other column's.
    pub fn closure_edges(&self) -> Vec<(EdgeKind, [u32; 2])> {
        let last = self.p - 1;
        (0..self.rings())
            .map(|k| {
                let kind = if k % 2 == 0 {
                    EdgeKind::B1
                } else {
                    EdgeKind::B2
                };
                let e = [self.vertex(k, last), self.right_partner(k, last)];
                (kind, e.map(|v| v as u32))
            })
            .collect()
    }
}

#[cfg(test)]
mod consumer_table_tests {
    use super::*;

    /// Each display triangle's hinge is an edge of its square: every vertex of the
    /// triangle off the hinge is joined to one of the hinge's vertices by a B3 edge, all
    /// above it or all below, and every hinge has the four triangles of its dimer's squares.
    #[test]
    fn each_display_triangle_has_the_hinge_of_its_square() {
        for d in [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform] {
            let l = Lattice::new(5, 3, d);
            let tris = l.display_triangles();
            let hinges = l.display_triangle_hinges();
            assert_eq!(hinges.len(), tris.len());
            let vertical: std::collections::HashSet<[usize; 2]> =
                l.b3.iter().map(|e| e.map(|v| v as usize)).collect();
            let mut per_hinge = vec![0; l.hinge_count()];
            for (t, &h) in tris.iter().zip(&hinges) {
                per_hinge[h] += 1;
                let [u, v] = l.b2[h].map(|v| v as usize);
                let off: Vec<usize> = t.iter().copied().filter(|&w| w != u && w != v).collect();
                assert!(off.len() == 1 || off.len() == 2, "{d:?}: {t:?}, hinge {h}");
                let above = off
                    .iter()
                    .all(|&w| [u, v].iter().any(|&x| vertical.contains(&[x, w])));
                let below = off
                    .iter()
                    .all(|&w| [u, v].iter().any(|&x| vertical.contains(&[w, x])));
                assert!(above != below, "{d:?}: triangle {t:?}, hinge {h}");
            }
            assert!(per_hinge.iter().all(|&c| c == 4), "{d:?}: {per_hinge:?}");
        }
    }

    /// The closure edges are the B1 and B2 edges of the last protofilament, each joining
    /// column P−1 to column 0 S rings higher.
    #[test]
    fn closure_edges_join_the_last_column_to_column_0_s_rings_higher() {
        for (p, n, s) in [(13, 4, 3), (14, 3, 2), (5, 2, 0)] {
            let l = Lattice::with_start(p, n, s, Diagonals::Zigzag);
            let closure = l.closure_edges();
            assert_eq!(closure.len(), 2 * n + 1);
            for (k, (kind, e)) in closure.iter().enumerate() {
                let (want, list) = if k % 2 == 0 {
                    (EdgeKind::B1, &l.b1)
                } else {
                    (EdgeKind::B2, &l.b2)
                };
                assert_eq!(*kind, want);
                assert!(list.contains(e), "S = {s}: ring {k}, {kind:?} {e:?}");
                assert_eq!(e[0], l.column(p - 1)[k]);
                assert_eq!(e[1], l.column(0)[k + s]);
            }
        }
    }

    #[test]
    fn a_model_s_lattice_has_its_sizes_and_split() {
        let model = crate::params::ModelParams {
            p: 7,
            n: 2,
            diagonals: Diagonals::Uniform,
            ..Default::default()
        };
        let l = Lattice::of_model(&model);
        assert_eq!((l.p, l.n, l.diagonals), (7, 2, Diagonals::Uniform));
        assert_eq!(l.vertex_count(), model.vertex_count());
    }
}
