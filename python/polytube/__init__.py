"""polytube: polymorphic tubular lattices from Python.

Bindings of the Rust crate ``polytube-core`` (the model of Kahraman, Mohrbach, Müller and
Kulić, *Confotronic Dynamics of Tubular Lattices*): every number comes from the same code
as the ``polytube`` command-line program, bit for bit.

- :class:`Model`: the parameters of the ``[model]`` table, validated, with the lattice
  and its energy: ``energy(x)`` by term, ``forces(x)``, ``hinge_sines(x)`` and the index
  maps (``ring``, ``protofilament``, ``hinge_vertices``, ...).
- :class:`Simulation`: one replica's Langevin run (``[dynamics]`` keywords), stepped with
  the GIL released and interruptible by Ctrl-C; ``run(n, reporters=[...])`` (or
  ``sim.reporters``), ``run(n, every=k, callback=f)``, ``checkpoint()`` /
  ``Simulation.restore(data)``.
- Reporters (:class:`Reporter`, the protocol): :class:`RunReporter` writes the run
  directory ``polytube run`` writes, byte for byte; :class:`ProgressReporter` shows
  progress (tqdm when installed).
- :class:`Ensemble`: replicas in SIMD lanes, replica ``r`` equal to
  ``Simulation(..., replica=r)`` bit for bit.
- :class:`Config`: a run configuration (``[model]``, ``[dynamics]``, ``[output]``)
  resolved as ``polytube run`` resolves it, from a file, TOML text, a dict or a preset.
- :func:`run` / :func:`resume`: run directories, the CLI's files byte for byte, the GIL
  released and Ctrl-C leaving a resumable directory; :func:`open_run` reads one back
  (configuration, time series, frames, summary).
- :func:`analyze`: ``polytube analyze``'s report as a dict, with the figures' data
  (kymograph, kink tracks, φ(t)) as numpy arrays.
- :func:`minimize`, :func:`ground_state`, :func:`sweep` (:func:`sweep_plan`,
  :func:`collect`) and :func:`umbrella`: the CLI's tools, by the same library calls.
- :mod:`polytube.theory`: the ``polytube theory`` models; :func:`to_ase`: a frame as
  ``ase.Atoms``.
- :class:`PolytubeError` (a ``ValueError``) for bad input, :class:`BlowUpError` (a
  ``RuntimeError``) for a run that blew up.

Positions are ``(n_vertices, 3)`` float64 arrays in the vertex order of docs/model.md:
vertex ``(k, j)`` (ring ``k = 0..2N``, column ``j = 0..P-1``) is row ``k*P + j``, and
column 0's S rings above ``2N`` (``Model.start`` = S) follow all of them.
"""

from . import theory
from ._analysis import Analysis, analyze
from ._ase import to_ase
from ._polytube import (
    CHECKPOINT_VERSION,
    ENERGY_KEYS,
    BlowUpError,
    Config,
    Ensemble,
    Model,
    PolytubeError,
    Simulation,
    __version__,
)
from ._reporters import ProgressReporter, Reporter, RunReporter, TemperatureRamp
from ._runs import Run, open_run, resume, run
from ._tools import (
    GroundState,
    Minimized,
    SweepPoint,
    collect,
    ground_state,
    minimize,
    sweep,
    sweep_plan,
    umbrella,
)

__all__ = [
    "CHECKPOINT_VERSION",
    "ENERGY_KEYS",
    "Analysis",
    "BlowUpError",
    "Config",
    "Ensemble",
    "GroundState",
    "Minimized",
    "Model",
    "PolytubeError",
    "ProgressReporter",
    "Reporter",
    "Run",
    "RunReporter",
    "Simulation",
    "SweepPoint",
    "TemperatureRamp",
    "__version__",
    "analyze",
    "collect",
    "ground_state",
    "minimize",
    "open_run",
    "resume",
    "run",
    "sweep",
    "sweep_plan",
    "theory",
    "to_ase",
    "umbrella",
]
