"""Reference ODE solver: the scene's equations of motion, independent of LAMMPS.

The equations are the paper's eq. 4 and appendix A for any scene: Hertz
normal forces F = k delta_+^(3/2) on the contact network of t = 0, between
beads and between beads and walls, with the exact 2D geometry (centre
distances, not linearized). They are solved in the paper's dimensionless
variables: displacements q = u / R1, time tau = sqrt(zeta) t, so that

    q_i'' = sum over contacts c of kbar_c delta_c^(3/2) n_c / mbar_i,
    kbar = k sqrt(R1) / (zeta m1),  mbar = m / m1      (m1: the reference bead's mass)

where the heavy-heavy kbar / mbar is exactly 1. Displacements are kept
apart from the positions of t = 0 so that micrometre overlaps keep full
float64 precision.

Integrators: classic fixed-step RK4 as a pure step function (the paper's
method), and scipy's DOP853 (adaptive, order 8) as ground truth.

The solver stops a run whose kinetic energy rises above the impact energy
(:mod:`granlmp.guards`: an unstable step), and checks what it assumes: a pair that was apart at t = 0 must not
come into contact (it would be missing from the equations), and no bead may
move so far that the list of such pairs stops being complete.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .contacts import ContactNetwork, bead_arrays, build_network
from .errors import GranlmpError
from .guards import KE_GUARD_RTOL, InstabilityError, instability_message
from .scene import RunSettings, Scene

METHODS = ("rk4", "dop853")


class ModelBreakdown(GranlmpError):
    """The motion left the system the equations describe (a new contact, or beads too far from t = 0)."""


@dataclass(frozen=True, eq=False)
class Equations:
    """The right-hand side of a scene's equations of motion, dimensionless.

    State y: flat array [q (n, 2), q' (n, 2)], q = u / R1, derivative in tau.
    """

    n: int
    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_d0: np.ndarray      # (n_p, 2) centre offset r_j - r_i at t = 0, / R1
    pair_c: np.ndarray       # (n_p,) (R_i + R_j) / R1
    pair_kbar: np.ndarray
    wall_bead: np.ndarray
    wall_normal: np.ndarray  # (n_w, 2)
    wall_gap: np.ndarray     # (n_w,) gap at t = 0 / R1 (zero to rounding)
    wall_kbar: np.ndarray
    inv_mbar: np.ndarray     # (n,) m1 / m_i

    @classmethod
    def of(cls, scene: Scene, network: ContactNetwork | None = None) -> "Equations":
        network = network or build_network(scene)
        b = bead_arrays(scene)
        r1, zeta = scene.r1_m, scene.zeta
        m1 = b["mass"][scene.bead_position(*_reference_bead(scene))]
        pos = b["position"] / r1
        scale = math.sqrt(r1) / (zeta * m1)
        return cls(n=len(scene.beads), pair_i=network.pair_i, pair_j=network.pair_j,
                   pair_d0=pos[network.pair_j] - pos[network.pair_i], pair_c=network.pair_contact_m / r1,
                   pair_kbar=network.pair_k * scale, wall_bead=network.wall_bead,
                   wall_normal=network.wall_normal, wall_gap=network.wall_gap_m / r1,
                   wall_kbar=network.wall_k * scale, inv_mbar=m1 / b["mass"])

    def accelerations(self, q: np.ndarray) -> np.ndarray:
        """q'' (n, 2) at displacements q (n, 2): vectorized over contacts, no loop."""
        d = self.pair_d0 + (q[self.pair_j] - q[self.pair_i])
        dist = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
        f = self.pair_kbar * np.maximum(self.pair_c - dist, 0.0) ** 1.5 / dist
        fx, fy = f * d[:, 0], f * d[:, 1]  # force on j, along i -> j
        n = self.n
        ax = np.bincount(self.pair_j, fx, n) - np.bincount(self.pair_i, fx, n)
        ay = np.bincount(self.pair_j, fy, n) - np.bincount(self.pair_i, fy, n)
        delta_w = -self.wall_gap - (q[self.wall_bead] * self.wall_normal).sum(axis=1)
        fw = self.wall_kbar * np.maximum(delta_w, 0.0) ** 1.5
        ax += np.bincount(self.wall_bead, fw * self.wall_normal[:, 0], n)
        ay += np.bincount(self.wall_bead, fw * self.wall_normal[:, 1], n)
        return np.stack([ax * self.inv_mbar, ay * self.inv_mbar], axis=1)

    def rhs(self, tau: float, y: np.ndarray) -> np.ndarray:
        """dy/dtau for the flat state y = [q, q']."""
        half = 2 * self.n
        q = y[:half].reshape(self.n, 2)
        return np.concatenate([y[half:], self.accelerations(q).ravel()])

    @property
    def kernel_args(self) -> tuple:
        """The arrays the compiled kernels of :mod:`granlmp._compiled` take, in their order."""
        as_f = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        as_i = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
        return (as_i(self.pair_i), as_i(self.pair_j), as_f(self.pair_d0).reshape(-1, 2), as_f(self.pair_c),
                as_f(self.pair_kbar), as_i(self.wall_bead), as_f(self.wall_normal).reshape(-1, 2),
                as_f(self.wall_gap), as_f(self.wall_kbar), as_f(self.inv_mbar))

    def compiled_rhs(self):
        """The same rhs with the compiled acceleration kernel."""
        from . import _compiled

        args, n, half = self.kernel_args, self.n, 2 * self.n
        acc = np.empty((n, 2))

        def rhs(tau, y):
            _compiled.accelerations(y[:half].reshape(n, 2), *args, acc)
            return np.concatenate([y[half:], acc.ravel()])
        return rhs


def _reference_bead(scene: Scene) -> tuple[int, int]:
    for b in scene.beads:
        if b.kind == scene.reference_kind:
            return b.chain, b.index
    raise GranlmpError(f"the scene has no bead of its reference kind {scene.reference_kind!r}")


def rk4_step(f, t: float, y: np.ndarray, h: float) -> np.ndarray:
    """One classic fourth-order Runge-Kutta step of dy/dt = f(t, y); pure."""
    k1 = f(t, y)
    k2 = f(t + 0.5 * h, y + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, y + 0.5 * h * k2)
    k4 = f(t + h, y + h * k3)
    return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def initial_state(scene: Scene) -> np.ndarray:
    """y at tau = 0: all displacements zero, the struck bead moving at V0_bar along +x."""
    n = len(scene.beads)
    y = np.zeros(4 * n)
    y[2 * n + 2 * scene.excited_bead] = scene.v0_bar
    return y


def solve(scene: Scene, settings: RunSettings | None = None, method: str = "rk4",
          rtol: float = 1e-12, atol: float | None = None, compiled: bool = True, y0: np.ndarray | None = None):
    """Solve the scene's equations; return frames (tau (n_f,), y (n_f, 4 n)) on the settings' frame grid.

    Parameters
    ----------
    method : 'rk4' (fixed step settings.dt_tau) or 'dop853' (adaptive, rtol, atol)
    atol : float, optional
        Absolute tolerance of DOP853 in the dimensionless state; default rtol * V0_bar.
    compiled : bool
        Use the numba kernels of :mod:`granlmp._compiled` (default); False runs the
        numpy definition, step by step with :func:`rk4_step`.
    y0 : array (4 n,), optional
        The state to start from (layout of :func:`initial_state`); default the scene's impact. The
        energy guard bounds the kinetic energy by the scene's impact energy either way.
    """
    settings = settings or RunSettings()
    if method not in METHODS:
        raise GranlmpError(f"{method!r} is not a valid method. Please choose one of: {', '.join(METHODS)}")
    eq = Equations.of(scene)
    impact = initial_state(scene)
    y0 = impact if y0 is None else np.asarray(y0, dtype=float)
    stride, n_steps = settings.frame_stride, settings.n_steps
    h = settings.dt_tau
    taus = np.arange(0, n_steps + 1, stride) * h
    n = eq.n
    mbar = 1.0 / eq.inv_mbar
    ke_limit = (1.0 + KE_GUARD_RTOL) * kinetic_energy(impact, mbar)
    if method == "rk4" and compiled:
        from . import _compiled
        qs, ps, n_done = _compiled.rk4_frames(y0[:2 * n].reshape(n, 2), y0[2 * n:].reshape(n, 2), h, len(taus),
                                              stride, ke_limit, *eq.kernel_args)
        frames = np.concatenate([qs.reshape(len(taus), -1), ps.reshape(len(taus), -1)], axis=1)[:n_done]
    elif method == "rk4":
        frames = np.empty((len(taus), y0.size))
        frames[0] = y = y0
        for k in range(1, len(taus)):
            for s in range(stride):
                y = rk4_step(eq.rhs, ((k - 1) * stride + s) * h, y, h)
            frames[k] = y
            if not kinetic_energy(y, mbar) <= ke_limit:
                frames = frames[:k + 1]
                break
    else:
        from scipy.integrate import solve_ivp
        rhs = eq.compiled_rhs() if compiled else eq.rhs
        sol = solve_ivp(rhs, (0.0, taus[-1]), y0, method="DOP853", t_eval=taus, rtol=rtol,
                        atol=atol if atol is not None else rtol * scene.v0_bar)
        if not sol.success:
            raise GranlmpError(f"DOP853 failed: {sol.message}")
        frames = sol.y.T
    _guard(scene, method, h, taus, frames, mbar, ke_limit)
    check_model(scene, frames)
    return taus, frames


def kinetic_energy(y: np.ndarray, mbar: np.ndarray) -> float | np.ndarray:
    """Dimensionless kinetic energy sum 1/2 mbar |q'|^2 of a state (or of frames, one value per frame)."""
    n = len(mbar)
    p = np.asarray(y)[..., 2 * n:].reshape(*np.shape(y)[:-1], n, 2)
    return 0.5 * (mbar * (p**2).sum(axis=-1)).sum(axis=-1)


def _guard(scene: Scene, method: str, dt_tau: float, taus: np.ndarray, frames: np.ndarray, mbar: np.ndarray,
           ke_limit: float) -> None:
    """InstabilityError if a frame's kinetic energy exceeds the impact energy (granlmp.guards)."""
    ke = kinetic_energy(frames, mbar)
    bad = ~(ke <= ke_limit)
    if bad.any():
        k = int(np.argmax(bad))
        e0 = ke_limit / (1.0 + KE_GUARD_RTOL)
        ratio = float(ke[k] / e0) if e0 > 0 else math.inf
        raise InstabilityError(instability_message(scene, f"reference {method}", dt_tau, float(taus[k]), ratio))


def check_model(scene: Scene, frames: np.ndarray, network: ContactNetwork | None = None) -> None:
    """Raise ModelBreakdown if the frames left the system the equations describe.

    A pair apart at t = 0 that overlaps in a frame is missing from the
    equations; and once a bead has moved by more than the largest radius, a
    pair beyond the near list of :mod:`granlmp.contacts` could touch unseen.
    """
    network = network or build_network(scene)
    b = bead_arrays(scene)
    n = len(scene.beads)
    u = frames[:, : 2 * n].reshape(len(frames), n, 2) * scene.r1_m
    reach = b["radius"].max()
    moved = np.sqrt((u**2).sum(axis=-1)).max()
    if moved > reach:
        raise ModelBreakdown(f"a bead moved {moved:.3g} m from its place at t = 0, more than the largest radius "
                             f"({reach:.3g} m): the contact network of t = 0 no longer describes the system")
    closing = network.near_overlaps(b["position"], u)
    if closing.size and closing.max() > 0.0:
        f, c = np.unravel_index(int(np.argmax(closing)), closing.shape)
        p, q = scene.beads[network.near_i[c]], scene.beads[network.near_j[c]]
        raise ModelBreakdown(f"chain {p.chain} bead {p.index} and chain {q.chain} bead {q.index} came into contact "
                             f"(frame {f}) though they were apart at t = 0: the equations of the t = 0 network "
                             f"leave that contact out")


def series_from_frames(scene: Scene, settings: RunSettings, taus: np.ndarray, frames: np.ndarray,
                       method: str, attrs: dict | None = None):
    """A :class:`~granlmp.series.Series` (SI) from dimensionless frames; wall forces from the network."""
    from .series import Series

    network = build_network(scene)
    n = len(scene.beads)
    r1, sqrt_zeta = scene.r1_m, math.sqrt(scene.zeta)
    q = frames[:, : 2 * n].reshape(len(frames), n, 2)
    v = frames[:, 2 * n:].reshape(len(frames), n, 2) * (r1 * sqrt_zeta)  # m/s
    u = q * r1
    wall_force = {}
    f_contact = ContactNetwork.force(network.wall_k, network.wall_overlaps(u))
    for w_no, name in enumerate(network.wall_names):
        forces = np.zeros((len(frames), n))
        on_wall = network.wall_index == w_no
        forces[:, network.wall_bead[on_wall]] = f_contact[:, on_wall]
        wall_force[name] = forces
    return Series.from_motion(scene, engine=f"reference-{method}", dt_s=settings.dt_tau / sqrt_zeta,
                              frame_stride=settings.frame_stride, time_s=taus / sqrt_zeta,
                              vx=v[..., 0], vy=v[..., 1], ux=u[..., 0], uy=u[..., 1],
                              wall_force=wall_force, attrs=attrs, network=network)
