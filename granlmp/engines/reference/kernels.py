"""Compiled (numba) kernels of the reference solver: the same right-hand side and RK4 loop.

:class:`granlmp.engines.reference.equations.Equations` (numpy) is the readable definition; the
functions here compute the same thing in loops that numba compiles, about
20 times faster for the paper's scenes, and the tests hold them to the numpy
version. The force of a contact is the law's own scalar function
(:meth:`granlmp.physics.hertz.HertzLaw.force_of_overlap`), compiled here and inlined.
Compiled code is cached on disk, so only the first use in an environment pays the
compilation (a few seconds).

The loops release the GIL (``nogil``), so that they run beside LAMMPS or beside one another on another
core, and read a stop flag (``stop``, an int64 array of one element) at every step: set from another
thread, it makes them return at once with the frames done so far
(:mod:`granlmp.engines.reference.interrupt` runs them so that Ctrl-C and SIGTERM set it).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ...physics.hertz import HERTZ

#: The contact law's force of one overlapping contact, compiled (and inlined into the loops below).
_force = njit(inline="always")(HERTZ.force_of_overlap)


@njit(inline="always")
def _kinetic(p, inv_mbar):
    """sum 1/2 mbar |p|^2 over the beads: the energy guard's kinetic energy (granlmp.physics.guards)."""
    ke = 0.0
    for b in range(p.shape[0]):
        ke += 0.5 * (p[b, 0] * p[b, 0] + p[b, 1] * p[b, 1]) / inv_mbar[b]
    return ke


@njit(cache=True, fastmath=False, nogil=True)
def accelerations(q, pair_i, pair_j, pair_d0, pair_c, pair_kbar, wall_bead, wall_normal, wall_gap, wall_kbar,
                  inv_mbar, out):
    """q'' into ``out`` (n, 2) at displacements q (n, 2); see Equations.accelerations."""
    out[:, :] = 0.0
    for c in range(pair_i.shape[0]):
        i, j = pair_i[c], pair_j[c]
        dx = pair_d0[c, 0] + q[j, 0] - q[i, 0]
        dy = pair_d0[c, 1] + q[j, 1] - q[i, 1]
        dist = np.sqrt(dx * dx + dy * dy)
        delta = pair_c[c] - dist
        if delta > 0.0:
            f = _force(pair_kbar[c], delta) / dist
            out[j, 0] += f * dx
            out[j, 1] += f * dy
            out[i, 0] -= f * dx
            out[i, 1] -= f * dy
    for c in range(wall_bead.shape[0]):
        b = wall_bead[c]
        delta = -wall_gap[c] - (q[b, 0] * wall_normal[c, 0] + q[b, 1] * wall_normal[c, 1])
        if delta > 0.0:
            f = _force(wall_kbar[c], delta)
            out[b, 0] += f * wall_normal[c, 0]
            out[b, 1] += f * wall_normal[c, 1]
    for b in range(out.shape[0]):
        out[b, 0] *= inv_mbar[b]
        out[b, 1] *= inv_mbar[b]


