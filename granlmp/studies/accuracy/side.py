"""The reference side of one checked run: the work, wherever it runs (in a process of its own: side_process.py).

:class:`ReferenceSide` holds what a run's check builds between its calls: the horizon, the RK4 reference up to
it, and the ensemble's members at one dt. Its calls are those of the policies of granlmp/studies/accuracy/
plan.py:

    measure   before LAMMPS, on every core: the horizon (two members at the error model's dt), the reference
              up to it, velocity Verlet's trials against it; the measured dt
    beside    beside LAMMPS, on one core: the horizon and the reference if not measured yet, then the
              ensemble's members past the horizon at the run's dt (where a whole window lies past it)
    choose    after a run above tol: the dt that meets it, by trials against the same reference

Each returns plain, picklable objects (Horizon, Reference, Choice, Observed), and raises the reference's own
errors (InstabilityError, ModelBreakdown) where it cannot follow the scene.
"""

from __future__ import annotations

from ...engines.reference.interrupt import StopFlag
from ...errors import GranlmpError
from . import horizon as hz
from .check import has_statistics
from .reference import choose_dt, reference_solution


class ReferenceSide:
    """The reference side of a run of ``p`` on the frame grid ``grid`` at tolerance ``tol``."""

    def __init__(self, p, grid, tol: float):
        self.p, self.grid, self.tol = p, grid, tol
        self.stop = StopFlag()
        self.horizon = None
        self.reference = None
        self._members = None   # Members at one dt, measured to the horizon (continued for the ensemble)

    def _find_horizon(self, dt_tau: float, frame_stride: int, threads: int | None) -> None:
        self._members = hz.Members(self.p, self.grid, self.tol, dt_tau, frame_stride, self.stop)
        self.horizon = self._members.find_horizon(threads=threads)

    def measure(self, dt_tau: float, frame_stride: int):
        """(horizon, reference, choice): the horizon at ``dt_tau``, the reference up to it, the trials' dt (their
        first at ``dt_tau``), on every core."""
        self._find_horizon(dt_tau, frame_stride, None)
        self.reference = reference_solution(self.p, self.grid, self.tol, until_tau=self.horizon.within(self.grid.tau_end),
                                            stop=self.stop)
        choice = choose_dt(self.p, self.grid, self.reference, self.tol, first_dt=dt_tau, stop=self.stop)
        return self.horizon, self.reference, choice

    def beside(self, dt_tau: float, frame_stride: int, ensemble: bool):
        """(horizon, reference, members, note) of a run at ``dt_tau``, on one core: the horizon and the reference
        unless measured, then (``ensemble``, and a whole window past the horizon) the members' Observed to the
        run's end at ``dt_tau``; ``note`` says what of it could not be made."""
        notes = []
        if self.horizon is None:
            self._find_horizon(dt_tau, frame_stride, 1)
            try:
                self.reference = reference_solution(self.p, self.grid, self.tol,
                                                    until_tau=self.horizon.within(self.grid.tau_end), stop=self.stop,
                                                    threads=1)
            except GranlmpError as exc:   # ModelBreakdown, or no dt meets the estimate: the run keeps its result
                notes.append(f"no pointwise reference ({exc})")
        observed = None
        if ensemble and has_statistics(self.p, self.horizon, self.grid.tau_end):
            members = self._members
            if members is None or members.dt_tau != dt_tau:   # the ensemble at the run's dt, from t = 0
                members = hz.Members(self.p, self.grid, self.tol, dt_tau, frame_stride, self.stop)
                members.horizon = self.horizon
            try:
                observed = members.run_to_end(threads=1)
            except GranlmpError as exc:
                notes.append(f"no ensemble past the horizon ({exc})")
        return self.horizon, self.reference, observed, "; ".join(notes)

    def choose(self, first_dt: float):
        """The Choice that meets tol against the reference, by trials from ``first_dt``."""
        return choose_dt(self.p, self.grid, self.reference, self.tol, first_dt=first_dt, stop=self.stop)
