"""Sweeps: many variants of one scene, run in parallel, each finished point kept.

A sweep file (TOML) names a base scene and the parameters to vary::

    name = "mitigation"                 # optional; default: the file's stem
    base = "paper-heterogeneous"        # a preset, or a scene file (relative to this file)
    engine = "lammps"                   # or "rk4", "verlet", "dop853" (rtol); "reference" with method = ... also
                                        # works; "fastest": the cheapest that meets run.tol (granlmp.studies.fastest)
    keep_dump = false                   # the LAMMPS dump is removed once series.h5 holds the run
    keep_series = true                  # false: no run files, each point's result.json (its summary) only

    [run]                               # dt_tau, tau_end, frame_every_tau; or tol (chooses dt_tau)
    tau_end = 400

    [[grid]]                            # a cartesian product; several [[grid]] blocks are joined
    "kinds.light.radius_over_r1" = [0.3, 0.5, 0.8]
    "excitation.v0_bar" = [1e-4, 1e-3]
    [grid."layout.segments"]            # named values: the name labels the point in tables and plots
    paper = [{kind = "heavy", count = 7, coupled = true}, {kind = "light", count = 6}, ...]

    [[points]]                          # explicit points, added to the grid's
    "layout.segments" = {homogeneous = [{kind = "heavy", count = 20, coupled = true}]}

A parameter is a dotted path into the scene's plain data
(:meth:`Scene.to_dict`, list items by 0-based position, e.g.
``layout.segments.0.count``), ``kinds.<kind>.radius_over_r1`` (a radius in
units of the reference radius R1), ``run.<setting>``, ``engine``, ``method``
or ``rtol``; ``v0_bar`` and ``v0_m_s`` are short for ``excitation.*``.

Each point is an immutable state point: the resolved scene (kinds and
materials that no bead uses dropped), the run settings and the engine. The
sha256 of its canonical JSON names its directory ``DIR/points/<hash>/``: the
run directory of its engine's run (for LAMMPS: deck, log,
series.h5), with ``point.json`` (state point and parameters) and
``result.json`` (the analysis summary and timings). ``result.json`` is
written last, atomically, and is what marks a point finished: a re-run
skips such points and redoes every other one, so a sweep can be stopped at
any moment and started again. A failed point gets ``error.json`` instead and
does not stop the others. ``DIR/sweep.json`` lists the points,
``DIR/events.jsonl`` records each completion, and ``DIR/summary.csv`` /
``DIR/summary.h5`` tabulate every point.

Points run in worker processes that each load LAMMPS once
(:class:`~concurrent.futures.ProcessPoolExecutor` with an initializer), or on
any :class:`~concurrent.futures.Executor`, e.g. a Dask distributed client's
``get_executor()``. Dask workers should run one thread each (``--nthreads 1``):
a point keeps one core busy, and the LAMMPS library does not promise that
instances run safely side by side in threads of one process.

The package, a module a job:

    spec      the sweep file: parameters, grids and points, state points and their hashes
    resolve   one point's parameters -> its validated state point (scene, run settings, engine)
    store     the files of a sweep directory (manifest, point records, events, lock)
    runner    running the points: in a pool of processes or on any executor
    summary   status and the summary table (summary.csv, summary.h5)
    plot      its figures: a metric against one or two parameters

The runs are the engines' (:mod:`granlmp.engines`), the numbers :mod:`granlmp.analysis`'s.
"""

from __future__ import annotations

from ...lazy import exports
from .runner import SweepReport, prepare_worker, run_point, run_sweep
from .spec import HASH_LENGTH, Point, Sweep, canonical_json, load_sweep, state_hash, sweep_from_dict
from .store import (DONE, ERROR_FILE, EVENTS_FILE, FAILED, MANIFEST_FILE, PENDING, POINT_FILE, POINTS_DIR, RESULT_FILE,
                    SUMMARY_CSV, SUMMARY_H5, point_state, read_events)
from .summary import METRICS, status_text, summary_rows, sweep_status, write_summary


# plot_sweep loads matplotlib: on first use only (a sweep's worker processes never draw)
__getattr__, __dir__ = exports(__name__, {"plot_sweep": "plot"})


__all__ = ["SweepReport", "prepare_worker", "run_point", "run_sweep", "HASH_LENGTH", "Point", "Sweep", "canonical_json",
           "load_sweep", "state_hash", "sweep_from_dict", "DONE", "ERROR_FILE", "EVENTS_FILE", "FAILED",
           "MANIFEST_FILE", "PENDING", "POINT_FILE", "POINTS_DIR", "RESULT_FILE", "SUMMARY_CSV", "SUMMARY_H5",
           "point_state", "read_events", "METRICS", "status_text", "summary_rows", "sweep_status", "write_summary", "plot_sweep"]
