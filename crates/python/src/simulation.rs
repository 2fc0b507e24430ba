//! `polytube.Simulation`: one replica's Langevin run, the core's [`Simulation`].
//!
//! Keyword arguments are the keys of the configuration's `[dynamics]` table
//! (docs/configuration.md), with the values of the CLI's default preset (`wobble`,
//! [`default_dynamics`]): so `Simulation(Model())` is the run `polytube run` makes, and
//! `Simulation(Model(**cfg["model"]), **cfg["dynamics"])` the run of a `config.toml`. `replica` selects the noise stream (replica r of a CLI run with
//! `--replicas`, or lane r of an [`crate::ensemble::Ensemble`]).
//!
//! Stepping releases the GIL and checks for Ctrl-C between chunks ([`crate::stepping`]).

use crate::checkpoint;
use crate::convert::{self, bad, energy_dict, readonly, start_err, vectors_out};
use crate::model::{sizes_repr, Model};
use crate::stepping;
use numpy::{PyArray1, PyArray2};
use polytube_core::params::{DynamicsParams, IntegratorKind};
use polytube_core::vec3::V3;
use polytube_core::{Checkpoint, Simulation as CoreSimulation};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

/// The optional `[dynamics]` keyword arguments of `Simulation` and `Ensemble`.
#[derive(Default)]
pub struct DynamicsOptions<'a> {
    /// `T`.
    pub t: Option<f64>,
    /// `gamma`.
    pub gamma: Option<f64>,
    /// `m`.
    pub m: Option<f64>,
    /// `dt`.
    pub dt: Option<f64>,
    /// `integrator`.
    pub integrator: Option<&'a str>,
    /// `seed`.
    pub seed: Option<u64>,
    /// `clamp_rings`.
    pub clamp_rings: Option<i64>,
    /// `steps`.
    pub steps: Option<u64>,
    /// `initial`.
    pub initial: Option<&'a str>,
    /// `precision`.
    pub precision: Option<&'a str>,
}

impl DynamicsOptions<'_> {
    /// The dynamics: the `[dynamics]` table of the CLI's default preset
    /// ([`default_dynamics`]), these values laid over it (validated later, against the
    /// model, by the core).
    pub fn params(&self) -> PyResult<DynamicsParams> {
        let mut d = default_dynamics()?;
        if let Some(v) = self.t {
            d.t = v;
        }
        if let Some(v) = self.gamma {
            d.gamma = v;
        }
        if let Some(v) = self.m {
            d.m = v;
        }
        if let Some(v) = self.dt {
            d.dt = v;
        }
        if let Some(v) = self.integrator {
            d.integrator = convert::integrator(v)?;
        }
        if let Some(v) = self.seed {
            d.seed = v;
        }
        if let Some(v) = self.clamp_rings {
            d.clamp_rings = convert::count("dynamics.clamp_rings", v)?;
        }
        if let Some(v) = self.steps {
            d.steps = v;
        }
        if let Some(v) = self.initial {
            d.initial = convert::initial_shape(v)?;
        }
        if let Some(v) = self.precision {
            d.precision = convert::precision(v)?;
        }
        Ok(d)
    }
}

/// The dynamics of `Simulation(model)`: the `[dynamics]` table of the CLI's default
/// preset (`polytube run` without a configuration), so that `Simulation(Model())` is the
/// run `polytube run` makes; a configuration file without a preset starts from the
/// core's [`DynamicsParams::default`] instead (no clamped ring).
pub fn default_dynamics() -> PyResult<DynamicsParams> {
    polytube_io::presets::preset(polytube_io::presets::DEFAULT_PRESET)
        .map(|c| c.dynamics)
        .map_err(crate::config::config_err)
}

/// The dynamics as a dict with the keys of the `[dynamics]` table.
pub fn dynamics_dict<'py>(py: Python<'py>, d: &DynamicsParams) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("T", d.t)?;
    out.set_item("gamma", d.gamma)?;
    out.set_item("m", d.m)?;
    out.set_item("dt", d.dt)?;
    out.set_item("integrator", d.integrator.name())?;
    out.set_item("seed", d.seed)?;
    out.set_item("clamp_rings", d.clamp_rings)?;
    out.set_item("steps", d.steps)?;
    out.set_item("initial", d.initial.name())?;
    out.set_item("precision", d.precision.name())?;
    Ok(out)
}