@njit(cache=True, fastmath=False, nogil=True)
def rk4_frames(q0, p0, h, n_frames, stride, ke_limit, stop, pair_i, pair_j, pair_d0, pair_c, pair_kbar, wall_bead,
               wall_normal, wall_gap, wall_kbar, inv_mbar):
    """Classic RK4 of q' = p, p' = a(q) from (q0, p0); frames every ``stride`` steps, the first at t = 0.

    Stops early at the first frame whose kinetic energy sum 1/2 mbar p^2 exceeds
    ``ke_limit`` or is not finite (an unstable integration; see granlmp.physics.guards), and at the step
    at which ``stop[0]`` is found set (the frames done so far are returned).

    Returns q and p of each frame, arrays (n_frames, n, 2), and the number of
    frames computed (n_frames unless the guard stopped the run; that frame included).
    """
    n = q0.shape[0]
    qs = np.empty((n_frames, n, 2))
    ps = np.empty((n_frames, n, 2))
    q, p = q0.copy(), p0.copy()
    qs[0], ps[0] = q, p
    a1 = np.empty((n, 2))
    a2 = np.empty((n, 2))
    a3 = np.empty((n, 2))
    a4 = np.empty((n, 2))
    qt = np.empty((n, 2))
    args = (pair_i, pair_j, pair_d0, pair_c, pair_kbar, wall_bead, wall_normal, wall_gap, wall_kbar, inv_mbar)
    hh4, hh2, hh6, h6 = 0.25 * h * h, 0.5 * h * h, h * h / 6.0, h / 6.0
    for frame in range(1, n_frames):
        for _ in range(stride):
            if stop[0] != 0:   # asked to stop: the frames done so far
                return qs, ps, frame
            # stages of RK4 for y = (q, p), y' = (p, a(q)), element by element: the same arithmetic, in the
            # same order, as the array expressions q + 0.5 h p ... it replaces, without their temporaries
            accelerations(q, *args, a1)
            for b in range(n):
                for c in range(2):
                    qt[b, c] = q[b, c] + 0.5 * h * p[b, c]
            accelerations(qt, *args, a2)
            for b in range(n):
                for c in range(2):
                    qt[b, c] = q[b, c] + 0.5 * h * p[b, c] + hh4 * a1[b, c]
            accelerations(qt, *args, a3)
            for b in range(n):
                for c in range(2):
                    qt[b, c] = q[b, c] + h * p[b, c] + hh2 * a2[b, c]
            accelerations(qt, *args, a4)
            for b in range(n):
                for c in range(2):
                    q[b, c] = q[b, c] + h * p[b, c] + hh6 * (a1[b, c] + a2[b, c] + a3[b, c])
                    p[b, c] = p[b, c] + h6 * (a1[b, c] + 2.0 * a2[b, c] + 2.0 * a3[b, c] + a4[b, c])
        qs[frame], ps[frame] = q, p
        if not _kinetic(p, inv_mbar) <= ke_limit:  # also true for nan
            return qs, ps, frame + 1
    return qs, ps, n_frames


#: The damping force of one overlapping contact: gbar delta^p rate (granlmp.physics.damping), compiled.
@njit(inline="always")
def _damping(gbar, p, delta, rate):
    return gbar * delta**p * rate


@njit(inline="always")
def _drive_row(drive_table, k):
    """The drives' forces at half step k of a run's piece (its table's last row, zeros, once the drives end)."""
    return drive_table[min(k, drive_table.shape[0] - 1)]


@njit(inline="always")
def _drive_power(drive_bead, drive_dir, force, p):
    """The drives' power sum f d . p at velocities p."""
    power = 0.0
    for d in range(drive_bead.shape[0]):
        b = drive_bead[d]
        power += force[d] * (drive_dir[d, 0] * p[b, 0] + drive_dir[d, 1] * p[b, 1])
    return power


