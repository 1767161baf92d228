"""A scene of one's own: three chains with aluminium light beads between steel segments, struck by a striker.

Built in Python (the same scene as a TOML file is written beside it, for `granlmp run my-scene.toml`), drawn
to scale before it runs, run on the reference solver's RK4 with its dt chosen for a tolerance (1e-3 V0 on the
chain beads), and summarised. Lengths in m, speeds in m/s, times in tau (tau = 1 is 7.2 us for these steel
beads).

    python examples/02_own_scene.py [--out runs/examples/own] [--tau-end 300]
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import granlmp
from granlmp import plots
from granlmp.analysis import summarize
from granlmp.model.materials import STEEL

ALUMINIUM = granlmp.Material("aluminium", youngs_modulus_pa=70e9, poisson_ratio=0.33, density_kg_m3=2700.0)
R1 = 0.0125   # m, the heavy beads' radius


def build() -> granlmp.Scene:
    scene = granlmp.channel([("heavy", 6, True), ("light", 8, False), ("heavy", 6, True)], chains=3,
                            struck_chain=2, v0_m_s=0.5, name="three-chains-aluminium")
    # the light beads of aluminium (R1 / 2): a kind's material is a name among the scene's materials
    kinds = tuple(granlmp.BeadKind("light", 0.5 * R1, "aluminium") if k.name == "light" else k for k in scene.kinds)
    scene = scene.with_changes(materials=(STEEL, ALUMINIUM), kinds=kinds)
    # a heavy striker hits the middle chain's first bead, instead of that bead moving at t = 0
    return granlmp.with_striker(scene, "heavy", gap_m=0.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/examples/own"))
    parser.add_argument("--tau-end", type=float, default=300.0)
    args = parser.parse_args()
    scene = build()
    args.out.mkdir(parents=True, exist_ok=True)
    settings = granlmp.RunSettings(tau_end=args.tau_end)
    (args.out / "my-scene.toml").write_text(scene.to_toml(settings), encoding="utf-8")
    plots.layout(scene, args.out / "layout.png")
    from granlmp.studies import accuracy

    p = granlmp.prepare(scene)
    # RK4's dt for 1e-3 V0 on the chain beads up to the scene's horizon, from its own Richardson estimate (what
    # `granlmp reference --method rk4` does without --dt)
    rk4, how, horizon = accuracy.fixed_step_settings(p, settings, 1e-3, "rk4")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        series = granlmp.get_engine("rk4").run(p, args.out / "run", rk4, force=True,
                                               annotate=lambda s: s.attrs.update(horizon.attrs()))
    print(f"{scene.name}: {p.n_beads} beads, {p.network.n_pairs} contacts; RK4 at dt {rk4.dt_tau:.4g} tau ({how})")
    print(f"  {horizon.line()}")
    print(summarize(series).text())
    plots.plot_series(series, args.out / "run" / "figures")
    print(f"  scene file: {args.out / 'my-scene.toml'}; layout: {args.out / 'layout.png'}")


if __name__ == "__main__":
    main()
