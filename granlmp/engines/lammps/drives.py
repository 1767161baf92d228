"""The drives in the deck: each signal of granlmp/model/drives.py as a LAMMPS equal-style formula in ``time``.

LAMMPS's ``fix addforce`` evaluates an equal-style variable at every step, at the step's time (``time``, s) and
after the step's positions (post_force), as the reference's velocity Verlet reads its force table
(granlmp/engines/reference/kernels.py). The formulas here are the same arithmetic as
:func:`granlmp.physics.drives.signal_force_n`, in the same order where LAMMPS allows it; the tests evaluate
them in LAMMPS against it. A switch ``(s>=0)*(s<L)`` keeps each signal to its span; a table is a sum of its
segments, each switched on between its two rows.
"""

from __future__ import annotations

from ...model.drives import Signal
from . import contract


def _num(x: float) -> str:
    return repr(float(x))


def signal_formula(signal: Signal, s: str) -> str:
    """The force (N) of ``signal`` as a LAMMPS formula of ``s`` (the name of a variable holding t - start_s)."""
    if signal.kind == "table":
        t, f = signal.times_s, signal.forces_n
        terms = []
        for k in range(len(t) - 1):
            slope = (f[k + 1] - f[k]) / (t[k + 1] - t[k])
            terms.append(f"({s}>={_num(t[k])})*({s}<{_num(t[k + 1])})*({_num(f[k])}+{_num(slope)}*({s}-{_num(t[k])}))")
        return "+".join(terms)
    a, on = _num(signal.amplitude_n), f"({s}>=0.0)*({s}<{_num(signal.length_s)})"
    if signal.kind == "harmonic":
        shape = f"sin(2.0*PI*{_num(signal.frequency_hz)}*{s})"
    elif signal.kind == "tone_burst":
        phase = f"2.0*PI*{_num(signal.frequency_hz)}*{s}"
        shape = f"sin({phase})*(0.5-0.5*cos({phase}/{_num(signal.cycles)}))"
    elif signal.kind == "chirp":
        rate = (signal.end_hz - signal.start_hz) / signal.duration_s
        shape = f"sin(2.0*PI*({_num(signal.start_hz)}*{s}+0.5*{_num(rate)}*{s}*{s}))"
    else:   # half_sine
        shape = f"sin(PI*{s}/{_num(signal.duration_s)})"
    return f"{on}*({a}*({shape}))"


def deck_drives(p) -> list[dict]:
    """The template's drives of the prepared scene ``p``: per drive its variable names, atom id, formula and the
    force's components along x and y."""
    drives = p.drives
    if drives is None:
        return []
    out = []
    for n, (name, bead, (dx, dy), signal) in enumerate(zip(drives.names, drives.bead, drives.direction,
                                                          drives.signals), start=1):
        var = f"drive{n}"
        # a component that is zero is a zero in the fix, not a variable LAMMPS would evaluate at every step
        out.append({"name": name, "var": var, "s_var": f"{var}_s", "atom_id": int(bead) + 1,
                    "start": _num(signal.start_s), "formula": signal_formula(signal, f"v_{var}_s"),
                    "dx": _num(dx), "dy": _num(dy), "kind": signal.kind.replace("_", " "),
                    "fx": f"v_{var}_x" if dx else "0.0", "fy": f"v_{var}_y" if dy else "0.0",
                    "end": f"{signal.end_s:.6g}"})
    return out


def drive_context(p) -> dict:
    """What the deck template takes of the drives of ``p``: each drive, the drive file, the power's formula and its
    value at t = 0 (an empty list of drives for an undriven scene)."""
    return {"drives": deck_drives(p), "drive_file": contract.DRIVE_WORK_FILE, "drive_power": drive_power_formula(p),
            "drive_power0": repr(initial_drive_power(p))}


def drive_power_formula(p) -> str:
    """The drives' power (W) as a LAMMPS formula: each drive's force times its bead's velocity along it."""
    terms = [f"v_{d['var']}*({d['dx']}*vx[{d['atom_id']}]+{d['dy']}*vy[{d['atom_id']}])" for d in deck_drives(p)]
    return "+".join(terms) if terms else "0.0"


def initial_drive_power(p) -> float:
    """The drives' power at t = 0 (W): their forces then times the driven beads' starting velocities."""
    drives = p.drives
    if drives is None:
        return 0.0
    v = p.scene.v0_m_s * p.initial_velocity_v0
    return float(drives.power_w([0.0], v[None, :, 0], v[None, :, 1])[0])