@njit(cache=True, fastmath=False, nogil=True)
def general_accelerations(q, v, pair_i, pair_j, pair_d0, pair_c, pair_kbar, wall_bead, wall_normal, wall_gap,
                          wall_kbar, inv_mbar, pair_gbar, pair_p, wall_gbar, wall_p, load, drive_bead, drive_dir,
                          wall_move, row, wall_force, out):
    """q'' into ``out`` at displacements q and velocities v (n, 2) of a damped, loaded or driven scene (damping
    gbar = 0 where a contact is elastic, load the held force on each bead). ``row``: the drives now, as a row of
    Equations.drive_table: each drive's force (along drive_dir on drive_bead), then each moved wall's
    displacement into the beads and its speed; ``wall_move`` (n_w,) the moved wall of each wall contact (-1:
    fixed); each moved wall's force on the beads goes into ``wall_force`` (n_m,). Returns the dissipation rate
    dW/dtau and the drives' power (the moved walls' included). See Equations.accelerations."""
    out[:, :] = load
    power = 0.0
    n_d, n_m = drive_bead.shape[0], wall_force.shape[0]
    for d in range(n_d):
        out[drive_bead[d], 0] += row[d] * drive_dir[d, 0]
        out[drive_bead[d], 1] += row[d] * drive_dir[d, 1]
    drive_power = _drive_power(drive_bead, drive_dir, row, v)
    for c in range(pair_i.shape[0]):
        i, j = pair_i[c], pair_j[c]
        dx = pair_d0[c, 0] + q[j, 0] - q[i, 0]
        dy = pair_d0[c, 1] + q[j, 1] - q[i, 1]
        dist = np.sqrt(dx * dx + dy * dy)
        delta = pair_c[c] - dist
        if delta > 0.0:
            rate = -((v[j, 0] - v[i, 0]) * dx + (v[j, 1] - v[i, 1]) * dy) / dist
            fd = _damping(pair_gbar[c], pair_p[c], delta, rate)
            power += fd * rate
            f = (_force(pair_kbar[c], delta) + fd) / dist
            out[j, 0] += f * dx
            out[j, 1] += f * dy
            out[i, 0] -= f * dx
            out[i, 1] -= f * dy
    for m in range(n_m):
        wall_force[m] = 0.0
    for c in range(wall_bead.shape[0]):
        b = wall_bead[c]
        m = wall_move[c]
        delta = -wall_gap[c] - (q[b, 0] * wall_normal[c, 0] + q[b, 1] * wall_normal[c, 1])
        if m >= 0:
            delta += row[n_d + m]
        if delta > 0.0:
            rate = -(v[b, 0] * wall_normal[c, 0] + v[b, 1] * wall_normal[c, 1])
            if m >= 0:
                rate += row[n_d + n_m + m]
            fd = _damping(wall_gbar[c], wall_p[c], delta, rate)
            power += fd * rate
            f = _force(wall_kbar[c], delta) + fd
            out[b, 0] += f * wall_normal[c, 0]
            out[b, 1] += f * wall_normal[c, 1]
            if m >= 0:
                wall_force[m] += f
                drive_power += f * row[n_d + n_m + m]
    for b in range(out.shape[0]):
        out[b, 0] *= inv_mbar[b]
        out[b, 1] *= inv_mbar[b]
    return power, drive_power


