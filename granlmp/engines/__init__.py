"""The engines: one interface (:class:`~granlmp.engines.base.Engine`), one registry, one vocabulary.

    lammps    LAMMPS (velocity Verlet) through the lammps module, a worker process, or mpiexec
    rk4       the reference solver, classic RK4 at a fixed step (the paper's method)
    verlet    the reference solver, velocity Verlet at a fixed step (LAMMPS's integrator, on the same equations)
    dop853    the reference solver, DOP853 (adaptive, order 8) to a relative tolerance

What they share: the interface (base.py) and the series every one of them ends in (motion.py).

``granlmp run``, ``granlmp reference``, sweeps, ``granlmp stress`` and ``granlmp bench`` all run through
:func:`get`. The registry imports an engine only when it is asked for: this package is imported by the
LAMMPS worker process, which must stay free of numpy (lammps/worker.py).
"""

from __future__ import annotations

import importlib

from ..errors import SettingsError

#: Engine name -> (module, class, constructor arguments).
_REGISTRY = {
    "lammps": ("granlmp.engines.lammps.engine", "LammpsEngine", {}),
    "rk4": ("granlmp.engines.reference.engine", "ReferenceEngine", {"method": "rk4"}),
    "verlet": ("granlmp.engines.reference.engine", "ReferenceEngine", {"method": "verlet"}),
    "dop853": ("granlmp.engines.reference.engine", "ReferenceEngine", {"method": "dop853"}),
}
#: Every engine's name, in the order help texts list them.
ENGINE_NAMES = tuple(_REGISTRY)
#: DOP853's relative tolerance unless one is asked for: its error is then far below any other in the
#: comparisons (the ground truth of SPEC's error metric is an adaptive solution at rtol <= 1e-10).
DOP853_RTOL = 1e-12
#: The reference solver's engines ('granlmp reference --method'), and the one it uses unless told.
REFERENCE_METHODS = tuple(name for name, (_, _, kwargs) in _REGISTRY.items() if "method" in kwargs)
DEFAULT_REFERENCE = "dop853"
#: Costs per contact and step, seconds (validation/bench_kernels.md, the paper scene's medians): RK4 (four
#: right-hand sides), velocity Verlet, and LAMMPS's loop. What a run or a check is estimated to take before
#: it starts.
COST_S = {"rk4": 4 * 5.0e-9, "verlet": 5.5e-9, "lammps": 34.1e-9}
_made: dict = {}


def estimated_seconds(prepared, tau: float, dt_tau: float, method: str) -> float:
    """What ``method`` ('rk4', 'verlet', 'lammps') is expected to take (s) to step ``prepared`` over ``tau`` at
    ``dt_tau``: steps x contacts (pairs and bead-wall contacts of its network) x COST_S."""
    contacts = max(prepared.network.n_pairs + prepared.network.n_wall_contacts, 1)
    return tau / dt_tau * contacts * COST_S[method]


def get(name: str):
    """The engine called ``name``; SettingsError naming the valid ones if there is none."""
    if name not in _REGISTRY:
        raise SettingsError(f"{name!r} is not an engine. Please choose one of: {', '.join(ENGINE_NAMES)}")
    if name not in _made:
        module, cls, kwargs = _REGISTRY[name]
        _made[name] = getattr(importlib.import_module(module), cls)(**kwargs)
    return _made[name]


def fixed_step_engines() -> tuple[str, ...]:
    """The engines whose timestep is dt_tau (the ones a timestep study sweeps)."""
    return tuple(n for n in ENGINE_NAMES if get(n).fixed_step)


def run(engine: str, scene, out=None, settings=None, **options):
    """Run ``scene`` with the engine called ``engine``: :meth:`Engine.run <granlmp.engines.base.Engine.run>`."""
    return get(engine).run(scene, out, settings, **options)


def run_lammps(scene, out=None, settings=None, **options):
    """Run ``scene`` with LAMMPS (options: ``n_ranks``, ``binary_dump``; and ``force``, ``progress``, ``resume``)."""
    return get("lammps").run(scene, out, settings, **options)


def run_reference(scene, out=None, settings=None, *, method: str = DEFAULT_REFERENCE, **options):
    """Solve ``scene`` with the reference solver: ``method`` 'rk4' or 'verlet' (fixed step dt_tau) or 'dop853'
    (``rtol``)."""
    if method not in REFERENCE_METHODS:
        raise SettingsError(f"{method!r} is not a valid method. Please choose one of: {', '.join(REFERENCE_METHODS)}")
    if method != "dop853":
        options.pop("rtol", None)   # rk4 has no tolerance: an rtol passed along with it means nothing
    return get(method).run(scene, out, settings, **options)
