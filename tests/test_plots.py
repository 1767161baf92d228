"""Every figure, drawn from short real runs (LAMMPS and the reference solver), and the CLI around them.

The runs are short (tau <= 60): the pulse does not reach the right wall, so
the figures also meet the case of a transmitted force that is still zero.
One longer 1D reference run (tau = 200) reaches the wall.
"""

from __future__ import annotations

import json
import subprocess
import sys

import h5py
import numpy as np
import pytest

from granlmp import RunSettings, chain_1d, paper_heterogeneous, paper_homogeneous, plots
from granlmp.errors import GranlmpError
from granlmp import run_lammps, run_reference

from anchors import nesterenko_speed_m_s
from figures import assert_drawn

SHORT = RunSettings(tau_end=30.0, frame_every_tau=0.5)


@pytest.fixture(scope="module")
def runs(tmp_path_factory, lammps_module):
    root = tmp_path_factory.mktemp("runs")
    hom = run_lammps(paper_homogeneous(), root / "hom", SHORT, progress=False)
    het = run_reference(paper_heterogeneous(), root / "het", SHORT, method="rk4")
    one = run_reference(chain_1d(), root / "one", RunSettings(tau_end=200.0, frame_every_tau=0.5), method="rk4")
    hom_ref = run_reference(paper_homogeneous(), root / "hom-ref", SHORT, method="rk4")
    return {"root": root, "hom": hom, "het": het, "one": one, "hom_ref": hom_ref}


def assert_file_is_a_figure(path, fmt="png"):
    data = path.read_bytes()
    # more than a blank canvas, which saves as 3.3 kB PNG / 1.1 kB SVG / 1.2 kB PDF at DPI 130 (measured, see
    # tests/figures.py); empty axes pass this, so what is drawn is checked on the Figure itself (assert_image)
    assert len(data) > 5000, f"{path} is only {len(data)} bytes"
    magic = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml"}[fmt]
    assert data.startswith(magic)
    assert not list(path.parent.glob(".*.tmp-*")), "a temporary figure was left behind"


def assert_image(saved, path, fmt="png"):
    """The file is a figure, and every axes of the Figure saved to it (``saved``: the saved_figures fixture,
    conftest.py) has something drawn (tests/figures.py)."""
    assert_file_is_a_figure(path, fmt)
    assert_drawn(saved[path], path.name)


@pytest.mark.parametrize("key", ["hom", "het", "one"])
@pytest.mark.parametrize("si", [False, True])
def test_every_standard_figure(runs, tmp_path, key, si, saved_figures):
    paths = plots.plot_series(runs[key], tmp_path, si=si)
    expected = set(plots.STANDARD_FIGURES) - {"sensors"}   # the presets have no sensors (test_contact_forces.py)
    if key == "one":
        expected -= {"equipartition", "spacetime-vy", "energy-share"}
    assert {p.stem for p in paths} == expected
    for p in paths:
        assert_image(saved_figures, p)


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_other_formats(runs, tmp_path, fmt, saved_figures):
    assert_image(saved_figures, plots.end_energies(runs["one"], tmp_path / f"e.{fmt}"), fmt)
    assert_image(saved_figures, plots.space_time(runs["hom"], tmp_path / f"s.{fmt}", "vy"), fmt)


def test_single_figures(runs, tmp_path, saved_figures):
    saved = saved_figures
    assert_image(saved, plots.velocities(runs["hom"], tmp_path / "v.png", tau_max=20.0))
    assert_image(saved, plots.transmitted_forces([runs["one"], runs["hom"]], tmp_path / "f.png", labels=["1D", "2D"]))
    assert_image(saved, plots.overlay(runs["hom"], runs["hom_ref"], [(1, 1), (2, 3), (3, 1)], tmp_path / "o.png",
                                      label_a="LAMMPS", label_b="RK4"))
    assert_image(saved, plots.equipartition(runs["hom"], tmp_path / "q.png"))
    assert_image(saved, plots.transverse_reach([runs["hom"], runs["het"]], tmp_path / "r.png"))


def test_refusals(runs, tmp_path):
    with pytest.raises(GranlmpError, match="suffix must be one of"):
        plots.end_energies(runs["one"], tmp_path / "e.jpg")
    with pytest.raises(GranlmpError, match="not a space-time quantity"):
        plots.space_time(runs["hom"], tmp_path / "s.png", "pressure")
    with pytest.raises(GranlmpError, match="one chain"):
        plots.equipartition(runs["one"], tmp_path / "q.png")
    with pytest.raises(GranlmpError, match="figure format"):
        plots.plot_series(runs["one"], tmp_path, fmt="gif")
    assert not list(tmp_path.iterdir())


def cli(*args):
    return subprocess.run([sys.executable, "-m", "granlmp.cli", *args], capture_output=True, text=True, timeout=300)


