//! `polytube.Model`: the model parameters, validated, with their lattice and force field.
//!
//! A `Model` is immutable: the core's [`ForceField`] (parameters, lattice topology and
//! reference geometry, the kernel's index tables), built once. Keyword arguments are the
//! keys of the configuration's `[model]` table (docs/configuration.md), defaults [`ModelParams::default`]; so `Model(**d)`
//! accepts the `[model]` table of a run's `config.toml`, and `model.to_dict()` gives it
//! back.
//!
//! Index maps (docs/model.md), read from the core's lattice tables: vertex (k, j), ring
//! k = 0…2N, column j = 0…P−1, has index `k·P + j`, and column 0's S rings above 2N
//! (k = 2N+1…2N+S, helical start number S) follow all of them; hinge (n, j), section
//! n = 0…N−1, is the B2 edge from vertex (2n+1, j) to its right partner ((2n+1, j+1), and
//! (2n+1+S, 0) for j = P−1), with hinge index `n·P + j`; `hinge_sines(x)[n, j]` is its
//! sine.

use crate::convert::{self, bad, energy_dict, indices_out, param_err, vectors_in, vectors_out};
use numpy::{PyArray1, PyArray2, PyArray3};
use polytube_core::energy::{ForceField, Scratch};
use polytube_core::lattice::EdgeKind;
use polytube_core::params::{ModelParams, REAL_PARAMS, START_KEY, START_RANGE};
use polytube_core::vec3::V3;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The polymorphic tube model: parameters, lattice and energy (immutable).
///
/// Keyword arguments are the keys of the `[model]` table (docs/configuration.md), with its defaults;
/// bad values raise `PolytubeError` (a `ValueError`) with the core's one-line message.
#[pyclass(frozen, module = "polytube._polytube")]
pub struct Model {
    ff: ForceField,
}

/// `base` with the keyword arguments `kwargs` of `Model(...)` laid over it (not
/// validated): the keys of the `[model]` table ([`ModelParams::keys`]: `P`, `N`,
/// `start`, `diagonals` and the real parameters of [`REAL_PARAMS`]); `None` leaves a value as it is.
pub fn overrides(base: &ModelParams, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<ModelParams> {
    let mut m = base.clone();
    for (k, v) in kwargs.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        if v.is_none() {
            if !ModelParams::keys().any(|known| known == key) {
                return Err(unexpected(&key));
            }
            continue;
        }
        match key.as_str() {
            "P" => m.p = size("model.P", &v, polytube_core::params::P_RANGE)?,
            "N" => m.n = size("model.N", &v, polytube_core::params::N_RANGE)?,
            START_KEY => m.start = size("model.start", &v, START_RANGE)?,
            "diagonals" => m.diagonals = convert::diagonals(&v.extract::<String>()?)?,
            other => {
                let r =
                    polytube_core::params::RealParam::of(other).ok_or_else(|| unexpected(other))?;
                *(r.field)(&mut m) = v.extract()?;
            }
        }
    }
    Ok(m)
}

/// `P`, `N` or `start`: an integer (not a bool; a value of another type is a `TypeError`), a
/// negative one refused with the core's range.
/// A model's sizes as the reprs show them: `P=…, N=…`, and `start=S` when S is not 0 (as a
/// configuration file writes it).
pub(crate) fn sizes_repr(m: &ModelParams) -> String {
    let mut s = format!("P={}, N={}", m.p, m.n);
    if m.start != 0 {
        s += &format!(", {START_KEY}={}", m.start);
    }
    s
}

fn size(key: &str, v: &Bound<'_, PyAny>, range: &str) -> PyResult<usize> {
    let out = || {
        param_err(polytube_core::params::ParamError {
            key: key.to_string(),
            value: v.repr().map(|r| r.to_string()).unwrap_or_default(),
            expected: range.to_string(),
        })
    };
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(out());
    }
    let i: i64 = v.extract()?;
    usize::try_from(i).map_err(|_| out())
}

fn unexpected(key: &str) -> PyErr {
    pyo3::exceptions::PyTypeError::new_err(format!(
        "Model() got an unexpected keyword argument '{key}'"
    ))
}

impl Model {
    /// The model of valid parameters `params`; an error with the core's message otherwise.
    pub fn from_params(params: &ModelParams) -> PyResult<Model> {
        params.validate().map_err(param_err)?;
        crate::config::check_limits(params, None)?;
        Ok(Model {
            ff: ForceField::new(params).map_err(param_err)?,
        })
    }

