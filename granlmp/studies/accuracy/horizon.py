"""The predictability horizon of a run: up to when a pointwise bound of tol on the chain beads means something.

The coupled chains are chaotic: a difference between two solutions grows about exponentially once the pulse
has spread (on the paper's channel one e-fold every 60 tau or so), so the difference a bound of tol at time
t allows at t = 0 shrinks as exp(-t / 60), and so does the dt that keeps an integrator within it. Past some
time the bound stops describing the run and starts describing its rounding: no integrator meets it, and a
run that does is lucky. The horizon says where that happens:

    the horizon, at tolerance tol: the first time at which two reference solutions, started from the scene's
    state with every bead's velocity perturbed (the largest perturbation tol / HORIZON_GAIN V0, in directions
    of a fixed random draw), differ by more than tol on a chain bead (max over chain beads of |dv| / V0)

HORIZON_GAIN = 1e3 is the amplification the horizon allows: a bound of tol up to it asks the solution to be
right to a thousandth of tol in the dynamics' most sensitive directions, which a timestep of the order of a
short run's still buys (each further e-fold of the horizon would cost a factor sqrt(e) = 1.65 in dt:
validation/long_runs.md measures the cost); LAMMPS's own rounding (about 1e-10 V0 at t = 0 on the paper's
scenes, validation/default_dt.md) is far below tol / 1e3 for every tolerance LAMMPS can reach. Past the horizon a run is held to what stays
predictable, its energy balance; its energy shares, kinetic energy and late peak force are reported beside
an ensemble of such solutions (granlmp/studies/accuracy/check.py says why they are not judged, from
validation/long_runs.md).

The two solutions are velocity Verlet at the run's dt (LAMMPS's integrator): the growth of differences is the
dynamics', whichever accurate integrator follows it. They are also the first two members of the ensemble the
run's statistics are checked against (:class:`Members`), so measuring the horizon costs no extra run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .observe import Solution, stretch_frames, together

#: The amplification of differences that the horizon allows (module docstring).
HORIZON_GAIN = 1e3
#: Members of the ensemble a run's statistics past its horizon are reported beside (the first two measure
#: the horizon).
ENSEMBLE_MEMBERS = 4


@dataclass(frozen=True)
class Horizon:
    """Where a pointwise bound of ``tol`` stops meaning something (module docstring).

    Attributes
    ----------
    tau : float
        The first frame (tau) at which the two solutions differed by more than tol on a chain bead; inf if they
        did not by ``measured_to``.
    tol : float
    gain : float
        HORIZON_GAIN: the solutions started tol / gain apart.
    efold_tau : float
        1 / the growth rate of their difference (tau per e-fold), fitted while it grew from 10 times its start
        to tol; nan where it did not grow that far, or not exponentially (a 1D chain).
    measured_to : float
        How far (tau) the solutions were run.
    dt_tau : float
        Their step (velocity Verlet).
    """

    tau: float
    tol: float
    gain: float
    efold_tau: float
    measured_to: float
    dt_tau: float

    @property
    def reached(self) -> bool:
        """Whether the run reaches its horizon (the solutions parted before its end)."""
        return math.isfinite(self.tau)

    def within(self, tau_end: float) -> float:
        """The end (tau) of the stretch a pointwise bound applies to: the horizon, or the run's end before it."""
        return min(self.tau, tau_end)

    def attrs(self) -> dict:
        """The root attributes of series.h5 (names begin with ``horizon_``)."""
        return {"horizon_tau": self.tau, "horizon_tol": self.tol, "horizon_gain": self.gain,
                "horizon_efold_tau": self.efold_tau, "horizon_measured_to_tau": self.measured_to,
                "horizon_dt_tau": self.dt_tau}

    @classmethod
    def from_attrs(cls, attrs) -> "Horizon | None":
        """The horizon a series.h5 records, or None."""
        if "horizon_tau" not in attrs:
            return None
        return cls(float(attrs["horizon_tau"]), float(attrs["horizon_tol"]), float(attrs["horizon_gain"]),
                   float(attrs["horizon_efold_tau"]), float(attrs["horizon_measured_to_tau"]),
                   float(attrs["horizon_dt_tau"]))

    def line(self) -> str:
        """One line: where the horizon is and what it means."""
        start = self.tol / self.gain
        growth = (f"; their difference grew e-fold every {self.efold_tau:.3g} tau" if math.isfinite(self.efold_tau)
                  else "")
        if self.reached:
            return (f"horizon tau {self.tau:.4g} at tol {self.tol:g}: two reference solutions started {start:.0e} V0 "
                    f"apart parted by tol there{growth}; a pointwise bound holds up to it, statistics after it")
        return (f"horizon beyond the run (tau {self.measured_to:.4g}) at tol {self.tol:g}: two reference solutions "
                f"started {start:.0e} V0 apart stayed within tol{growth}; the whole run is bounded pointwise")