def test_cli_plot_and_summary(runs, tmp_path):
    h5 = runs["root"] / "one" / "series.h5"
    r = cli("plot", str(h5), "--out", str(tmp_path / "figs"), "--format", "svg", "--si")
    assert r.returncode == 0, r.stderr
    # len(STANDARD_FIGURES) - 3: one chain has no equipartition, spacetime-vy, energy-share
    assert "5 figures of chain-1d" in r.stdout
    # (another process drew them: the files are checked here, what the same functions draw in
    # test_every_standard_figure)
    for stem in ("layout", "velocities", "spacetime-vx", "spacetime-ke", "end-energies"):
        assert_file_is_a_figure(tmp_path / "figs" / f"{stem}.svg", "svg")
    r = cli("summary", str(h5), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["scene"] == "chain-1d" and d["equipartition_bead"] is None
    # 307.8 N: validation/REPORT.md (LAMMPS and the reference; the engines' peaks agree to 4e-7,
    # tests/test_engines_agree.py), printed there to 4 digits, hence abs 0.05 (measured 307.808 N here).
    assert d["peak_force_n"] == pytest.approx(307.8, abs=0.05)
    # the peak time is the file's own peak: the vertex of the parabola through its largest frame and the two beside
    with h5py.File(h5) as f:
        tau, force = f["series/tau"][()], f["series/transmitted_force"][()]
    k = int(np.argmax(force))
    f0, f1, f2 = force[k - 1 : k + 2]
    vertex = tau[k] + 0.5 * (tau[k + 1] - tau[k]) * (f0 - f2) / (f0 - 2 * f1 + f2)
    assert d["peak_force_tau"] == pytest.approx(vertex, abs=1e-9)
    # and the physics of its arrival: Nesterenko's solitary wave (tests/anchors.py; its peak bead velocity 0.682 V0,
    # SPEC sec. 2) crosses the 19 diameters to the last bead in 141.5 tau; it forms over the first beads, slower,
    # so it arrives later: measured 152.655 tau (+7.9 %), both engines (tests/test_engines_agree.py)
    scene = chain_1d()
    steel = scene.material(scene.kind("heavy").material)
    speed = nesterenko_speed_m_s(steel.youngs_modulus_pa, steel.poisson_ratio, steel.density_kg_m3, 0.682 * scene.v0_m_s)
    travel_tau = 19 * 2 * scene.r1_m / speed * scene.zeta**0.5
    assert travel_tau == pytest.approx(141.5, abs=0.05)
    assert travel_tau < d["peak_force_tau"] < 1.10 * travel_tau
    r = cli("summary", str(runs["root"] / "hom" / "series.h5"))
    assert r.returncode == 0 and "energy attenuation" in r.stdout


@pytest.mark.parametrize("args, message", [
    (["plot", "missing.h5", "--out", "x"], "cannot read missing.h5"),
    (["plot", "{h5}", "--out", "x", "--format", "gif"], "invalid choice"),
    (["plot", "{h5}", "--out", "{h5}"], "cannot write"),
    (["summary", "{h5}", "--rtol", "0"], "--rtol must lie in (0, 1)"),
    (["summary", "{h5}", "--rtol", "nan"], "--rtol must lie in (0, 1)"),
])
def test_cli_refusals(runs, tmp_path, args, message):
    h5 = str(runs["root"] / "one" / "series.h5")
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", *[a.replace("{h5}", h5) for a in args]],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_the_layout_figure_draws_every_bead_and_wall_to_scale(tmp_path, saved_figures):
    """One circle per bead at its centre with its radius (mm), a line per wall at its position, an arrow per
    moving bead: a hexagonal strip with a striker and a precompression."""
    import granlmp
    from granlmp.model.loading import Precompression

    scene = granlmp.with_striker(granlmp.hexagonal_strip(3, 6), "heavy", gap_m=1e-3).with_changes(
        walls=("bottom", "top", "right"), precompression=Precompression(5.0))
    path = plots.layout(scene, tmp_path / "layout.png")
    fig = saved_figures[path]
    ax = fig.axes[0]
    p = granlmp.prepare(scene)
    from matplotlib.collections import PatchCollection

    circles = [path.vertices for coll in ax.collections if isinstance(coll, PatchCollection)
               for path in coll.get_paths()]
    assert len(circles) == p.n_beads
    drawn = sorted((round(float((v[:, 0].max() + v[:, 0].min()) / 2), 6), round(float((v[:, 1].max() + v[:, 1].min()) / 2), 6),
                    round(float((v[:, 0].max() - v[:, 0].min()) / 2), 6)) for v in circles)
    expected = sorted((round(float(x * 1e3), 6), round(float(y * 1e3), 6), round(float(r * 1e3), 6))
                      for (x, y), r in zip(p.position, p.radius))
    np.testing.assert_allclose(drawn, expected, atol=1e-6)
    walls = [line for line in ax.get_lines() if line.get_linewidth() == 4 and len(line.get_xdata())]
    at = sorted(set(np.round(np.r_[[line.get_xdata()[0] for line in walls if line.get_xdata()[0] ==
                                    line.get_xdata()[1]], [line.get_ydata()[0] for line in walls
                                                           if line.get_ydata()[0] == line.get_ydata()[1]]], 9)))
    expected = sorted(np.round([w.position_m * 1e3 for w in p.walls], 9))
    assert at == expected
    arrows = [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None]
    assert len(arrows) == len(p.moving_beads) + len(p.scene.loaded_beads)


def test_a_damped_run_s_energy_shares_stack_to_e0_with_the_dissipated_energy(tmp_path, saved_figures):
    """With damped contacts the shares are of E0 and the dissipated energy is the top band: the stack reaches
    1 at every frame to the reference's energy balance (1e-9)."""
    import granlmp

    scene = granlmp.preset("paper-homogeneous").with_changes(
        damping=(granlmp.Damping(("steel", "steel"), "coeff_restitution", 0.7),))
    series = granlmp.run_reference(scene, None, granlmp.RunSettings(tau_end=60.0), method="rk4")
    path = plots.energy_share(series, tmp_path / "share.png")
    ax = saved_figures[path].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[-1] == "dissipated" and len(labels) == len(series.prepared.groups()) + 1
    v = ax.collections[-1].get_paths()[0].vertices          # the top band's polygon: upper and lower edges
    upper = {}
    for x, y in v:
        upper[round(float(x), 9)] = max(upper.get(round(float(x), 9), -1.0), float(y))
    assert len(upper) >= series.n_frames - 1
    np.testing.assert_allclose(list(upper.values()), 1.0, atol=1e-6)
    assert series.dissipated_energy[-1] / series.balance_energy[0] > 0.1      # the band is there
