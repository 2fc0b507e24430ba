//! `polytube.Ensemble`: replicas of one model advanced together in SIMD lanes, the core's
//! [`Ensemble`].
//!
//! Replica r of `Ensemble(model, replicas=R, seed=s, ...)` has noise stream r of seed s
//! and reproduces `Simulation(model, seed=s, replica=r, ...)` bit for bit (the core's
//! guarantee: same kernel and integrator source on lanes, noise drawn in the same order).
//! `replicas` may also list the stream indices; `T` and `seed` may be one value or one
//! per replica (runs that differ only in T and seed share lanes). Arrays have the replica
//! as their first axis.

use crate::checkpoint;
use crate::convert::{self, bad, dyn_err, energy_dict_lanes, readonly, start_err};
use crate::model::{sizes_repr, Model};
use crate::runs::replica_count;
use crate::simulation::{
    check_checkpoint, check_clamped, dynamics_dict, DynamicsOptions, Simulation,
};
use crate::stepping;
use numpy::{PyArray1, PyArray3};
use polytube_core::params::DynamicsParams;
use polytube_core::vec3::V3;
use polytube_core::{Ensemble as CoreEnsemble, Simd};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

/// Replicas of one run advanced together in SIMD lanes.
///
/// `Ensemble(model, replicas=8, *, T=3.0, seed=1, ..., precision="f64", positions=None)`,
/// with the keyword arguments of `Simulation`; `replicas` is a count (streams 0…R−1) or a
/// list of stream indices; `T` and `seed` a value or a list with one per replica. The
/// replicas are stepped in groups of `lanes` (8 in `f64`, 16 in `mixed` precision).
#[pyclass(module = "polytube._polytube")]
pub struct Ensemble {
    ens: CoreEnsemble,
    model: Py<Model>,
    reporters: Py<PyList>,
}

/// A value or one value per replica.
fn per_replica<T: Copy>(
    what: &str,
    v: Option<&Bound<'_, PyAny>>,
    r: usize,
    one: impl Fn(&Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<Option<Vec<T>>> {
    let Some(v) = v else { return Ok(None) };
    if let Ok(x) = one(v) {
        return Ok(Some(vec![x; r]));
    }
    let items: Vec<Bound<'_, PyAny>> = v
        .try_iter()
        .map_err(|_| {
            bad(format!(
                "{what}: expected a number or a list of {r} numbers"
            ))
        })?
        .collect::<PyResult<_>>()?;
    if items.len() != r {
        return Err(bad(format!(
            "{what}: expected one value per replica ({r}), got {}",
            items.len()
        )));
    }
    items
        .iter()
        .map(&one)
        .collect::<PyResult<Vec<T>>>()
        .map(Some)
}

fn stack<'py>(py: Python<'py>, rows: Vec<Vec<V3>>) -> Bound<'py, PyArray3<f64>> {
    let (r, nv) = (rows.len(), rows.first().map_or(0, |x| x.len()));
    let flat: Vec<f64> = rows.into_iter().flatten().flatten().collect();
    convert::array_out(py, numpy::Ix3(r, nv, 3), flat)
}

fn simd_named(name: &str) -> PyResult<Simd> {
    Simd::ALL
        .into_iter()
        .find(|s| s.name() == name)
        .ok_or_else(|| bad(format!("simd {name:?}: expected baseline, avx2 or avx512")))
}

impl Ensemble {
    /// The core ensemble.
    pub fn core(&self) -> &CoreEnsemble {
        &self.ens
    }

    fn replica_index(&self, r: i64) -> PyResult<usize> {
        let len = self.ens.len();
        usize::try_from(r)
            .ok()
            .filter(|&u| u < len)
            .ok_or_else(|| bad(format!("replica {r}: expected 0 ≤ r < {len}")))
    }

    fn per<T>(&self, f: impl Fn(usize) -> T) -> Vec<T> {
        (0..self.ens.len()).map(f).collect()
    }