def perturbed_start(p, size_v0: float, seed: int) -> np.ndarray:
    """The scene's start state (:func:`~granlmp.engines.reference.equations.initial_state`) with every bead's
    velocity perturbed, the largest perturbation ``size_v0`` V0 (normal draws of ``seed``, scaled)."""
    from ...engines.reference.equations import initial_state

    y = initial_state(p).copy()
    n = p.n_beads
    draw = np.random.default_rng(seed).standard_normal((n, 2))
    draw /= np.hypot(draw[:, 0], draw[:, 1]).max()
    y[2 * n:] += size_v0 * p.scene.v0_bar * draw.ravel()
    return y


def growth_time(tau: np.ndarray, difference: np.ndarray, tol: float) -> float:
    """Tau per e-fold of ``difference`` (its running maximum, > 0), fitted by least squares of its log while it
    grew from 10 times its first value to ``tol``; nan with fewer than five frames there, or no growth."""
    envelope = np.maximum.accumulate(np.maximum(difference, 1e-300))
    rising = (envelope >= 10 * envelope[0]) & (envelope <= tol)
    if rising.sum() < 5:
        return math.nan
    slope = np.polyfit(tau[rising], np.log(envelope[rising]), 1)[0]
    return 1.0 / slope if slope > 0 else math.nan


class Members:
    """The ensemble of a run's check: ENSEMBLE_MEMBERS solutions (velocity Verlet at ``dt_tau``) started
    tol / HORIZON_GAIN apart (seeds 1, 2, ...), advanced together; the first two measure the horizon
    (:meth:`find_horizon`), all of them observe their energies past it (:meth:`run_to`).
    """

    def __init__(self, p, grid, tol: float, dt_tau: float, frame_stride: int, stop, members: int = ENSEMBLE_MEMBERS):
        self.p, self.grid, self.tol, self.stop = p, grid, tol, stop
        self.dt_tau, self.frame_stride = dt_tau, frame_stride
        self.size = tol / HORIZON_GAIN
        self.solutions = [Solution(p, "verlet", dt_tau, frame_stride, y0=perturbed_start(p, self.size, seed),
                                   stop=stop, velocity_until=0.0) for seed in range(1, members + 1)]
        self.horizon: Horizon | None = None
        self._chain = ~p.is_coupling
        self._taus, self._difference = [0.0], [self._apart(self.solutions[0].last_velocity[None],
                                                            self.solutions[1].last_velocity[None])[0]]

    def _apart(self, va: np.ndarray, vb: np.ndarray) -> np.ndarray:
        """max over chain beads of |va - vb| (V0), per frame."""
        return np.linalg.norm(va[:, self._chain] - vb[:, self._chain], axis=-1).max(axis=1, initial=0.0)

    @property
    def n_frames(self) -> int:
        """Frames of the run's grid after the first (the grid's step is the frame interval)."""
        return self.grid.n_frames - 1

    def find_horizon(self, threads: int | None = None) -> Horizon:
        """Advance the first two members until they part by tol on a chain bead or the run ends; the horizon.
        The two run side by side on ``threads`` (default: the cores this process may use)."""
        first, second = self.solutions[:2]
        stretch = stretch_frames(self.p, self.frame_stride, "verlet")
        tau_end = self.grid.n_steps * self.grid.dt_tau
        crossed = math.inf
        while first.frame < self.n_frames and not math.isfinite(crossed):
            n = min(stretch, self.n_frames - first.frame)
            (taus, va), (_, vb) = together([lambda: first.advance(n), lambda: second.advance(n)], self.stop,
                                           threads)
            apart = self._apart(va, vb)
            self._taus.extend(taus)
            self._difference.extend(apart)
            if (apart > self.tol).any():
                crossed = float(taus[int(np.argmax(apart > self.tol))])
        tau = np.array(self._taus)
        self.horizon = Horizon(tau=crossed, tol=self.tol, gain=HORIZON_GAIN,
                               efold_tau=growth_time(tau, np.array(self._difference), self.tol),
                               measured_to=float(tau[-1]) if math.isfinite(crossed) else tau_end,
                               dt_tau=self.dt_tau)
        return self.horizon

    def run_to_end(self, threads: int | None = None) -> list:
        """Advance every member to the run's end, observing energies from the horizon on; their Observed (on
        ``threads``, default the cores this process may use)."""
        after = self.horizon.tau if self.horizon is not None else 0.0
        for solution in self.solutions:
            solution.observe_energies_from(after)
        stretch = stretch_frames(self.p, self.frame_stride, "verlet")

        def finish(solution):
            while solution.frame < self.n_frames:
                solution.advance(min(stretch, self.n_frames - solution.frame))
            return solution.observed()
        return together([lambda s=s: finish(s) for s in self.solutions], self.stop, threads)
