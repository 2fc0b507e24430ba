"""polytube: polymorphic tubular lattices from Python.

Bindings of the Rust crate ``polytube-core`` (the model of Kahraman, Mohrbach, Müller and
Kulić, *Confotronic Dynamics of Tubular Lattices*): every number comes from the same code
as the ``polytube`` command-line program, bit for bit.

- :class:`Model`: the parameters of the ``[model]`` table, validated, with the lattice
  and its energy: ``energy(x)`` by term, ``forces(x)``, ``hinge_sines(x)`` and the index
  maps (``ring``, ``protofilament``, ``hinge_vertices``, ...).
- :class:`Simulation`: one replica's Langevin run (``[dynamics]`` keywords), stepped with
  the GIL released and interruptible by Ctrl-C; ``run(n, every=k, callback=f)``,
  ``checkpoint()`` / ``Simulation.restore(data)``.
- :class:`Ensemble`: replicas in SIMD lanes, replica ``r`` equal to
  ``Simulation(..., replica=r)`` bit for bit.
- :class:`PolytubeError` (a ``ValueError``) for bad input, :class:`BlowUpError` (a
  ``RuntimeError``) for a run that blew up.

Positions are ``(n_vertices, 3)`` float64 arrays in SPEC vertex order: vertex ``(k, j)``
(ring ``k = 0..2N``, column ``j = 0..P-1``) is row ``k*P + j``.
"""

from ._polytube import (
    CHECKPOINT_VERSION,
    ENERGY_KEYS,
    BlowUpError,
    Ensemble,
    Model,
    PolytubeError,
    Simulation,
    __version__,
)

__all__ = [
    "CHECKPOINT_VERSION",
    "ENERGY_KEYS",
    "BlowUpError",
    "Ensemble",
    "Model",
    "PolytubeError",
    "Simulation",
    "__version__",
]