    /// The force field.
    pub fn force_field(&self) -> &ForceField {
        &self.ff
    }

    /// The parameters.
    pub fn params(&self) -> &ModelParams {
        self.ff.params()
    }

    fn nv(&self) -> usize {
        self.ff.lattice().vertex_count()
    }

    /// Positions `x` as an `(n_vertices, 3)` array, checked.
    pub fn positions_in(&self, x: &Bound<'_, PyAny>) -> PyResult<Vec<V3>> {
        vectors_in(x, "positions", self.nv())
    }

    /// Hinge sines (one per hinge, `n·P + j`) as an `(N, P)` array.
    pub fn hinge_array<'py>(&self, py: Python<'py>, s: Vec<f64>) -> Bound<'py, PyArray2<f64>> {
        let lat = self.ff.lattice();
        convert::array_out(py, numpy::Ix2(lat.n, lat.p), s)
    }

    fn check_index(what: &str, i: i64, len: usize) -> PyResult<usize> {
        usize::try_from(i)
            .ok()
            .filter(|&u| u < len)
            .ok_or_else(|| bad(format!("{what} {i}: expected 0 ≤ {what} < {len}")))
    }

    fn edge_array<'py>(py: Python<'py>, edges: &[[u32; 2]]) -> Bound<'py, PyArray2<i64>> {
        let flat: Vec<i64> = edges.iter().flatten().map(|&i| i as i64).collect();
        let a = numpy::ndarray::Array2::from_shape_vec((edges.len(), 2), flat)
            .expect("two indices an edge");
        numpy::PyArray::from_owned_array(py, a)
    }
}

#[pymethods]
impl Model {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Model> {
        Model::from_params(&overrides(&ModelParams::default(), kwargs)?)
    }

