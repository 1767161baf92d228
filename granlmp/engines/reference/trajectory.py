"""A fixed-step reference solution advanced a few frames at a time from where it stands.

:func:`~integrators.solve` integrates a whole run at once. A check needs more control: run two solutions side
by side until they part (the predictability horizon), stop an accurate one there, carry others on to the
end of the run, and reduce each stretch of frames to what it needs before the next is computed (a long
run of thousands of beads would not fit in memory as frames). :class:`Trajectory` does that: each
:meth:`~Trajectory.advance` continues the same integration (RK4's state; velocity Verlet's state and the
acceleration of its last step, so a run in pieces steps as one run does, bit for bit), applies the energy
guard and the model's checks to the new frames, and can be stopped through its
:class:`~interrupt.StopFlag`.

It integrates; what the frames mean is its caller's business.
"""

from __future__ import annotations

import numpy as np

from ...errors import InstabilityError, SettingsError
from ...physics.guards import KE_GUARD_RTOL, dt_advice, instability_message
from ...physics.prepared import as_prepared
from .equations import Equations, check_model, energy_bound, initial_state, kinetic_energy
from .integrators import compiled_frames, initial_acceleration
from .interrupt import StopFlag

#: The compiled loop of each fixed-step method.
KERNELS = {"rk4": "rk4_frames", "verlet": "verlet_frames"}


class Trajectory:
    """A fixed-step solution of a scene (``method`` 'rk4' or 'verlet', step ``dt_tau``, a frame every
    ``frame_stride`` steps) from ``y0`` (default: the scene's impact; :func:`~equations.initial_state`'s layout).

    Attributes: ``y`` the state of the last frame (dimensionless, as :func:`~integrators.solve` gives frames),
    ``w`` the energy the damping took by then (units of m1 zeta R1^2; 0 for elastic contacts), ``frame`` the
    number of frames after the first so far.
    """

    def __init__(self, scene, method: str, dt_tau: float, frame_stride: int, y0: np.ndarray | None = None,
                 stop: StopFlag | None = None):
        self.p = as_prepared(scene)
        self.eq = Equations.of(self.p)
        if self.eq.frictional:   # its fixed-step loops have no spins
            raise SettingsError("a Trajectory does not step friction yet: solve() with method 'verlet' or 'dop853'")
        self.method, self.kernel = method, KERNELS[method]
        self.dt_tau, self.frame_stride = float(dt_tau), int(frame_stride)
        impact = initial_state(self.p)
        self.y = (impact if y0 is None else np.asarray(y0, dtype=float)).copy()
        self.w = 0.0
        self.frame = 0
        self.stop = stop if stop is not None else StopFlag()
        self._mbar = 1.0 / self.eq.inv_mbar
        # the guard bounds the kinetic energy by the impact's, whatever the start (as solve's does)
        self._ke_limit = (1.0 + KE_GUARD_RTOL) * energy_bound(self.p, impact, self._mbar)
        self.wd = 0.0    # the drives' work by then (a driven scene)
        self._a = None   # velocity Verlet's last acceleration (None: computed from y at the first advance) ...
        self._wall_force = None   # ... and the moved walls' forces of that step

    def tau_of(self, frame: int) -> float:
        """The time (tau) of frame number ``frame``, as :func:`~integrators.solve` computes its frame times."""
        return float(frame * self.frame_stride * self.dt_tau)

    @property
    def tau(self) -> float:
        return self.tau_of(self.frame)

    def advance(self, n_frames: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """The next ``n_frames`` frames: (tau (n,), frames (n, 4 n_beads), W (n,) or None for elastic contacts).

        Raises InstabilityError (the energy guard: a step too long), ModelBreakdown (the motion left the
        equations' network) or Stopped (its flag was set; the state then stays where it was).
        """
        a = wall_force = None
        if self.kernel == "verlet_frames":
            if self._a is None:
                self._wall_force = np.zeros(self.eq.n_moved_walls)
                self._a = initial_acceleration(self.eq, self.y, 0.0, self._wall_force)
            # updated in place by the loop: kept only if the frames are
            a, wall_force = self._a.copy(), self._wall_force.copy()
        frames, ws, wds = compiled_frames(self.eq, self.kernel, self.y, self.w, self.dt_tau, n_frames + 1,
                                          self.frame_stride, self._ke_limit, self.stop, a=a, wd0=self.wd,
                                          step0=self.frame * self.frame_stride, wall_force=wall_force)
        new = frames[1:]
        taus = np.array([self.tau_of(self.frame + k) for k in range(1, len(new) + 1)])
        if len(new) < n_frames:   # the guard stopped it at its last frame
            ratio = kinetic_energy(new[-1], self._mbar) / (self._ke_limit / (1.0 + KE_GUARD_RTOL))
            raise InstabilityError(instability_message(
                f"reference {self.method}", float(taus[-1]), float(ratio),
                dt_advice(self.p, self.dt_tau, tol=False,
                          frame_every_tau=self.frame_stride * self.dt_tau), driven=self.p.driven))
        check_model(self.p, new, taus)
        self.y = new[-1].copy()
        self._a, self._wall_force = a, wall_force
        if ws is not None:
            self.w = float(ws[-1])
        if wds is not None:
            self.wd = float(wds[-1])
        self.frame += n_frames
        return taus, new, (ws[1:] if self.eq.damped else None)