/// Checks what the core's `from_checkpoint` takes on trust: every per-vertex list has a
/// row per vertex (the integrator's pending noise only for `bbk`).
pub fn check_checkpoint(cp: &Checkpoint) -> PyResult<()> {
    let nv = cp.model.vertex_count();
    let pending = if cp.dynamics.integrator == IntegratorKind::Bbk {
        nv
    } else {
        0
    };
    if cp.x.len() != nv || cp.v.len() != nv || cp.pending.len() != pending {
        return Err(bad(format!(
            "checkpoint: {} positions, {} velocities and {} pending noise rows for a model \
             of {nv} vertices ({} integrator)",
            cp.x.len(),
            cp.v.len(),
            cp.pending.len(),
            cp.dynamics.integrator.name()
        )));
    }
    Ok(())
}

/// A Langevin run of one replica: positions, velocities, forces, noise stream.
///
/// `Simulation(model, *, T=3.0, seed=1, integrator="bbk", dt=0.001, gamma=1.0, m=1.0,
/// clamp_rings=2, initial="cylinder", steps=20000, precision="f64", replica=0,
/// positions=None)`: the default preset's dynamics. `precision="mixed"` runs the force kernel in single precision
/// (positions, velocities, noise and integrator in double; docs/model.md, "Mixed
/// precision"); such a run is as reproducible as one in `f64` and its checkpoint resumes it
/// in mixed precision.
#[pyclass(module = "polytube._polytube")]
pub struct Simulation {
    sim: CoreSimulation,
    model: Py<Model>,
    reporters: Py<PyList>,
}

impl Simulation {
    /// Wraps a core simulation, with a `Model` of its parameters.
    pub fn wrap(py: Python<'_>, sim: CoreSimulation) -> PyResult<Simulation> {
        let model = Py::new(py, Model::from_params(sim.force_field().params())?)?;
        Ok(Simulation {
            sim,
            model,
            reporters: PyList::empty(py).unbind(),
        })
    }

    /// The core simulation.
    pub fn core(&self) -> &CoreSimulation {
        &self.sim
    }

    /// Continues from `cp`, a changed checkpoint of this simulation, under the same bias.
    fn rebuild(&mut self, py: Python<'_>, cp: Checkpoint) -> PyResult<()> {
        let bias = self.sim.bias().copied();
        let sim = py
            .detach(|| CoreSimulation::from_checkpoint(cp).and_then(|s| s.with_bias(bias)))
            .map_err(start_err)?;
        self.sim = sim;
        Ok(())
    }
}

