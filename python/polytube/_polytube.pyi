"""Type stubs of the extension module `polytube._polytube` (crates/python)."""

import os
from collections.abc import Callable, Sequence
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str
ENERGY_KEYS: list[str]
"""The keys of an energy breakdown: every term's, then ``total``."""
CHECKPOINT_VERSION: int
"""The version of the bytes ``checkpoint()`` writes: 2, polytube-io's checkpoint container
(the first version, 1, is still read)."""

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
ArrayLike = npt.ArrayLike
Diagonals = Literal["crossed", "zigzag", "uniform"]
Integrator = Literal["bbk", "baoab", "gjf"]
Precision = Literal["f64", "mixed"]
Initial = Literal["cylinder", "full", "arc", "zigzag", "helix", "random"]
Simd = Literal["baseline", "avx2", "avx512"]
ConfigLike = Any
"""A path to a TOML file, TOML text, a dict of the file's shape, or a ``Config``."""

class PolytubeError(ValueError):
    """Bad input: a parameter out of range, an array of the wrong shape, an unknown name,
    a corrupt checkpoint. The message is one line."""

class BlowUpError(RuntimeError):
    """The run blew up (a non-finite energy, or an edge past twice its rest length)."""

class Model:
    """The model: the ``[model]`` table's parameters (validated), lattice and energy.

    Vertex ``(k, j)`` (ring ``k = 0..2N``, column ``j = 0..P-1``) is row ``k*P + j``,
    and column 0's ``start`` = S rings above ``2N`` follow all of them (row
    ``(2N+1)*P + k - 2N - 1``); hinge ``(n, j)`` (section ``n = 0..N-1``) is the B2 edge
    from ``(2n+1, j)`` to its right partner (``(2n+1, j+1)``, and ``(2n+1+S, 0)`` for
    ``j = P-1``), hinge index ``n*P + j``.
    """

    def __init__(
        self,
        *,
        P: int = 13,
        N: int = 20,
        start: int = 0,
        diagonals: Diagonals = "crossed",
        mu_s: float = 4.0e4,
        mu_s4: float = 1000.0,
        mu_b1: float = 0.0,
        mu_b3: float = 1500.0,
        mu_b4: float = 500.0,
        A: float = 3350.0,
        B: float = 2960.0,
        C: float = 290.0,
        mu_c: float = 50.0,
        mu_l: float = 0.0,
    ) -> None: ...
    def replace(
        self,
        *,
        P: int = ...,
        N: int = ...,
        start: int = ...,
        diagonals: Diagonals = ...,
        mu_s: float = ...,
        mu_s4: float = ...,
        mu_b1: float = ...,
        mu_b3: float = ...,
        mu_b4: float = ...,
        A: float = ...,
        B: float = ...,
        C: float = ...,
        mu_c: float = ...,
        mu_l: float = ...,
    ) -> Model:
        """A copy with the given parameters changed."""
    @staticmethod
    def preset(name: str) -> Model:
        """The ``[model]`` table of a CLI preset (``polytube presets``)."""
    @staticmethod
    def preset_names() -> list[str]:
        """The preset names, the CLI's default first."""
    @staticmethod
    def from_config(config: ConfigLike) -> Model:
        """The ``[model]`` table of a run configuration (path, TOML text, dict, Config)."""
    def to_dict(self) -> dict[str, Any]:
        """The parameters with the keys of the ``[model]`` table."""
    def __eq__(self, other: object) -> bool: ...
    @property
    def P(self) -> int: ...
    @property
    def N(self) -> int: ...
    @property
    def start(self) -> int:
        """The helical start number S (0: the symmetric lattice)."""
    @property
    def diagonals(self) -> Diagonals: ...
    @property
    def mu_s(self) -> float: ...
    @property
    def mu_s4(self) -> float: ...
    @property
    def mu_b1(self) -> float: ...
    @property
    def mu_b3(self) -> float: ...
    @property
    def mu_b4(self) -> float: ...
    @property
    def A(self) -> float: ...
    @property
    def B(self) -> float: ...
    @property
    def C(self) -> float: ...
    @property
    def mu_c(self) -> float: ...
    @property
    def mu_l(self) -> float: ...
    @property
    def n_vertices(self) -> int:
        """(2N+1)·P + S."""
    @property
    def n_rings(self) -> int:
        """2N+1."""
    @property
    def n_hinges(self) -> int:
        """N·P."""
    @property
    def n_meshes(self) -> int:
        """2 for ``crossed``, else 1."""
    @property
    def radius(self) -> float:
        """Tube radius 1 / (2 sin(π/P))."""
    def reference_positions(self) -> F64:
        """The straight cylinder, ``(n_vertices, 3)``."""
    def energy(self, x: ArrayLike) -> dict[str, float]:
        """The energy at ``x`` by term: the ``ENERGY_KEYS``."""
    def forces(self, x: ArrayLike) -> F64:
        """−∇E at ``x``, ``(n_vertices, 3)``."""
    def energy_forces(self, x: ArrayLike) -> tuple[dict[str, float], F64]:
        """Both in one pass."""
    def hinge_sines(self, x: ArrayLike) -> F64:
        """Hinge sines ``(N, P)``, the mean over the meshes."""
    def hinge_sines_per_mesh(self, x: ArrayLike) -> F64:
        """Hinge sines of each mesh, ``(n_meshes, N, P)``."""
    def vertex_hinge_sines(self, x: ArrayLike) -> F64:
        """A hinge sine per vertex (the trajectories' ``s2``), ``(n_vertices,)``."""
    def vertex(self, k: int, j: int) -> int:
        """``k*P + j`` (``k <= 2N``; column 0's rings above ``2N`` follow every ring)."""
    def ring(self, k: int) -> I64:
        """Vertex indices of ring ``k``, ``(P,)``."""
    def protofilament(self, j: int) -> I64:
        """Vertex indices of column ``j``, ring 0 up, ``(2N+1,)`` (column 0: ``(2N+1+S,)``)."""
    def clamped(self, clamp_rings: int) -> int:
        """How many vertices ``clamp_rings`` clamped rings hold (the first in vertex order)."""
    def hinge_vertices(self, n: int, j: int) -> tuple[int, int]:
        """The two vertices of hinge ``(n, j)``."""
    def hinges(self) -> I64:
        """Every hinge's vertices, ``(N*P, 2)``, row ``n*P + j``."""
    def edges(self, kind: Literal["b1", "b2", "b3", "b4"]) -> I64:
        """The stretching edges of a type, ``(E, 2)``."""
    def triangles(self, mesh: int = 0) -> I64:
        """The triangles of a mesh, ``(4*N*P, 3)``, outward on the reference."""