    /// A copy with the given parameters changed (the same keywords as `Model`; `None`
    /// leaves a parameter as it is): `Model(**changed)`, so that the keywords, their
    /// conversions and checks are `Model`'s.
    #[pyo3(
        signature = (**changes),
        text_signature = "($self, **changes)"
    )]
    fn replace<'py>(
        slf: &Bound<'py, Self>,
        changes: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let kwargs = slf.get().to_dict(slf.py())?;
        for (k, v) in changes.into_iter().flat_map(|c| c.iter()) {
            let key: String = k.extract()?;
            if !ModelParams::keys().any(|known| known == key) {
                return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "Model.replace() got an unexpected keyword argument {}",
                    k.repr()?
                )));
            }
            if !v.is_none() {
                kwargs.set_item(k, v)?;
            }
        }
        slf.get_type().call((), Some(&kwargs))
    }

    /// The model of a named preset of the CLI (`polytube presets`): its `[model]` table
    /// (`Config(preset=name)` has the whole run).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Model> {
        let cfg = polytube_io::presets::preset(name).map_err(crate::config::config_err)?;
        Model::from_params(&cfg.model)
    }

    /// The names of the presets `Model.preset` knows, the CLI's default first.
    #[staticmethod]
    fn preset_names() -> Vec<&'static str> {
        polytube_io::presets::names()
    }

    /// The `[model]` table of a run configuration: a path to a TOML file, TOML text, a
    /// dict of the file's shape or a `Config` (resolved as `polytube run` resolves it).
    #[staticmethod]
    fn from_config(config: Bound<'_, PyAny>) -> PyResult<Model> {
        let (cfg, _) = crate::config::resolve(Some(&config), None, &[])?;
        Model::from_params(&cfg.model)
    }

    /// The parameters as a dict with the keys of the `[model]` table, as a run's
    /// `config.toml` writes it (a later parameter, `start` or `mu_l`, only when it is not
    /// 0).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.params();
        let d = PyDict::new(py);
        d.set_item("P", m.p)?;
        d.set_item("N", m.n)?;
        if m.start != 0 {
            d.set_item(START_KEY, m.start)?;
        }
        d.set_item("diagonals", m.diagonals.name())?;
        // As in a configuration file: a later parameter only when it is not 0.
        for r in REAL_PARAMS {
            if r.later && (r.get)(m) == 0.0 {
                continue;
            }
            d.set_item(r.key, (r.get)(m))?;
        }
        Ok(d)
    }

    /// For pickling and `copy`: the keyword arguments that rebuild this model.
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(py), self.to_dict(py)?))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let d = self.to_dict(py)?;
        let mut parts = Vec::new();
        for (k, v) in d.iter() {
            parts.push(format!("{}={}", k, v.repr()?));
        }
        Ok(format!("Model({})", parts.join(", ")))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Model>()
            .is_ok_and(|o| o.get().params() == self.params())
    }

    /// Protofilaments P.
    #[getter(P)]
    fn p(&self) -> usize {
        self.params().p
    }

    /// Sections N.
    #[getter(N)]
    fn n(&self) -> usize {
        self.params().n
    }

    /// The helical start number S (0 for the symmetric lattice).
    #[getter]
    fn start(&self) -> usize {
        self.params().start
    }

    /// The split of the squares: `crossed`, `zigzag` or `uniform`.
    #[getter]
    fn diagonals(&self) -> &'static str {
        self.params().diagonals.name()
    }

    /// A real parameter of the `[model]` table by its key (`model.mu_c`, `model.A`, …).
    fn __getattr__(&self, name: &str) -> PyResult<f64> {
        polytube_core::params::RealParam::of(name)
            .map(|r| (r.get)(self.params()))
            .ok_or_else(|| {
                pyo3::exceptions::PyAttributeError::new_err(format!(
                    "'Model' object has no attribute '{name}'"
                ))
            })
    }

    /// Number of vertices, (2N+1)·P + S.
    #[getter]
    fn n_vertices(&self) -> usize {
        self.nv()
    }

    /// Number of vertex rings, 2N+1.
    #[getter]
    fn n_rings(&self) -> usize {
        self.ff.lattice().rings()
    }

    /// Number of hinges, N·P.
    #[getter]
    fn n_hinges(&self) -> usize {
        self.params().n * self.params().p
    }

    /// Number of triangulated meshes: 2 for `crossed`, else 1.
    #[getter]
    fn n_meshes(&self) -> usize {
        self.params().diagonals.meshes()
    }

    /// Tube radius R = d / (2 sin(π/P)).
    #[getter]
    fn radius(&self) -> f64 {
        self.ff.lattice().radius
    }

    /// The reference (straight cylinder) positions, `(n_vertices, 3)`.
    fn reference_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vectors_out(py, &self.ff.lattice().reference)
    }

    /// The energy at positions `x` (`(n_vertices, 3)`), by term: a dict of the keys
    /// of `ENERGY_KEYS` (as `polytube energy` prints them), in kB·T0.
    fn energy<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let x = self.positions_in(x)?;
        let mut f = vec![[0.0; 3]; x.len()];
        let e = py.detach(|| self.ff.compute(&x, &mut f, &mut Scratch::default()));
        energy_dict(py, &e)
    }

    /// The forces −∇E at positions `x`, `(n_vertices, 3)`.
    fn forces<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = self.positions_in(x)?;
        let (_, f) = py.detach(|| self.ff.energy_forces(&x));
        Ok(vectors_out(py, &f))
    }

    /// Energy and forces in one pass: `(energy dict, forces array)`.
    fn energy_forces<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyArray2<f64>>)> {
        let x = self.positions_in(x)?;
        let (e, f) = py.detach(|| self.ff.energy_forces(&x));
        Ok((energy_dict(py, &e)?, vectors_out(py, &f)))
    }

    /// The sine of every hinge at positions `x`, `(N, P)`: entry `[n, j]` is hinge
    /// `n·P + j`, the mean over the meshes (both meshes of `crossed`), as the analysis
    /// takes it.
    fn hinge_sines<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = self.positions_in(x)?;
        let s = self.ff.hinge_sines(&x);
        Ok(self.hinge_array(py, s))
    }

    /// The hinge sines of each mesh apart, `(n_meshes, N, P)`.
    fn hinge_sines_per_mesh<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let x = self.positions_in(x)?;
        let [_, b2, _, _] = self.ff.sines(&x);
        let lat = self.ff.lattice();
        let meshes = lat.meshes.len();
        Ok(convert::array_out(py, numpy::Ix3(meshes, lat.n, lat.p), b2))
    }

    /// A hinge sine per vertex, `(n_vertices,)`, as trajectories' `s2` column holds it: on
    /// a hinge ring the mean of the two hinges meeting at the vertex, on a boundary ring
    /// the mean of the same column's values on the neighbouring hinge rings.
    fn vertex_hinge_sines<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = self.positions_in(x)?;
        let s = self.ff.vertex_hinge_sines(&self.ff.hinge_sines(&x));
        Ok(PyArray1::from_vec(py, s))
    }

    /// Index of vertex (k, j), column j = 0…P−1, ring k = 0…2N (column 0: 0…2N+S): `k·P + j`
    /// for k ≤ 2N, column 0's ring k > 2N `(2N+1)·P + (k − 2N − 1)`.
    fn vertex(&self, k: i64, j: i64) -> PyResult<usize> {
        let lat = self.ff.lattice();
        let j = Model::check_index("j", j, self.params().p)?;
        let k = Model::check_index("k", k, lat.column(j).len())?;
        Ok(lat.vertex(k, j))
    }

    /// The vertex indices of ring k (0…2N; odd rings carry the hinges), `(P,)`.
    fn ring<'py>(&self, py: Python<'py>, k: i64) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let lat = self.ff.lattice();
        let k = Model::check_index("k", k, lat.rings())?;
        Ok(indices_out(
            py,
            lat.ring(k).iter().map(|&i| i as i64).collect(),
        ))
    }

    /// The vertex indices of vertex column j, ring 0 up, `(2N+1,)` (column 0: `(2N+1+S,)`).
    fn protofilament<'py>(&self, py: Python<'py>, j: i64) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let lat = self.ff.lattice();
        let j = Model::check_index("j", j, self.params().p)?;
        Ok(indices_out(
            py,
            lat.column(j).iter().map(|&i| i as i64).collect(),
        ))
    }

    /// How many vertices `clamp_rings` clamped rings hold: the first that many in vertex
    /// order (`Simulation.free_start` of a run with that `clamp_rings`).
    fn clamped(&self, clamp_rings: i64) -> PyResult<usize> {
        let rings = convert::count("clamp_rings", clamp_rings)?;
        Ok(self.ff.lattice().clamped(rings))
    }

    /// The two vertices (u, v) of hinge (n, j): the B2 edge from (2n+1, j) to its right
    /// partner ((2n+1, j+1), and (2n+1+S, 0) for j = P−1), hinge index `n·P + j`.
    fn hinge_vertices(&self, n: i64, j: i64) -> PyResult<(usize, usize)> {
        let lat = self.ff.lattice();
        let n = Model::check_index("n", n, self.params().n)?;
        let j = Model::check_index("j", j, self.params().p)?;
        let [u, v] = lat.b2[lat.hinge_ring(n)[j] as usize];
        Ok((u as usize, v as usize))
    }

    /// Every hinge's two vertices, `(N·P, 2)`, row `n·P + j` for hinge (n, j).
    fn hinges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        Model::edge_array(py, &self.ff.lattice().b2)
    }

    /// The stretching edges of a type (`"b1"`, `"b2"`, `"b3"`, `"b4"`), `(E, 2)`, in the
    /// core's order (B4: the rising mesh's first for `crossed`).
    fn edges<'py>(&self, py: Python<'py>, kind: &str) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let kind = match kind.to_ascii_lowercase().as_str() {
            "b1" => EdgeKind::B1,
            "b2" => EdgeKind::B2,
            "b3" => EdgeKind::B3,
            "b4" => EdgeKind::B4,
            _ => {
                return Err(bad(format!(
                    "edge kind {kind:?}: expected one of b1, b2, b3, b4"
                )))
            }
        };
        let edges: Vec<[u32; 2]> = self
            .ff
            .lattice()
            .edges()
            .filter(|(k, _)| *k == kind)
            .map(|(_, e)| e)
            .collect();
        Ok(Model::edge_array(py, &edges))
    }

    /// The triangles of mesh `mesh` (0, or 1 for the falling mesh of `crossed`), `(T, 3)`,
    /// each oriented outward on the reference.
    #[pyo3(signature = (mesh=0))]
    fn triangles<'py>(&self, py: Python<'py>, mesh: i64) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let meshes = &self.ff.lattice().meshes;
        let m = Model::check_index("mesh", mesh, meshes.len())?;
        let tris = &meshes[m].triangles;
        let flat: Vec<i64> = tris.iter().flatten().map(|&i| i as i64).collect();
        let a = numpy::ndarray::Array2::from_shape_vec((tris.len(), 3), flat)
            .expect("three indices a triangle");
        Ok(numpy::PyArray::from_owned_array(py, a))
    }
}