@njit(cache=True, fastmath=False, nogil=True)
def rk4_frames_general(q0, p0, w0, wd0, h, n_frames, stride, ke_limit, stop, pair_i, pair_j, pair_d0, pair_c,
                       pair_kbar, wall_bead, wall_normal, wall_gap, wall_kbar, inv_mbar, pair_gbar, pair_p, wall_gbar,
                       wall_p, load, drive_bead, drive_dir, wall_move, wall_force, drive_table):
    """:func:`rk4_frames` of a damped, loaded or driven scene: the forces depend on the velocities, so each stage
    takes its own (p, p + h/2 a1, p + h/2 a2, p + h a3), and the dissipated energy W (w0 at the first frame) and
    the drives' work Wd (wd0) are integrated by the same stages. ``drive_table``: the drives' forces and the
    moved walls' displacements and speeds at every half step from the first frame on (Equations.drive_table; its
    last row holds for the time after them); the stages read rows 2k, 2k + 1, 2k + 1, 2k + 2 of step k.
    ``wall_force`` (n_m,) is scratch.

    Returns q and p of each frame, W and Wd of each frame (n_frames,), and the number of frames computed.
    """
    n = q0.shape[0]
    qs = np.empty((n_frames, n, 2))
    ps = np.empty((n_frames, n, 2))
    ws = np.zeros(n_frames)
    wds = np.zeros(n_frames)
    ws[0], wds[0] = w0, wd0
    q, p = q0.copy(), p0.copy()
    qs[0], ps[0] = q, p
    w, wd, k = w0, wd0, 0
    a1 = np.empty((n, 2))
    a2 = np.empty((n, 2))
    a3 = np.empty((n, 2))
    a4 = np.empty((n, 2))
    qt = np.empty((n, 2))
    pt = np.empty((n, 2))
    args = (pair_i, pair_j, pair_d0, pair_c, pair_kbar, wall_bead, wall_normal, wall_gap, wall_kbar, inv_mbar,
            pair_gbar, pair_p, wall_gbar, wall_p, load, drive_bead, drive_dir, wall_move)
    hh4, hh2, hh6, h6 = 0.25 * h * h, 0.5 * h * h, h * h / 6.0, h / 6.0
    for frame in range(1, n_frames):
        for _ in range(stride):
            if stop[0] != 0:   # asked to stop: the frames done so far
                return qs, ps, ws, wds, frame
            # the stages element by element, as in rk4_frames
            w1, d1 = general_accelerations(q, p, *args, _drive_row(drive_table, 2 * k), wall_force, a1)
            for b in range(n):
                for c in range(2):
                    qt[b, c] = q[b, c] + 0.5 * h * p[b, c]
                    pt[b, c] = p[b, c] + 0.5 * h * a1[b, c]
            w2, d2 = general_accelerations(qt, pt, *args, _drive_row(drive_table, 2 * k + 1), wall_force, a2)
            for b in range(n):
                for c in range(2):
                    qt[b, c] = q[b, c] + 0.5 * h * p[b, c] + hh4 * a1[b, c]
                    pt[b, c] = p[b, c] + 0.5 * h * a2[b, c]
            w3, d3 = general_accelerations(qt, pt, *args, _drive_row(drive_table, 2 * k + 1), wall_force, a3)
            for b in range(n):
                for c in range(2):
                    qt[b, c] = q[b, c] + h * p[b, c] + hh2 * a2[b, c]
                    pt[b, c] = p[b, c] + h * a3[b, c]
            w4, d4 = general_accelerations(qt, pt, *args, _drive_row(drive_table, 2 * k + 2), wall_force, a4)
            for b in range(n):
                for c in range(2):
                    q[b, c] = q[b, c] + h * p[b, c] + hh6 * (a1[b, c] + a2[b, c] + a3[b, c])
                    p[b, c] = p[b, c] + h6 * (a1[b, c] + 2.0 * a2[b, c] + 2.0 * a3[b, c] + a4[b, c])
            w += h6 * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
            wd += h6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
            k += 1
        qs[frame], ps[frame] = q, p
        ws[frame], wds[frame] = w, wd
        if not _kinetic(p, inv_mbar) <= ke_limit:  # also true for nan
            return qs, ps, ws, wds, frame + 1
    return qs, ps, ws, wds, n_frames


@njit(cache=True, fastmath=False, nogil=True)
def verlet_frames(q0, p0, a, h, n_frames, stride, ke_limit, stop, pair_i, pair_j, pair_d0, pair_c, pair_kbar,
                  wall_bead, wall_normal, wall_gap, wall_kbar, inv_mbar):
    """Velocity Verlet of q' = p, p' = a(q), LAMMPS's integrator (fix nve): p += h/2 a; q += h p; a = a(q);
    p += h/2 a. Frames, the energy guard and ``stop`` as :func:`rk4_frames`.

    ``a`` (n, 2) is the acceleration the step that led to (q0, p0) computed (:func:`accelerations` of q0 for a
    start); it is updated in place, so that a run continued from its last frame steps as one run would."""
    n = q0.shape[0]
    qs = np.empty((n_frames, n, 2))
    ps = np.empty((n_frames, n, 2))
    q, p = q0.copy(), p0.copy()
    qs[0], ps[0] = q, p
    args = (pair_i, pair_j, pair_d0, pair_c, pair_kbar, wall_bead, wall_normal, wall_gap, wall_kbar, inv_mbar)
    half = 0.5 * h
    for frame in range(1, n_frames):
        for _ in range(stride):
            if stop[0] != 0:   # asked to stop: the frames done so far
                return qs, ps, frame
            for b in range(n):   # element by element: no temporaries
                for c in range(2):
                    p[b, c] = p[b, c] + half * a[b, c]
                    q[b, c] = q[b, c] + h * p[b, c]
            accelerations(q, *args, a)
            for b in range(n):
                for c in range(2):
                    p[b, c] = p[b, c] + half * a[b, c]
        qs[frame], ps[frame] = q, p
        if not _kinetic(p, inv_mbar) <= ke_limit:  # also true for nan
            return qs, ps, frame + 1
    return qs, ps, n_frames