class Simulation:
    """One replica's Langevin run (the ``[dynamics]`` table's keywords, with the values of
    the CLI's default preset ``wobble``). ``precision="mixed"`` runs the force
    kernel in single precision (positions, velocities, noise and integrator in double),
    as reproducibly as ``"f64"``; its checkpoints resume it in mixed precision."""

    def __init__(
        self,
        model: Model,
        *,
        T: float = 3.0,
        seed: int = 1,
        integrator: Integrator = "bbk",
        dt: float = 0.001,
        gamma: float = 1.0,
        m: float = 1.0,
        clamp_rings: int = 2,
        initial: Initial = "cylinder",
        steps: int = 20000,
        precision: Precision = "f64",
        replica: int = 0,
        positions: ArrayLike | None = None,
    ) -> None: ...
    def step(self, n: int = 1) -> None:
        """Advances ``n`` steps, GIL released, Ctrl-C checked between chunks."""
    def run(
        self,
        n: int | None = None,
        every: int | None = None,
        callback: Callable[[int, Simulation], Any] | None = None,
        reporters: Sequence[Any] | None = None,
    ) -> int:
        """Advances ``n`` steps (default: up to ``steps``), reporting to ``sim.reporters``
        and ``reporters`` (the protocol of ``polytube.Reporter``) and calling
        ``callback(step, sim)`` at every multiple of ``every``; ``False`` from it stops.
        Returns the steps taken."""
    @property
    def reporters(self) -> list[Any]:
        """The reporters every ``run`` and ``step`` call reports to (a list)."""
    @reporters.setter
    def reporters(self, reporters: Sequence[Any]) -> None: ...
    @property
    def T(self) -> float:
        """The bath temperature; settable (checked as ``dynamics.T``)."""
    @T.setter
    def T(self, value: float) -> None: ...
    @property
    def model(self) -> Model: ...
    @property
    def dynamics(self) -> dict[str, Any]: ...
    @property
    def precision(self) -> Precision:
        """The force kernel's arithmetic (``dynamics["precision"]``)."""
    @property
    def replica(self) -> int: ...
    @property
    def step_count(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def free_start(self) -> int:
        """clamp_rings·P (the clamped rings' vertices): the vertices before it never move."""
    @property
    def positions(self) -> F64:
        """``(n_vertices, 3)``, a read-only copy; settable (finite, clamped rows kept)."""
    @positions.setter
    def positions(self, x: ArrayLike) -> None: ...
    @property
    def velocities(self) -> F64:
        """``(n_vertices, 3)``, a read-only copy; settable (finite, clamped rows kept)."""
    @velocities.setter
    def velocities(self, v: ArrayLike) -> None: ...
    @property
    def forces(self) -> F64:
        """``(n_vertices, 3)``, a read-only copy."""
    @property
    def bias_energy(self) -> float | None:
        """The energy of the ``[bias]`` on φ, or ``None`` without one."""
    @property
    def energies(self) -> dict[str, float]:
        """The energy at the current positions, by term."""
    def hinge_sines(self) -> F64: ...
    def vertex_hinge_sines(self) -> F64: ...
    def kinetic_temperature(self) -> float: ...
    def checkpoint(self) -> bytes:
        """The whole state; ``Simulation.restore`` continues bit for bit (not under a bias)."""
    @staticmethod
    def restore(data: bytes) -> Simulation: ...
    @staticmethod
    def from_config(config: ConfigLike, replica: int = 0) -> Simulation:
        """The run of a configuration (its model, dynamics and bias), replica ``replica``."""
    def copy(self) -> Simulation: ...
    def __copy__(self) -> Simulation: ...
    def __deepcopy__(self, memo: Any) -> Simulation: ...

class Ensemble:
    """Replicas in SIMD lanes; replica ``r`` equals ``Simulation(..., replica=replicas[r])``
    bit for bit (in either precision). ``T`` and ``seed`` may be one value or one per
    replica. Replicas are stepped in groups of ``lanes``: 8 in ``"f64"``, 16 in
    ``"mixed"`` precision."""

    def __init__(
        self,
        model: Model,
        replicas: int | Sequence[int] = 8,
        *,
        T: float | Sequence[float] = 3.0,
        seed: int | Sequence[int] = 1,
        integrator: Integrator = "bbk",
        dt: float = 0.001,
        gamma: float = 1.0,
        m: float = 1.0,
        clamp_rings: int = 2,
        initial: Initial = "cylinder",
        steps: int = 20000,
        precision: Precision = "f64",
        positions: ArrayLike | None = None,
        simd: Simd | None = None,
    ) -> None: ...
    def step(self, n: int = 1) -> None: ...
    def run(
        self,
        n: int | None = None,
        every: int | None = None,
        callback: Callable[[int, Ensemble], Any] | None = None,
        reporters: Sequence[Any] | None = None,
    ) -> int: ...
    @property
    def reporters(self) -> list[Any]: ...
    @reporters.setter
    def reporters(self, reporters: Sequence[Any]) -> None: ...
    @property
    def T(self) -> F64:
        """Each replica's bath temperature, ``(R,)``; settable (one value or one each)."""
    @T.setter
    def T(self, value: float | Sequence[float]) -> None: ...
    def __len__(self) -> int: ...
    @property
    def model(self) -> Model: ...
    @property
    def replicas(self) -> list[int]: ...
    @property
    def dynamics(self) -> list[dict[str, Any]]: ...
    @property
    def precision(self) -> Precision:
        """The force kernel's arithmetic, the same for every replica."""
    @property
    def lanes(self) -> int:
        """Replicas per group of SIMD lanes: 8 in ``"f64"``, 16 in ``"mixed"``."""
    @property
    def step_count(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def simd(self) -> Simd: ...
    @simd.setter
    def simd(self, name: Simd) -> None: ...
    @property
    def positions(self) -> F64:
        """``(R, n_vertices, 3)``, a read-only copy; settable."""
    @positions.setter
    def positions(self, x: ArrayLike) -> None: ...
    @property
    def velocities(self) -> F64:
        """``(R, n_vertices, 3)``, a read-only copy; settable."""
    @velocities.setter
    def velocities(self, v: ArrayLike) -> None: ...
    @property
    def forces(self) -> F64: ...
    @property
    def energies(self) -> dict[str, F64]:
        """The ``ENERGY_KEYS``, each an ``(R,)`` array."""
    def hinge_sines(self) -> F64:
        """``(R, N, P)``."""
    def kinetic_temperature(self) -> F64: ...
    def simulation(self, r: int) -> Simulation:
        """Replica ``r`` as a Simulation continuing from the current state."""
    def checkpoint(self) -> bytes: ...
    @staticmethod
    def restore(data: bytes) -> Ensemble: ...

class Config:
    """A run configuration resolved as ``polytube run`` resolves it: ``config`` a path,
    TOML text, a dict of the file's shape, a Config or ``None`` (the default preset);
    ``preset`` and ``set`` are ``--preset`` and ``--set``."""

    def __init__(
        self,
        config: ConfigLike = None,
        *,
        preset: str | None = None,
        set: str | Sequence[str] | None = None,
    ) -> None: ...
    def replace(self, *set: str) -> Config:
        """A copy with ``table.key=value`` overrides applied."""
    def to_dict(self) -> dict[str, Any]:
        """``version``, ``model``, ``dynamics``, ``output``: every key."""
    def to_toml(self) -> str:
        """The ``config.toml`` text ``polytube run`` writes, byte for byte."""
    @property
    def model(self) -> Model: ...
    @property
    def dynamics(self) -> dict[str, Any]: ...
    @property
    def output(self) -> dict[str, Any]: ...
    @property
    def name(self) -> str:
        """The name of a default run directory (``runs/NAME-TIMESTAMP``)."""
    @staticmethod
    def preset_names() -> list[str]: ...
    @staticmethod
    def presets() -> dict[str, str]:
        """Preset name → one-line description."""
    def __getitem__(self, key: str) -> Any: ...
    def __eq__(self, other: object) -> bool: ...

class RunReporter:
    """Writes the run directory ``polytube run`` writes (byte for byte) of the Simulation
    or Ensemble it reports on; ``[output]`` from ``config`` or the keywords."""

    def __init__(
        self,
        out: str | os.PathLike[str],
        *,
        config: ConfigLike = None,
        trajectory_every: int | None = None,
        timeseries_every: int | None = None,
        checkpoint_every: int | None = None,
        checkpoint_seconds: int | None = None,
        progress: bool | None = None,
        force: bool = False,
    ) -> None: ...
    @property
    def out(self) -> str: ...
    @property
    def output(self) -> dict[str, Any]: ...
    @property
    def every(self) -> int:
        """The greatest common divisor of the output intervals that are on."""
    @property
    def summaries(self) -> list[dict[str, Any]]:
        """``summary.json`` of each replica once the run reached its steps."""
    def setup(self, sim: Simulation | Ensemble, steps: int | None = None) -> None: ...
    def report(self, sim: Simulation | Ensemble) -> None: ...
    def finish(self, sim: Simulation | Ensemble) -> None: ...
    def abort(self, sim: Simulation | Ensemble) -> None: ...

class _Frames:
    def __init__(self, path: str, vertices: int | None = None) -> None: ...
    def __iter__(self) -> _Frames: ...
    def __next__(self) -> tuple[int | None, float | None, F64, F64 | None]: ...

def _run(
    config: ConfigLike = None,
    out: str | None = None,
    replicas: int = 1,
    threads: int | None = None,
    force: bool = False,
    progress: bool = False,
    preset: str | None = None,
    set: str | Sequence[str] | None = None,
) -> tuple[str, list[dict[str, Any]]]: ...
def _resume(
    dir: str,
    threads: int | None = None,
    progress: bool = False,
    set: str | Sequence[str] | None = None,
) -> list[dict[str, Any]]: ...
def _read_timeseries(path: str) -> tuple[list[str], F64]: ...
def _run_config(dir: str) -> Config: ...
def _stop_requested() -> int | None: ...
def _analyze(
    dirs: Sequence[str],
    skip: int | None = None,
    fit_range: tuple[float, float] | None = None,
    bins: int = 50,
    kink_threshold: float | None = None,
    kink_orientation: str = "classified",
    out: str | None = None,
    figures: bool = False,
) -> tuple[dict[str, Any], dict[str, Any], str]: ...
def _three_circle(
    mu_s: float | None = None,
    P: int = 13,
    A: float = 3350.0,
    B: float = 2960.0,
    C: float = 290.0,
    scan: tuple[float, float, int] | None = None,
    log: bool = False,
) -> str: ...
def _kink(
    cp: float, w: float, length: float, P: int = 13, profile: bool = False, points: int = 201
) -> str: ...
def _kink_density(
    sections: int, temperature: float, p: float | None = None, barrier: float | None = None
) -> str: ...
def _rotor(
    kappa: float,
    sections: int,
    temperature: float,
    barrier: float = 0.0,
    P: int = 13,
    gamma: float = 1.0,
    mass: float = 1.0,
    from_arc: bool = False,
    clamp_rings: int = 0,
) -> str: ...
def _kink_deflection(kappa: float, sections: int, P: int = 13, points_per_d: int = 1) -> str: ...
def _hinge(
    A: float = 3350.0, B: float = 2960.0, C: float = 290.0, diagonals: str = "crossed"
) -> str: ...
def _minimize(
    config: ConfigLike = None,
    positions: ArrayLike | None = None,
    preset: str | None = None,
    set: str | Sequence[str] | None = None,
    ftol: float = 1e-6,
    max_steps: int = 50000,
) -> tuple[str, F64]: ...
def _ground_state(
    config: ConfigLike = None,
    preset: str | None = None,
    set: str | Sequence[str] | None = None,
    random_starts: int = 4,
    seed: int = 1,
    ftol: float = 1e-6,
) -> tuple[str, str, F64]: ...
def _sweep_plan(plan: str, out: str | None = None) -> tuple[str, list[tuple[int, str, str]]]: ...
def _sweep(
    plan: str, out: str | None = None, threads: int | None = None, progress: bool = False
) -> tuple[str, str]: ...
def _collect(dir: str) -> str: ...
def _umbrella(
    plan: str,
    out: str | None = None,
    threads: int | None = None,
    plain: Sequence[str] = (),
    setup_only: bool = False,
    analyze_only: bool = False,
    progress: bool = False,
) -> tuple[str, str | None]: ...
