"""The drives in the deck: each signal of granlmp/model/drives.py as a LAMMPS equal-style formula in ``time``.

LAMMPS's ``fix addforce`` evaluates an equal-style variable at every step, at the step's time (``time``, s) and
after the step's positions (post_force), as the reference's velocity Verlet reads its force table
(granlmp/engines/reference/kernels.py); a moved wall is the plane of a region that ``move``s by such a variable,
which ``fix wall/gran/region`` evaluates at the same point of the step (its speed, for the damping, LAMMPS infers
as the step's displacement over dt, as the reference's Verlet does). The formulas here are the same arithmetic as
:func:`granlmp.physics.drives.signal_value`, in the same order where LAMMPS allows it; the tests evaluate
them in LAMMPS against it. A switch ``(s>=0)*(s<L)`` keeps a force to its span, and a displacement is its shape
at the smaller of s and L, switched on from s = 0 (it stays where it ended); a table is a sum of its segments, each switched
on between its two rows (a displacement's last row held after it).
"""

from __future__ import annotations

from ...model.drives import Signal
from . import contract


def _num(x: float) -> str:
    return repr(float(x))


def signal_formula(signal: Signal, s: str) -> str:
    """The value of ``signal`` (a force in N, or a displacement in m) as a LAMMPS formula of ``s`` (an expression
    of t - start_s: a variable's name, or a sum in parentheses)."""
    held = signal.unit == "m"
    if signal.kind == "table":
        t, f = signal.times_s, signal.values
        terms = []
        for k in range(len(t) - 1):
            slope = (f[k + 1] - f[k]) / (t[k + 1] - t[k])
            terms.append(f"({s}>={_num(t[k])})*({s}<{_num(t[k + 1])})*({_num(f[k])}+{_num(slope)}*({s}-{_num(t[k])}))")
        if held:
            terms.append(f"({s}>={_num(t[-1])})*{_num(f[-1])}")
        return "+".join(terms)
    a = _num(signal.amplitude)
    if held:
        on, x = f"({s}>=0.0)", f"ternary({s}>{_num(signal.length_s)},{_num(signal.length_s)},{s})"
    else:
        on, x = f"({s}>=0.0)*({s}<{_num(signal.length_s)})", s
    if signal.kind == "harmonic":
        shape = f"sin(2.0*PI*{_num(signal.frequency_hz)}*{x})"
    elif signal.kind == "tone_burst":
        phase = f"2.0*PI*{_num(signal.frequency_hz)}*{x}"
        shape = f"sin({phase})*(0.5-0.5*cos({phase}/{_num(signal.cycles)}))"
    elif signal.kind == "chirp":
        rate = (signal.end_hz - signal.start_hz) / signal.duration_s
        shape = f"sin(2.0*PI*({_num(signal.start_hz)}*{x}+0.5*{_num(rate)}*{x}*{x}))"
    elif signal.kind == "ramp":
        shape = x
    else:   # half_sine
        shape = f"sin(PI*{x}/{_num(signal.duration_s)})"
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


def deck_wall_drives(p, wall_fixes) -> list[dict]:
    """The template's moved walls of ``p``: per wall its region (a plane through the wall at t = 0 along its
    inward normal, moved by its displacement's variable along its axis), the variables' names, the formula of its
    displacement into the beads, the fixes that act for it (``wall_fixes`` of the deck) and their force columns."""
    walls = p.wall_drives
    if walls is None:
        return []
    out = []
    for n, (k, sign, signal, name) in enumerate(zip(walls.wall, walls.sign, walls.signals, walls.names), start=1):
        wall = p.walls[int(k)]
        var = f"wall{n}"
        normal = wall.inward_normal
        axis = 0 if wall.axis == "x" else 1
        point = ["0.0", "0.0", "0.0"]
        point[axis] = _num(wall.position_m)
        move = ["NULL", "NULL", "NULL"]
        move[axis] = f"v_{var}_x"
        fixes = [f for f in wall_fixes if f.name == wall.name]
        column = "2" if wall.axis == "x" else "3"
        out.append({"name": name, "wall": wall.name, "var": var, "region": f"{var}_plane",
                    "start": _num(signal.start_s), "formula": signal_formula(signal, f"v_{var}_s"),
                    "sign": _num(sign), "point": " ".join(point),
                    "normal": f"{_num(normal[0])} {_num(normal[1])} 0.0", "move": " ".join(move),
                    "kind": signal.kind.replace("_", " "), "end": f"{signal.end_s:.6g}",
                    "forces": [{"compute": f"{f.id}_sum", "group": f.group, "column": f"f_{f.id}[{column}]"}
                               for f in fixes],
                    "ahead": signal_formula(signal, f"(v_{var}_s+dt)"),
                    "behind": signal_formula(signal, f"(v_{var}_s-dt)")})
    return out


def wall_force_formula(w: dict) -> str:
    """A moved wall's force on the beads along its inward normal (N): its fixes' summed force columns, signed."""
    return f"{w['sign']}*(" + "+".join(f"c_{f['compute']}" for f in w["forces"]) + ")" if w["forces"] else "0.0"


def drive_work_formula(p, walls: list[dict]) -> str:
    """The drives' work (J) at a step, as the reference's velocity Verlet sums it: the bead drives' trapezoid rule
    of their power (a running mean of it over steps 0..n, times n + 1, less half its ends), and each moved wall's
    sum of its mean force over a step times the step's displacement, sum over k of 1/2 (F_k + F_k+1) (u_k+1 - u_k)
    = sum over k = 0..n of 1/2 F_k (u_k+1 - u_k-1) less 1/2 F_n (u_n+1 - u_n) (u = 0 before it starts)."""
    terms = []
    if p.drives is not None:
        terms.append(f"dt*((step+1)*f_{contract.DRIVE_POWER_FIX}-0.5*({initial_drive_power(p)!r}+v_drive_power))")
    if walls:
        tails = "+".join(f"0.5*v_{w['var']}_f*(({w['ahead']})-v_{w['var']}_u)" for w in walls)
        terms.append(f"(step+1)*f_{contract.WALL_WORK_FIX}-({tails})")
    return "+".join(terms)


def drive_context(p, wall_fixes=()) -> dict:
    """What the deck template takes of the drives of ``p``: each bead drive, each moved wall (its fixes among
    ``wall_fixes``), the drive file, the bead drives' power formula and the work's (empty lists for an undriven
    scene)."""
    walls = deck_wall_drives(p, wall_fixes)
    for w in walls:
        w["force"] = wall_force_formula(w)
    return {"drives": deck_drives(p), "moved_walls": walls, "drive_file": contract.DRIVE_WORK_FILE,
            "drive_power": drive_power_formula(p), "drive_work": drive_work_formula(p, walls)}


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