@njit(cache=True, fastmath=False, nogil=True)
def verlet_frames_general(q0, p0, a, w0, wd0, h, n_frames, stride, ke_limit, stop, pair_i, pair_j, pair_d0, pair_c,
                          pair_kbar, wall_bead, wall_normal, wall_gap, wall_kbar, inv_mbar, pair_gbar, pair_p,
                          wall_gbar, wall_p, load, drive_bead, drive_dir, wall_move, wall_force, drive_table):
    """:func:`verlet_frames` of a damped or loaded scene, as LAMMPS steps it: the forces after the drift see
    the half-step velocities (so a velocity-dependent force is first order in h, as in LAMMPS); the
    dissipated energy W, w0 at the first frame, grows by h times the damping power of that evaluation.
    ``a`` as in :func:`verlet_frames` (for a start: :func:`general_accelerations` of q0 and p0); here it matters
    that a continued run takes it from the last step, whose forces saw half-step velocities. The drives' forces
    and the moved walls' displacements come from ``drive_table`` as in :func:`rk4_frames_general` (step k's:
    row 2 k + 2, at its end, as LAMMPS's fix addforce and its moving region evaluate them); a moved wall's speed
    is its displacement's step over h (LAMMPS's region infers it so). The drives' work Wd (wd0 at the first frame)
    grows by the trapezoid rule of their power at the steps' full velocities, and a moved wall's by its mean
    force over the step times its displacement in it. ``wall_force`` (n_m,), like ``a``, holds the moved walls'
    forces of the last step (for a start: those of :func:`general_accelerations` with the walls at rest, as
    LAMMPS's setup sees them) and is updated in place.

    Returns q and p of each frame, W and Wd of each frame (n_frames,), and the number of frames computed.
    """
    n = q0.shape[0]
    qs = np.empty((n_frames, n, 2))
    ps = np.empty((n_frames, n, 2))
    ws = np.zeros(n_frames)
    wds = np.zeros(n_frames)
    ws[0], wds[0] = w0, wd0
    q, p = q0.copy(), p0.copy()
    qs[0], ps[0] = q, p
    w, wd, k = w0, wd0, 0
    args = (pair_i, pair_j, pair_d0, pair_c, pair_kbar, wall_bead, wall_normal, wall_gap, wall_kbar, inv_mbar,
            pair_gbar, pair_p, wall_gbar, wall_p, load, drive_bead, drive_dir, wall_move)
    half = 0.5 * h
    n_d, n_m = drive_bead.shape[0], wall_force.shape[0]
    row = np.empty(drive_table.shape[1])
    previous = wall_force.copy()
    drive_power = _drive_power(drive_bead, drive_dir, _drive_row(drive_table, 0), p)
    for frame in range(1, n_frames):
        for _ in range(stride):
            if stop[0] != 0:   # asked to stop: the frames done so far
                return qs, ps, ws, wds, frame
            for b in range(n):
                for c in range(2):
                    p[b, c] = p[b, c] + half * a[b, c]
                    q[b, c] = q[b, c] + h * p[b, c]
            row[:] = _drive_row(drive_table, 2 * k + 2)
            before = _drive_row(drive_table, 2 * k)
            for m in range(n_m):   # the wall's speed as LAMMPS's region infers it
                row[n_d + n_m + m] = (row[n_d + m] - before[n_d + m]) / h
            damping_power, _ = general_accelerations(q, p, *args, row, wall_force, a)
            w += h * damping_power
            for b in range(n):
                for c in range(2):
                    p[b, c] = p[b, c] + half * a[b, c]
            if n_d:
                power = _drive_power(drive_bead, drive_dir, row, p)
                wd += half * (drive_power + power)
                drive_power = power
            for m in range(n_m):
                wd += 0.5 * (previous[m] + wall_force[m]) * (row[n_d + m] - before[n_d + m])
                previous[m] = wall_force[m]
            k += 1
        qs[frame], ps[frame] = q, p
        ws[frame], wds[frame] = w, wd
        if not _kinetic(p, inv_mbar) <= ke_limit:  # also true for nan
            return qs, ps, ws, wds, frame + 1
    return qs, ps, ws, wds, n_frames
