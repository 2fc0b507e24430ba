//! Parameter sweeps: a plan (a grid of parameter points × replicas), its tasks, their
//! seeds, running them (locally in parallel, or one task per process on a cluster) and
//! collecting the finished tasks into one file.
//!
//! # The plan file
//!
//! ```toml
//! version = 1                      # optional; the only version read is 1
//! name = "wobble-scan"             # optional (default: the file's stem); names the
//!                                  # default output folder sweeps/NAME
//! base = "wobble"                  # a preset, or base_config = "path.toml" (relative
//!                                  # to the plan's folder); neither: the default preset
//! replicas = 4                     # optional, default 1: independent runs per point
//! seed = 1                         # optional, default 0: the plan's seed
//! [set]                            # fixed overrides for every point
//! "dynamics.steps" = 200000
//! [grid]                           # every combination of these values is a point
//! "model.N" = [10, 15, 20]
//! "dynamics.T" = [3.0, 6.0]
//! ```
//!
//! Keys of `[set]` and `[grid]` are the `table.key` names of `--set` (see
//! [`polytube_io::config`]); quoted (`"model.N" = …`) or dotted (`model.N = …`) both work.
//! Every `[grid]` value is a non-empty list of distinct values. `dynamics.seed` may not be
//! set: the plan derives it. A key may not be both in `[set]` and `[grid]`. Every point is
//! resolved and validated when the plan is read, so a bad plan (unknown key, empty list,
//! wrong type, out-of-range value at some point) is refused before anything runs, with
//! an [`InputError`](polytube_io::error::InputError) naming the plan file, the line and
//! the key.
//!
//! # Points and their order
//!
//! The grid's keys are taken in the order of the file (keys the scanner cannot place,
//! e.g. from an inline table, come last, by name); points are numbered row-major, the
//! first key varying slowest, like nested loops written in the file's order. With no
//! `[grid]` the plan has one point.
//!
//! # Seeds
//!
//! A point's `dynamics.seed` is derived from the plan's `seed` and the point's *parameter
//! values*, not its index: `splitmix64(seed ⊕ splitmix64(fnv1a(text)))` with the top bit
//! cleared (TOML integers are signed), where `text` is `key=value\n` for each grid key in
//! sorted order, the value in its canonical TOML form (`3` given for a float key is
//! `3.0`). So adding a value to a grid list, or reordering the keys, leaves every other
//! point's seed unchanged (its index and folder may move). `[set]` values do not enter the
//! seed: two plans that differ only there use common random numbers. Within a point, the
//! replica index selects the noise stream (`polytube_core::dynamics::noise_stream`), as
//! `polytube run --replicas` does. A replica's result is thus a function of (its point's
//! configuration, its replica index) alone: whatever the process, the machine's thread
//! count or the order in which tasks ran.
//!
//! # Layout of an output folder
//!
//! ```text
//! DIR/plan.toml                    the plan, copied
//! DIR/index.json                   every point: index, folder, parameters, seed, status
//! DIR/points/<index>-<slug>/       a run directory (config.toml; with one replica the
//!                                  run files, else replica-000/, replica-001/, … as
//!                                  `polytube run --replicas` writes them)
//! DIR/collected.json               after `collect`: every point's numbers
//! DIR/slurm.sh                     the job array's script (`--emit-slurm`)
//! DIR/slurm/                       its tasks' logs, and the collect's
//! ```
//!
//! A replica whose last run failed holds a `failure.json` (the error and the log of the
//! process that ran it) until it runs again; its point's status is then `failed`.
//!
//! `<index>` has at least three digits; `<slug>` joins `keyvalue` for each grid key
//! (`N10_T3.0`). A point folder is an ordinary run directory: `polytube run --resume` and
//! `polytube export-vtk` work on it.
//!
//! # Tasks
//!
//! A task is one point with all its replicas. [`Sweep::run_tasks`] runs any subset, its
//! (point, replica) pairs in parallel; a replica with a finished `summary.json` is
//! skipped, one with a checkpoint resumes, others start afresh. Fresh replicas run
//! together in SIMD lanes, up to `LANES` to a thread, when there are enough of them to pay
//! for a group (`rundir::lanes_pay_off`): those of one point and those of points whose
//! configurations differ only in T and seed (an N × T grid groups by N). The files are
//! the same, bit for bit. Tasks may run in any
//! order, in separate processes, on any machine that sees `DIR` (never the same task in
//! two processes at once). [`collect`] checks that every replica of every point finished
//! and writes `collected.json`, which depends only on the files of the run directories:
//! the same whatever order or process the tasks ran in. It holds, per replica, the
//! numbers of `summary.json` except the wall-clock ones (`wall_seconds`,
//! `steps_per_second`), all of which cover the whole run, resumed or not.
//!
//! A folder holds one plan: running a different plan into it is refused, except that
//! `[set]` values of `dynamics.steps` and the checkpoint and progress settings may change (more steps extend every
//! run from its checkpoint, as `polytube run --resume --set dynamics.steps=…` does).
//! `index.json` is rewritten by every process when it finishes; its statuses are a
//! snapshot of the files, which `collect` refreshes.
//!
//! To add a plan key: add it to `RawPlan`, to [`Plan`] and to [`Plan::same_sweep`].
//!
//! # Modules
//!
//! `plan` (the file read and checked, [`Plan::same_sweep`]), `grid` (the points, their
//! folders, seeds and configurations), `status` (how far a replica got, its failure,
//! `index.json`'s entries), `folder` (a plan bound to its output folder: setup,
//! `index.json`, the point folders), `tasks` ([`Sweep::run_tasks`], [`Sweep::run_parts`]),
//! `collect` ([`collect`]) and `slurm` (the job array: its tasks, one lane group each,
//! its script, [`emit_slurm`]).

mod collect;
mod folder;
mod grid;
mod plan;
mod slurm;
mod status;
mod tasks;
#[cfg(test)]
mod tests;

pub use collect::{collect, folder_plan};
pub use folder::Sweep;
pub use grid::point_seed;
pub(crate) use plan::PlanFile;
pub use plan::{Axis, Base, Plan, PointSpec};
pub use slurm::{check_time, emit_slurm, sh_quote, slurm_time, ArrayTask, Emitted, SlurmOptions};
pub use status::{replica_dirs, replica_state, Failure, PointStatus, ReplicaState};
pub use tasks::RunReport;

/// The only plan format version this program reads.
pub const PLAN_VERSION: u32 = 1;

/// Largest number of points a plan may have.
pub const MAX_POINTS: usize = 100_000;

/// Largest number of replicas per point.
pub const MAX_REPLICAS: usize = 10_000;

/// The format version of `collected.json` and `index.json`.
pub const COLLECTED_FORMAT: u32 = 1;

/// The names of the files of a sweep folder.
pub mod files {
    /// The copy of the plan.
    pub const PLAN: &str = "plan.toml";
    /// The list of points and their status.
    pub const INDEX: &str = "index.json";
    /// The merged results.
    pub const COLLECTED: &str = "collected.json";
    /// The folder of the point run directories.
    pub const POINTS: &str = "points";
    /// The folder of the job array's logs.
    pub const SLURM: &str = "slurm";
    /// The job array's script, written by [`emit_slurm`](super::emit_slurm).
    pub const SLURM_SCRIPT: &str = "slurm.sh";
    /// In a replica's run directory: why its last run failed (the error and the path of
    /// the log of the process that ran it), until it runs again.
    pub const FAILURE: &str = "failure.json";
}