/// Checks new positions or velocities against the current ones: the clamped vertices
/// (the first `free_start`) keep theirs.
pub fn check_clamped(what: &str, new: &[V3], old: &[V3], free_start: usize) -> PyResult<()> {
    if let Some(i) = (0..free_start).find(|&i| new[i] != old[i]) {
        return Err(bad(format!(
            "{what}: row {i} is a clamped vertex (rows 0 to {} are, clamp_rings), which \
             keeps its {what}: give the current values there",
            free_start - 1
        )));
    }
    Ok(())
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (model, *, T=None, seed=None, integrator=None, dt=None, gamma=None,
        m=None, clamp_rings=None, initial=None, steps=None, precision=None, replica=None,
        positions=None))]
    #[allow(non_snake_case)]
    fn new(
        py: Python<'_>,
        model: Bound<'_, Model>,
        T: Option<f64>,
        seed: Option<Bound<'_, PyAny>>,
        integrator: Option<&str>,
        dt: Option<f64>,
        gamma: Option<f64>,
        m: Option<f64>,
        clamp_rings: Option<i64>,
        initial: Option<&str>,
        steps: Option<Bound<'_, PyAny>>,
        precision: Option<&str>,
        replica: Option<Bound<'_, PyAny>>,
        positions: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Simulation> {
        let opts = DynamicsOptions {
            t: T,
            gamma,
            m,
            dt,
            integrator,
            seed: seed
                .map(|s| convert::unsigned("dynamics.seed", &s))
                .transpose()?,
            clamp_rings,
            steps: steps
                .map(|s| convert::unsigned("dynamics.steps", &s))
                .transpose()?,
            initial,
            precision,
        };
        let dynamics = opts.params()?;
        let replica = replica
            .map(|r| convert::unsigned("replica", &r))
            .transpose()?
            .unwrap_or(0);
        let m = model.get();
        crate::config::check_limits(m.params(), Some(&dynamics))?;
        let x = positions.map(|p| m.positions_in(&p)).transpose()?;
        let params = m.params().clone();
        let sim = py
            .detach(|| CoreSimulation::new(&params, &dynamics, replica, x))
            .map_err(start_err)?;
        Ok(Simulation {
            sim,
            model: model.unbind(),
            reporters: PyList::empty(py).unbind(),
        })
    }

    /// The run of a configuration (a path to a TOML file, TOML text, a dict of the file's
    /// shape or a `Config`, resolved as `polytube run` resolves it): its model and
    /// dynamics, replica `replica` (the noise stream of `replica-NNN` of a run with
    /// `--replicas`), with the configuration's `[bias]` on φ if it has one (an umbrella
    /// window). Its final positions are those of the CLI's `final.xyz`.
    #[staticmethod]
    #[pyo3(signature = (config, replica=0))]
    fn from_config(py: Python<'_>, config: Bound<'_, PyAny>, replica: u64) -> PyResult<Simulation> {
        let (cfg, _) = crate::config::resolve(Some(&config), None, &[])?;
        let bias = polytube_runs::umbrella::bias_of(&cfg).map_err(|e| bad(e.to_string()))?;
        let sim = py
            .detach(|| CoreSimulation::new_biased(&cfg.model, &cfg.dynamics, replica, bias))
            .map_err(start_err)?;
        Simulation::wrap(py, sim)
    }

    /// The energy of the bias on φ at the current positions, kB·T0 (`None` without a
    /// bias). It is not one of `energies`' terms, as in `polytube energy`'s `bias`.
    #[getter]
    fn bias_energy(&self) -> Option<f64> {
        self.sim.bias_energy()
    }

    /// Advances `n` steps (default 1), with the GIL released; Ctrl-C raises
    /// `KeyboardInterrupt` within a fraction of a second, leaving the simulation at the
    /// step it reached. A blow-up raises `BlowUpError`.
    #[pyo3(signature = (n=1))]
    fn step(slf: &Bound<'_, Self>, n: i64) -> PyResult<()> {
        stepping::step(slf, n)
    }

    /// Advances `n` steps (default: up to `steps` in all), calling `callback(step, sim)`
    /// after every step that is a multiple of `every` (the absolute step count; `every`
    /// is required with a callback). A callback returning `False` stops the run; its
    /// exceptions propagate. Returns the number of steps taken.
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

    /// The model.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// The dynamics as a dict with the keys of the `[dynamics]` table.
    #[getter]
    fn dynamics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        dynamics_dict(py, self.sim.dynamics())
    }

    /// The force kernel's arithmetic: `f64` or `mixed` (as `dynamics["precision"]`).
    #[getter]
    fn precision(&self) -> &'static str {
        self.sim.dynamics().precision.name()
    }

    /// The noise stream's replica index.
    #[getter]
    fn replica(&self) -> u64 {
        self.sim.replica()
    }

    /// Steps taken.
    #[getter]
    fn step_count(&self) -> u64 {
        self.sim.steps_done()
    }

    /// Time elapsed, step_count·dt, in τ.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Index of the first free vertex (clamp_rings·P); the vertices before it never move.
    #[getter]
    fn free_start(&self) -> usize {
        self.sim.free_start()
    }

    /// Positions, `(n_vertices, 3)`: a read-only copy (writing into it raises; set
    /// `sim.positions = x` to change them).
    #[getter]
    fn get_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(vectors_out(py, self.sim.positions()))
    }

    /// Sets the positions (`(n_vertices, 3)`, finite; the clamped vertices keep theirs):
    /// the forces are those of the new positions, velocities, step and noise stream stay.
    #[setter]
    fn set_positions(&mut self, py: Python<'_>, x: Bound<'_, PyAny>) -> PyResult<()> {
        let x = self.model.get().positions_in(&x)?;
        check_clamped("positions", &x, self.sim.positions(), self.sim.free_start())?;
        let mut cp = self.sim.checkpoint();
        cp.x = x;
        self.rebuild(py, cp)
    }

    /// Velocities, `(n_vertices, 3)`: a read-only copy (set `sim.velocities = v`).
    #[getter]
    fn get_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(vectors_out(py, self.sim.velocities()))
    }

    /// Sets the velocities (`(n_vertices, 3)`, finite; the clamped vertices keep theirs, 0).
    #[setter]
    fn set_velocities(&mut self, py: Python<'_>, v: Bound<'_, PyAny>) -> PyResult<()> {
        let nv = self.sim.positions().len();
        let v = convert::vectors_in(&v, "velocities", nv)?;
        check_clamped(
            "velocities",
            &v,
            self.sim.velocities(),
            self.sim.free_start(),
        )?;
        let mut cp = self.sim.checkpoint();
        cp.v = v;
        self.rebuild(py, cp)
    }

    /// The bath temperature `T` (kB·T in units of kB·T0, `dynamics["T"]`).
    #[getter(T)]
    fn get_t(&self) -> f64 {
        self.sim.dynamics().t
    }

    /// Sets `T` (checked as `dynamics.T`): the noise of the following steps has the new
    /// width (with `bbk`, the noise already drawn for the next half-kick keeps the old).
    #[setter(T)]
    fn set_t(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        let mut cp = self.sim.checkpoint();
        cp.dynamics.t = t;
        self.rebuild(py, cp)
    }

    /// Forces at the current positions, `(n_vertices, 3)`: a read-only copy.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(vectors_out(py, self.sim.forces()))
    }

    /// The energy at the current positions, by term (the keys of `ENERGY_KEYS`): computed
    /// with the forces at every step, a property as `forces` is.
    #[getter]
    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        energy_dict(py, self.sim.energy())
    }

    /// The hinge sines at the current positions, `(N, P)` (as `Model.hinge_sines`).
    fn hinge_sines<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = self.model.get();
        m.hinge_array(py, m.force_field().hinge_sines(self.sim.positions()))
    }

    /// A hinge sine per vertex, `(n_vertices,)` (as `Model.vertex_hinge_sines`).
    fn vertex_hinge_sines<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let ff = self.model.get().force_field();
        PyArray1::from_vec(
            py,
            ff.vertex_hinge_sines(&ff.hinge_sines(self.sim.positions())),
        )
    }

    /// Kinetic temperature Σ m v² / (3 n_free) over the free vertices.
    fn kinetic_temperature(&self) -> f64 {
        self.sim.kinetic_temperature()
    }

    /// The whole state as bytes (see `polytube_python::checkpoint` for the layout);
    /// `Simulation.restore` continues the run bit for bit. A simulation under a bias on φ
    /// raises `ValueError`: the bytes would not carry the bias (a run directory's
    /// checkpoint takes it from its `config.toml`; use `polytube.run` for windows).
    fn checkpoint<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        if self.sim.bias().is_some() {
            return Err(bad(
                "this simulation runs under a bias on phi ([bias]), which a checkpoint does not \
                 carry: run umbrella windows as run directories (polytube.run), which resume \
                 with their config.toml",
            ));
        }
        Ok(PyBytes::new(
            py,
            &checkpoint::encode_one(&self.sim.checkpoint()),
        ))
    }

    /// The simulation saved by `checkpoint()`, continuing bit for bit.
    #[staticmethod]
    fn restore(py: Python<'_>, data: &[u8]) -> PyResult<Simulation> {
        let cp = checkpoint::decode_one(data)?;
        check_checkpoint(&cp)?;
        let sim = py
            .detach(|| CoreSimulation::from_checkpoint(cp))
            .map_err(start_err)?;
        Simulation::wrap(py, sim)
    }

    /// An independent copy of the whole state (it continues as this one would).
    fn copy(&self, py: Python<'_>) -> Simulation {
        Simulation {
            sim: self.sim.clone(),
            model: self.model.clone_ref(py),
            reporters: PyList::empty(py).unbind(),
        }
    }

    fn __copy__(&self, py: Python<'_>) -> Simulation {
        self.copy(py)
    }

    fn __deepcopy__(&self, py: Python<'_>, _memo: &Bound<'_, PyAny>) -> Simulation {
        self.copy(py)
    }

    fn __repr__(&self) -> String {
        let d = self.sim.dynamics();
        let m = self.sim.force_field().params();
        format!(
            "Simulation({}, T={}, seed={}, replica={}, integrator={:?}, precision={:?}, \
             step_count={})",
            sizes_repr(m),
            d.t,
            d.seed,
            self.sim.replica(),
            d.integrator.name(),
            d.precision.name(),
            self.sim.steps_done()
        )
    }
}

stepping::stepped!(Simulation, sim);