    /// An `(R, n_vertices, 3)` array of vectors, one list per replica, checked.
    fn rows_in(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec<V3>>> {
        let nv = self.ens.force_field().lattice().vertex_count();
        let flat = convert::floats_in(obj, what, &[self.ens.len(), nv, 3])?;
        Ok(flat
            .chunks_exact(3 * nv)
            .map(|r| r.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
            .collect())
    }

    /// Continues from `cps`, changed checkpoints of these replicas, on the same SIMD level.
    fn rebuild(&mut self, py: Python<'_>, cps: Vec<polytube_core::Checkpoint>) -> PyResult<()> {
        let simd = self.ens.simd();
        let mut ens = py
            .detach(|| CoreEnsemble::from_checkpoints(cps))
            .map_err(start_err)?;
        ens.set_simd(simd).map_err(dyn_err)?;
        self.ens = ens;
        Ok(())
    }
}

#[pymethods]
impl Ensemble {
    #[new]
    #[pyo3(signature = (model, replicas=None, *, T=None, seed=None, integrator=None, dt=None,
        gamma=None, m=None, clamp_rings=None, initial=None, steps=None, precision=None,
        positions=None, simd=None))]
    #[allow(non_snake_case)]
    fn new(
        py: Python<'_>,
        model: Bound<'_, Model>,
        replicas: Option<Bound<'_, PyAny>>,
        T: Option<Bound<'_, PyAny>>,
        seed: Option<Bound<'_, PyAny>>,
        integrator: Option<&str>,
        dt: Option<f64>,
        gamma: Option<f64>,
        m: Option<f64>,
        clamp_rings: Option<i64>,
        initial: Option<&str>,
        steps: Option<Bound<'_, PyAny>>,
        precision: Option<&str>,
        positions: Option<Bound<'_, PyAny>>,
        simd: Option<&str>,
    ) -> PyResult<Ensemble> {
        let streams: Vec<u64> = match &replicas {
            None => (0..8).collect(),
            Some(r) => match r.extract::<i64>() {
                Ok(n) => (0..replica_count(n)? as u64).collect(),
                Err(_) => r
                    .try_iter()
                    .map_err(|_| bad("replicas: expected a count or a list of stream indices"))?
                    .map(|i| convert::unsigned("replicas", &i?))
                    .collect::<PyResult<_>>()?,
            },
        };
        replica_count(streams.len() as i64)?;
        let nr = streams.len();
        let ts = per_replica("T", T.as_ref(), nr, |v| v.extract::<f64>())?;
        let seeds = per_replica("seed", seed.as_ref(), nr, |v| {
            convert::unsigned("dynamics.seed", v)
        })?;
        let base = DynamicsOptions {
            gamma,
            m,
            dt,
            integrator,
            clamp_rings,
            steps: steps
                .map(|s| convert::unsigned("dynamics.steps", &s))
                .transpose()?,
            initial,
            precision,
            ..DynamicsOptions::default()
        }
        .params()?;
        let runs: Vec<(DynamicsParams, u64)> = streams
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                let mut d = base.clone();
                if let Some(t) = &ts {
                    d.t = t[i];
                }
                if let Some(s) = &seeds {
                    d.seed = s[i];
                }
                (d, r)
            })
            .collect();
        let mm = model.get();
        for (d, _) in &runs {
            crate::config::check_limits(mm.params(), Some(d))?;
        }
        let x = positions.map(|p| mm.positions_in(&p)).transpose()?;
        let params = mm.params().clone();
        let mut ens = py
            .detach(|| CoreEnsemble::from_runs(&params, &runs, x))
            .map_err(start_err)?;
        if let Some(s) = simd {
            ens.set_simd(simd_named(s)?).map_err(dyn_err)?;
        }
        Ok(Ensemble {
            ens,
            model: model.unbind(),
            reporters: PyList::empty(py).unbind(),
        })
    }

    /// Advances every replica `n` steps (default 1), with the GIL released and Ctrl-C
    /// checked between chunks (as `Simulation.step`).
    #[pyo3(signature = (n=1))]
    fn step(slf: &Bound<'_, Self>, n: i64) -> PyResult<()> {
        stepping::step(slf, n)
    }

    /// Advances `n` steps (default: up to replica 0's `steps` in all), calling
    /// `callback(step, ensemble)` after every multiple of `every` (as `Simulation.run`).
    /// Returns the number of steps taken.
    #[pyo3(signature = (n=None, every=None, callback=None, reporters=None))]
    fn run(
        slf: &Bound<'_, Self>,
        n: Option<i64>,
        every: Option<i64>,
        callback: Option<Bound<'_, PyAny>>,
        reporters: Option<Bound<'_, PyAny>>,
    ) -> PyResult<u64> {
        stepping::run(slf, n, every, callback, reporters)
    }

    /// The reporters every `run` and `step` call reports to (before those passed to
    /// `run(reporters=…)`), as OpenMM's `simulation.reporters`: a list to append to.
    #[getter]
    fn get_reporters<'py>(&self, py: Python<'py>) -> Bound<'py, PyList> {
        self.reporters.bind(py).clone()
    }

    #[setter]
    fn set_reporters(&mut self, reporters: Bound<'_, PyAny>) -> PyResult<()> {
        self.reporters = stepping::reporter_list(&reporters)?.unbind();
        Ok(())
    }

    fn __len__(&self) -> usize {
        self.ens.len()
    }

    /// The model.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// The stream index of each replica.
    #[getter]
    fn replicas(&self) -> Vec<u64> {
        self.ens.replicas().to_vec()
    }

    /// The dynamics of each replica, as `[dynamics]` dicts.
    #[getter]
    fn dynamics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let ds = self
            .per(|r| dynamics_dict(py, self.ens.dynamics_of(r)))
            .into_iter()
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, ds)
    }

    /// The force kernel's arithmetic, the same for every replica: `f64` or `mixed`.
    #[getter]
    fn precision(&self) -> &'static str {
        self.ens.dynamics().precision.name()
    }

    /// Replicas per group of SIMD lanes: 8 in `f64`, 16 in `mixed` precision (the last
    /// group may be partly filled).
    #[getter]
    fn lanes(&self) -> usize {
        self.ens.lanes()
    }

    /// Steps taken (the same for every replica).
    #[getter]
    fn step_count(&self) -> u64 {
        self.ens.steps_done()
    }

    /// Time elapsed, step_count·dt.
    #[getter]
    fn time(&self) -> f64 {
        self.ens.time()
    }

    /// The instruction set the steps run on (`baseline`, `avx2`, `avx512`): the widest
    /// this CPU has unless set; every level gives the same bits.
    #[getter]
    fn get_simd(&self) -> &'static str {
        self.ens.simd().name()
    }

    #[setter]
    fn set_simd(&mut self, name: &str) -> PyResult<()> {
        self.ens.set_simd(simd_named(name)?).map_err(dyn_err)
    }

    /// Positions, `(R, n_vertices, 3)`: a read-only copy (set `ens.positions = x`).
    #[getter]
    fn get_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        readonly(stack(py, self.per(|r| self.ens.positions(r))))
    }

    /// Sets every replica's positions, `(R, n_vertices, 3)` (finite; the clamped vertices
    /// keep theirs), as `Simulation.positions`.
    #[setter]
    fn set_positions(&mut self, py: Python<'_>, x: Bound<'_, PyAny>) -> PyResult<()> {
        let rows = self.rows_in(&x, "positions")?;
        let fs = self.ens.free_start();
        let mut cps = self.per(|r| self.ens.checkpoint(r));
        for (r, (cp, x)) in cps.iter_mut().zip(rows).enumerate() {
            check_clamped(&format!("positions[{r}]"), &x, &cp.x, fs)?;
            cp.x = x;
        }
        self.rebuild(py, cps)
    }

    /// Velocities, `(R, n_vertices, 3)`: a read-only copy (set `ens.velocities = v`).
    #[getter]
    fn get_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        readonly(stack(py, self.per(|r| self.ens.velocities(r))))
    }

    /// Sets every replica's velocities, `(R, n_vertices, 3)` (finite; the clamped vertices
    /// keep theirs).
    #[setter]
    fn set_velocities(&mut self, py: Python<'_>, v: Bound<'_, PyAny>) -> PyResult<()> {
        let rows = self.rows_in(&v, "velocities")?;
        let fs = self.ens.free_start();
        let mut cps = self.per(|r| self.ens.checkpoint(r));
        for (r, (cp, v)) in cps.iter_mut().zip(rows).enumerate() {
            check_clamped(&format!("velocities[{r}]"), &v, &cp.v, fs)?;
            cp.v = v;
        }
        self.rebuild(py, cps)
    }

    /// Each replica's bath temperature, `(R,)` (`dynamics[r]["T"]`).
    #[getter(T)]
    fn get_t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        readonly(PyArray1::from_vec(
            py,
            self.per(|r| self.ens.dynamics_of(r).t),
        ))
    }

    /// Sets `T`: one value for every replica or one per replica (as `Simulation.T`).
    #[setter(T)]
    fn set_t(&mut self, py: Python<'_>, t: Bound<'_, PyAny>) -> PyResult<()> {
        let ts =
            per_replica("T", Some(&t), self.ens.len(), |v| v.extract::<f64>())?.unwrap_or_default();
        let mut cps = self.per(|r| self.ens.checkpoint(r));
        for (cp, t) in cps.iter_mut().zip(ts) {
            cp.dynamics.t = t;
        }
        self.rebuild(py, cps)
    }

    /// Forces at the current positions, `(R, n_vertices, 3)`: a read-only copy.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        readonly(stack(py, self.per(|r| self.ens.forces(r))))
    }

    /// The energies by term: a dict of the keys of `ENERGY_KEYS`, each an `(R,)` array.
    #[getter]
    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        energy_dict_lanes(py, &self.per(|r| self.ens.energy(r)))
    }

    /// The hinge sines of every replica, `(R, N, P)` (as `Model.hinge_sines`).
    fn hinge_sines<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let ff = self.model.get().force_field();
        let (n, p) = (ff.params().n, ff.params().p);
        let flat: Vec<f64> = self
            .per(|r| ff.hinge_sines(&self.ens.positions(r)))
            .into_iter()
            .flatten()
            .collect();
        convert::array_out(py, numpy::Ix3(self.ens.len(), n, p), flat)
    }

    /// Kinetic temperature of every replica, `(R,)` (as `Simulation.kinetic_temperature`).
    fn kinetic_temperature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.per(|r| self.ens.kinetic_temperature(r)))
    }

    /// Replica `r` as a `Simulation` of its own, continuing from the current state.
    fn simulation(&self, py: Python<'_>, r: i64) -> PyResult<Simulation> {
        let r = self.replica_index(r)?;
        let sim =
            polytube_core::Simulation::from_checkpoint(self.ens.checkpoint(r)).map_err(dyn_err)?;
        Simulation::wrap(py, sim)
    }

    /// Every replica's state as bytes; `Ensemble.restore` continues bit for bit.
    fn checkpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let cps = self.per(|r| self.ens.checkpoint(r));
        PyBytes::new(py, &checkpoint::encode_many(&cps))
    }

    /// The ensemble saved by `checkpoint()`, continuing bit for bit.
    #[staticmethod]
    fn restore(py: Python<'_>, data: &[u8]) -> PyResult<Ensemble> {
        let cps = checkpoint::decode_many(data)?;
        cps.iter().try_for_each(check_checkpoint)?;
        let ens = py
            .detach(|| CoreEnsemble::from_checkpoints(cps))
            .map_err(start_err)?;
        let model = Py::new(py, Model::from_params(ens.force_field().params())?)?;
        Ok(Ensemble {
            ens,
            model,
            reporters: PyList::empty(py).unbind(),
        })
    }

    fn __repr__(&self) -> String {
        let d = self.ens.dynamics();
        let m = self.ens.force_field().params();
        format!(
            "Ensemble({}, replicas={}, integrator={:?}, precision={:?}, lanes={}, simd={:?}, \
             step_count={})",
            sizes_repr(m),
            self.ens.len(),
            d.integrator.name(),
            d.precision.name(),
            self.ens.lanes(),
            self.ens.simd().name(),
            self.ens.steps_done()
        )
    }
}

stepping::stepped!(Ensemble, ens);
