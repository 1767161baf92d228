"""Time series of a run (LAMMPS or reference solver) and their HDF5 file, ``series.h5``.

A :class:`Series` holds, on one time grid, the velocities and displacements
of every bead, each wall's normal force on every bead, the transmitted force,
and the kinetic and contact potential energies. Energies come from the
float64 displacements and the scene's contact network, never from float32
positions. Whatever engine produced the motion, the file has one schema
(SPEC sec. 4), SI units, a ``units`` attribute on every dataset:

    /beads/{chain, index, radius, mass, x0, y0}
    /contacts/{pair_i, pair_j, pair_k, wall_bead, wall_index, wall_k}   (0-based bead numbers)
    /series/{time, tau, vx, vy, ux, uy, kinetic_energy, potential_energy,
             pair_energy, wall_energy, total_energy, transmitted_force}
    /series/wall_force/<wall>
    root attributes: engine, dt, v0, zeta, scene (TOML), tau_end, frame_stride, ...

Writes are atomic: a temporary name in the same directory, then a rename.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .contacts import ContactNetwork, MotionEnergies, bead_arrays, build_network
from .errors import GranlmpError
from .machine import usable_cores
from .scene import CHAIN_EXCITED, Scene

SCHEMA_VERSION = 1

#: Units of every dataset, by its path in series.h5.
UNITS = {
    "beads/chain": "1", "beads/index": "1", "beads/radius": "m", "beads/mass": "kg",
    "beads/x0": "m", "beads/y0": "m",
    "contacts/pair_i": "1", "contacts/pair_j": "1", "contacts/pair_k": "N/m^1.5",
    "contacts/wall_bead": "1", "contacts/wall_index": "1", "contacts/wall_k": "N/m^1.5",
    "series/time": "s", "series/tau": "1", "series/vx": "m/s", "series/vy": "m/s",
    "series/ux": "m", "series/uy": "m", "series/kinetic_energy": "J", "series/potential_energy": "J",
    "series/pair_energy": "J", "series/wall_energy": "J", "series/total_energy": "J",
    "series/transmitted_force": "N", "series/wall_force": "N",
}

DESCRIPTIONS = {
    "contacts/pair_i": "0-based position in /beads of the pair's first bead",
    "contacts/pair_j": "0-based position in /beads of the pair's second bead",
    "contacts/wall_bead": "0-based position in /beads of the bead touching the wall",
    "contacts/wall_index": "0-based position of the wall in the root attribute wall_names",
    "beads/chain": "1 excited chain, 2 absorbing chain, 3 coupling beads",
    "beads/index": "1-based position along its chain",
    "series/tau": "dimensionless time sqrt(zeta) t",
    "series/ux": "x displacement from t = 0", "series/uy": "y displacement from t = 0",
    "series/kinetic_energy": "per bead, 1/2 m (vx^2 + vy^2)",
    "series/potential_energy": "per bead: half of each of its pair contacts' Hertz energy plus its wall contacts' energy",
    "series/pair_energy": "Hertz energy 2/5 k delta^2.5 of each network pair (contacts/pair_i, pair_j)",
    "series/wall_energy": "Hertz energy of each network bead-wall contact (contacts/wall_bead)",
    "series/total_energy": "kinetic plus contact potential energy of the whole scene",
    "series/transmitted_force": "normal force on the right wall from the excited chain's last bead, positive in compression",
    "series/wall_force": "normal force of that wall on each bead, positive in compression",
}


@dataclass(eq=False)
class Series:
    """Velocity, displacement, force and energy series of one run, SI units.

    Arrays are (n_frames,) or (n_frames, n_beads), beads in ``scene.beads``
    order. Build one with :meth:`from_motion` (energies and transmitted
    force derived here) or read one with :meth:`from_h5`.
    """

    scene: Scene
    engine: str
    dt_s: float
    frame_stride: int
    time_s: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    ux: np.ndarray
    uy: np.ndarray
    wall_force: dict[str, np.ndarray]
    kinetic_energy: np.ndarray
    potential_energy: np.ndarray
    pair_energy: np.ndarray
    wall_energy: np.ndarray
    transmitted_force: np.ndarray
    attrs: dict[str, Any] = field(default_factory=dict)

    # ----- derived views
    @property
    def tau(self) -> np.ndarray:
        """Dimensionless time sqrt(zeta) t."""
        return self.time_s * np.sqrt(self.scene.zeta)

    @property
    def v0_m_s(self) -> float:
        return self.scene.v0_m_s

    @property
    def total_energy(self) -> np.ndarray:
        """Kinetic plus contact potential energy of the scene (J), per frame."""
        return self.kinetic_energy.sum(axis=1) + self.potential_energy.sum(axis=1)

    @property
    def n_frames(self) -> int:
        return len(self.time_s)

    def bead(self, chain: int, index: int) -> int:
        """Column of bead ``index`` (1-based) of ``chain``."""
        return self.scene.bead_position(chain, index)

    # ----- construction
    @classmethod
    def from_motion(cls, scene: Scene, engine: str, dt_s: float, frame_stride: int, time_s: np.ndarray,
                    vx: np.ndarray, vy: np.ndarray, ux: np.ndarray, uy: np.ndarray,
                    wall_force: dict[str, np.ndarray], attrs: dict[str, Any] | None = None,
                    network: ContactNetwork | None = None, energies: MotionEnergies | None = None) -> "Series":
        """Series from the motion of every bead; energies and transmitted force derived.

        Parameters
        ----------
        time_s : (n_frames,) s
        vx, vy : (n_frames, n_beads) m/s
        ux, uy : (n_frames, n_beads) m, displacements from t = 0
        wall_force : dict wall name -> (n_frames, n_beads) N, positive in compression
        energies : MotionEnergies, optional
            The contact energies of the first frames, computed already (while the dump was parsed);
            the rest are computed here. Used only if it was made for n_frames frames.
        """
        b = bead_arrays(scene)
        n_beads = len(scene.beads)
        # C order, as series.h5 gives them back: sums over beads (the total energy) then add in the same
        # order whether a series was just computed (DOP853's frames are a transposed array) or read.
        vx, vy, ux, uy = (np.ascontiguousarray(a, dtype=float) for a in (vx, vy, ux, uy))
        if (energies is None or energies.n_frames != len(time_s)
                or (network is not None and network is not energies.network)):
            # Frame block by frame block: the whole-array form needs (frames x contacts x 2) temporaries,
            # gigabytes for thousands of beads; the numbers are the same.
            network = network or build_network(scene)
            energies = MotionEnergies(network, b["position"], len(time_s), n_beads)
        network = energies.network
        energies.extend(ux, uy, len(time_s), threads=usable_cores())
        pair_energy, wall_energy, potential, closing_max = energies.result()
        kinetic = 0.5 * b["mass"] * (vx**2 + vy**2)
        # Energies cover the network of t = 0; say so if a pair outside it came into contact.
        attrs = dict(attrs or {})
        if len(time_s) and closing_max.size and closing_max.max() > 0.0:
            n = int(np.argmax(closing_max))
            p, q = scene.beads[network.near_i[n]], scene.beads[network.near_j[n]]
            attrs["contacts_outside_network"] = int(np.sum(closing_max > 0.0))
            warnings.warn(f"chain {p.chain} bead {p.index} and chain {q.chain} bead {q.index} came into contact "
                          f"though they were apart at t = 0; the potential energy leaves such contacts out",
                          RuntimeWarning, stacklevel=2)
        if "right" in wall_force:
            last = scene.bead_position(CHAIN_EXCITED, scene.beads_per_chain)
            transmitted = wall_force["right"][:, last].copy()
        else:
            transmitted = np.full(len(time_s), np.nan)
        return cls(scene=scene, engine=engine, dt_s=float(dt_s), frame_stride=int(frame_stride),
                   time_s=np.asarray(time_s, dtype=float), vx=vx, vy=vy, ux=ux, uy=uy,
                   wall_force=dict(wall_force), kinetic_energy=kinetic, potential_energy=potential,
                   pair_energy=pair_energy, wall_energy=wall_energy, transmitted_force=transmitted,
                   attrs=attrs)

    @classmethod
    def from_lammps_dump(cls, raw, scene: Scene, deck, attrs: dict[str, Any] | None = None,
                         energies: MotionEnergies | None = None) -> "Series":
        """Series from a :class:`~granlmp.dump.RawDump` of a deck rendered by :func:`granlmp.deck.render_deck`
        (``energies``: see :meth:`from_motion`)."""
        c = raw.columns
        n_beads = len(scene.beads)
        if c["vx"].shape[1] != n_beads:
            raise GranlmpError(f"dump has {c['vx'].shape[1]} atoms, the scene {n_beads} beads")
        wall_force = {w.name: np.zeros_like(c["vx"]) for w in scene.wall_objects}
        normals = {w.name: w.inward_normal for w in scene.wall_objects}
        for fix in deck.wall_fixes:
            # f_ID[2|3] is the wall's force on the bead along x|y; along the inward normal it is the compression.
            sign = normals[fix.name][0 if fix.axis == "x" else 1]
            wall_force[fix.name] += sign * c[fix.force_column]
        return cls.from_motion(scene, engine="lammps", dt_s=deck.dt_s, frame_stride=deck.frame_stride,
                               time_s=raw.steps * deck.dt_s, vx=c["vx"], vy=c["vy"], ux=c["c_u[1]"],
                               uy=c["c_u[2]"], wall_force=wall_force, attrs=attrs, energies=energies)

    # ----- HDF5
    def to_h5(self, path: str | Path) -> Path:
        """Write ``series.h5`` atomically (temporary name, then rename)."""
        import h5py
        from . import __version__

        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        network = build_network(self.scene)
        b = bead_arrays(self.scene)
        try:
            with h5py.File(tmp, "w") as f:
                f.attrs.update({
                    "schema_version": SCHEMA_VERSION, "engine": self.engine, "dt": self.dt_s,
                    "v0": self.v0_m_s, "v0_bar": self.scene.v0_bar, "zeta": self.scene.zeta,
                    "r1": self.scene.r1_m, "scene": self.scene.to_toml(), "scene_name": self.scene.name,
                    "frame_stride": self.frame_stride,
                    "tau_end": float(self.tau[-1]) if self.n_frames else 0.0,
                    "granlmp_version": __version__,
                    "wall_names": list(self.wall_force),
                })
                for key, value in self.attrs.items():
                    f.attrs[key] = value
                data = {
                    "beads/chain": b["chain"], "beads/index": b["index"], "beads/radius": b["radius"],
                    "beads/mass": b["mass"], "beads/x0": b["position"][:, 0], "beads/y0": b["position"][:, 1],
                    "contacts/pair_i": network.pair_i, "contacts/pair_j": network.pair_j,
                    "contacts/pair_k": network.pair_k, "contacts/wall_bead": network.wall_bead,
                    "contacts/wall_index": network.wall_index, "contacts/wall_k": network.wall_k,
                    "series/time": self.time_s, "series/tau": self.tau, "series/vx": self.vx,
                    "series/vy": self.vy, "series/ux": self.ux, "series/uy": self.uy,
                    "series/kinetic_energy": self.kinetic_energy,
                    "series/potential_energy": self.potential_energy,
                    "series/pair_energy": self.pair_energy, "series/wall_energy": self.wall_energy,
                    "series/total_energy": self.total_energy,
                    "series/transmitted_force": self.transmitted_force,
                }
                for name, array in data.items():
                    _dataset(f, name, array, UNITS[name], DESCRIPTIONS.get(name))
                for wall, array in self.wall_force.items():
                    _dataset(f, f"series/wall_force/{wall}", array, "N", DESCRIPTIONS["series/wall_force"])
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
        return path

    @classmethod
    def from_h5(cls, path: str | Path) -> "Series":
        """Read a ``series.h5`` written by :meth:`to_h5`."""
        import h5py

        path = Path(path)
        try:
            f = h5py.File(path, "r")
        except (OSError, FileNotFoundError) as exc:
            raise GranlmpError(f"cannot read {path}: {exc}") from None
        with f:
            try:
                scene = Scene.from_toml(f.attrs["scene"], source=f"{path}:/scene")
                s = f["series"]
                reserved = {"schema_version", "engine", "dt", "v0", "v0_bar", "zeta", "r1", "scene",
                            "scene_name", "frame_stride", "tau_end", "granlmp_version", "wall_names"}
                return cls(
                    scene=scene, engine=str(f.attrs["engine"]), dt_s=float(f.attrs["dt"]),
                    frame_stride=int(f.attrs["frame_stride"]), time_s=s["time"][()],
                    vx=s["vx"][()], vy=s["vy"][()], ux=s["ux"][()], uy=s["uy"][()],
                    wall_force={w: s["wall_force"][w][()] for w in f.attrs.get("wall_names", list(s["wall_force"]))},
                    kinetic_energy=s["kinetic_energy"][()], potential_energy=s["potential_energy"][()],
                    pair_energy=s["pair_energy"][()], wall_energy=s["wall_energy"][()],
                    transmitted_force=s["transmitted_force"][()],
                    attrs={k: v for k, v in f.attrs.items() if k not in reserved})
            except KeyError as exc:
                raise GranlmpError(f"{path} is not a granlmp series file (missing {exc})") from None


def _dataset(f, name: str, array, units: str, description: str | None) -> None:
    d = f.create_dataset(name, data=np.asarray(array))
    d.attrs["units"] = units
    if description:
        d.attrs["description"] = description
