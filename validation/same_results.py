"""Are two versions of granlmp the same in their results? Series bit for bit, decks line for line.

A refactoring is held to its results. This script runs a fixed set of cases with the granlmp it imports
and writes what they produce into a directory; run it once with the old version and once with the new,
then compare the two directories:

    python validation/same_results.py --out /tmp/before          # with the old granlmp installed
    python validation/same_results.py --out /tmp/after           # with the new one
    python validation/same_results.py --compare /tmp/before /tmp/after

Cases: the three presets with LAMMPS at the defaults (tau 400), the reference RK4 at its default step and
DOP853 at its default rtol; LAMMPS through each path a run can take (the worker process with the dump
follower, the binary dump, two MPI ranks); and the decks of the presets and of scenes that exercise every
branch of the templates (pruned and full, two materials, walls of another material, a balanced MPI deck).
It uses only the package's top-level API, which both versions have.

``--compare`` prints every series dataset that differs (with its largest relative difference) and every
deck line that differs, and exits 1 if anything does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from pathlib import Path

#: The physics of a series: compared bit for bit.
PHYSICS = ("series/time", "series/tau", "series/vx", "series/vy", "series/ux", "series/uy",
           "series/kinetic_energy", "series/potential_energy", "series/pair_energy", "series/wall_energy",
           "series/total_energy", "series/transmitted_force", "beads/chain", "beads/index", "beads/radius",
           "beads/mass", "beads/x0", "beads/y0", "contacts/pair_i", "contacts/pair_j", "contacts/pair_k",
           "contacts/wall_bead", "contacts/wall_index", "contacts/wall_k")


def scenes():
    import granlmp

    steel = granlmp.Material("steel", 193e9, 0.3, 7930.0)
    soft = granlmp.Material("soft", 70e9, 0.33, 2700.0)
    het = granlmp.preset("paper-heterogeneous")
    two_materials = het.with_changes(
        materials=(steel, soft), wall_material="soft", walls=("bottom", "top", "right", "left"),
        kinds=(granlmp.BeadKind("heavy", 0.0125, "steel"), granlmp.BeadKind("light", 0.00625, "soft"),
               granlmp.BeadKind("coupling", (math.sqrt(2) - 1) * 0.0125, "steel")), name="two-materials")
    soft_walls = het.with_changes(materials=(steel, soft), wall_material="soft",
                                  walls=("bottom", "top", "right", "left"), name="soft-walls")
    return {
        "paper-homogeneous": granlmp.preset("paper-homogeneous"),
        "paper-heterogeneous": het,
        "chain-1d": granlmp.preset("chain-1d"),
        "two-materials": two_materials,
        "soft-walls": soft_walls,
        "long-coupled": granlmp.two_chain([("heavy", 600, True)], name="long-coupled"),
    }


def decks(out: Path) -> None:
    import granlmp

    all_scenes = scenes()
    cases = {}
    for name, scene in all_scenes.items():
        cases[name] = (scene, granlmp.RunSettings(), {})
        cases[f"{name}-full"] = (scene, granlmp.RunSettings(tau_end=50.0), {"prune": False})
    cases["paper-homogeneous-binary"] = (all_scenes["paper-homogeneous"], granlmp.RunSettings(), {"binary_dump": True})
    cases["long-coupled-np2"] = (all_scenes["long-coupled"], granlmp.RunSettings(tau_end=50.0), {"n_ranks": 2})
    cases["paper-heterogeneous-dt"] = (all_scenes["paper-heterogeneous"],
                                       granlmp.RunSettings(dt_tau=0.0037, tau_end=123.0, frame_every_tau=0.7), {})
    for name, (scene, settings, options) in cases.items():
        deck = granlmp.render_deck(scene, settings, **options)
        deck.write(out / "decks" / name)


def runs(out: Path, quick: bool) -> None:
    import granlmp

    presets = ("paper-homogeneous", "paper-heterogeneous", "chain-1d")
    tau_end = 40.0 if quick else 400.0
    default = granlmp.RunSettings(tau_end=tau_end)
    for name in presets:
        scene = granlmp.preset(name)
        granlmp.run_lammps(scene, out / "runs" / f"{name}-lammps", default, progress=False)
        granlmp.run_reference(scene, out / "runs" / f"{name}-rk4", default, method="rk4")
        granlmp.run_reference(scene, out / "runs" / f"{name}-dop853", default, method="dop853")
    hom = granlmp.preset("paper-homogeneous")
    # 4.7 million dump numbers: the worker process and the dump follower (with energies in its thread)
    granlmp.run_lammps(hom, out / "runs" / "hom-worker", granlmp.RunSettings(tau_end=100.0, frame_every_tau=0.01),
                       progress=False)
    het = granlmp.preset("paper-heterogeneous")
    granlmp.run_lammps(het, out / "runs" / "het-binary", default, progress=False, binary_dump=True)
    granlmp.run_lammps(het, out / "runs" / "het-np2", granlmp.RunSettings(tau_end=50.0), progress=False, n_ranks=2)


def fingerprint(path: Path) -> dict:
    import h5py

    with h5py.File(path, "r") as f:
        out = {}
        for name in PHYSICS:
            out[name] = hashlib.sha256(f[name][()].tobytes()).hexdigest()
        for wall in f["series/wall_force"]:
            out[f"series/wall_force/{wall}"] = hashlib.sha256(f["series/wall_force"][wall][()].tobytes()).hexdigest()
    return out


def compare(a: Path, b: Path) -> int:
    import h5py
    import numpy as np

    differences = 0
    for series_a in sorted((a / "runs").glob("*/series.h5")):
        case = series_a.parent.name
        series_b = b / "runs" / case / "series.h5"
        if not series_b.is_file():
            print(f"{case}: missing in {b}")
            differences += 1
            continue
        with h5py.File(series_a) as fa, h5py.File(series_b) as fb:
            names = list(PHYSICS) + [f"series/wall_force/{w}" for w in fa["series/wall_force"]]
            same = 0
            for name in names:
                if name not in fb:
                    print(f"{case}: {name} missing in {b}")
                    differences += 1
                    continue
                x, y = fa[name][()], fb[name][()]
                if x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes():
                    same += 1
                    continue
                differences += 1
                if x.shape != y.shape:
                    print(f"{case}: {name}: shapes {x.shape} and {y.shape}")
                else:
                    scale = max(float(np.abs(x).max()), 1e-300)
                    print(f"{case}: {name}: max |a - b| / max |a| = {float(np.abs(x - y).max()) / scale:.3e}")
            print(f"{case}: {same} of {len(names)} datasets bit for bit")
    for deck_a in sorted((a / "decks").iterdir()):
        deck_b = b / "decks" / deck_a.name
        for file_a in sorted(deck_a.iterdir()):
            file_b = deck_b / file_a.name
            lines_a = file_a.read_text().splitlines()
            lines_b = file_b.read_text().splitlines() if file_b.is_file() else []
            if lines_a == lines_b:
                continue
            import difflib
            diff = [line for line in difflib.unified_diff(lines_a, lines_b, lineterm="", n=0)
                    if line[:1] in "+-" and not line.startswith(("+++", "---"))]
            differences += 1
            print(f"deck {deck_a.name}/{file_a.name}: {len(diff)} lines differ")
            for line in diff[:40]:
                print(f"    {line}")
    print("the same" if not differences else f"{differences} difference(s)")
    return 1 if differences else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="write this version's results here")
    parser.add_argument("--quick", action="store_true", help="presets to tau 40 instead of 400")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"), help="compare two result directories")
    args = parser.parse_args(argv)
    if args.compare:
        return compare(*args.compare)
    if not args.out:
        parser.error("give --out DIR or --compare A B")
    import granlmp

    args.out.mkdir(parents=True, exist_ok=True)
    decks(args.out)
    runs(args.out, args.quick)
    prints = {p.parent.name: fingerprint(p) for p in sorted((args.out / "runs").glob("*/series.h5"))}
    (args.out / "fingerprints.json").write_text(json.dumps({"granlmp": granlmp.__version__, "series": prints},
                                                           indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
