"""Accurate by default and every run checked (granlmp.studies.accuracy, `granlmp run` without --dt).

The truth every test holds the runs to is DOP853 at rtol 1e-12 (an independent, adaptive, order-8 solve of
the same equations); the tolerance, 1e-3 V0 on the chain beads, is the default's definition."""

from __future__ import annotations

import math

import pytest

from granlmp import RunSettings, Series, preset, run_lammps
from granlmp.analysis import compare
from granlmp.cli import main
from granlmp.engines import run_reference
from granlmp.errors import SettingsError
from granlmp.model import Scene, channel
from granlmp.physics import prepare
from granlmp.studies import accuracy

TOL = accuracy.DEFAULT_TOL


def aluminium_light(v0_bar: float = 1e-3) -> Scene:
    """The scene a new user tried: paper-heterogeneous with aluminium light beads of R1/2 between the coupled
    segments, V0_bar 1e-3 (at the old default dt 0.01 its light beads were off by 3.2e-2 V0 to tau 400)."""
    data = preset("paper-heterogeneous").to_dict()
    data["name"] = "aluminium-light"
    data["materials"]["aluminium"] = {"youngs_modulus_pa": 70e9, "poisson_ratio": 0.33, "density_kg_m3": 2700.0}
    data["kinds"]["light"]["material"] = "aluminium"
    data["excitation"]["v0_bar"] = v0_bar
    return Scene.from_dict(data)


def truth(scene, settings):
    return run_reference(scene, None, RunSettings(tau_end=settings.tau_end, frame_every_tau=settings.frame_every_tau),
                         method="dop853", progress=False)


@pytest.mark.usefixtures("lammps_module")
def test_a_run_without_dt_meets_the_tolerance_on_light_beads_where_the_old_default_did_not(tmp_path, capsys):
    scene = aluminium_light()
    path = tmp_path / "scene.toml"
    path.write_text(scene.to_toml(), encoding="utf-8")
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0   # tau 400, as the user ran it
    text = capsys.readouterr().out
    assert "chosen for tol 0.001 on the chain beads" in text and "checked against the reference" in text
    series = Series.from_h5(out / "series.h5")
    exact = truth(scene, RunSettings())
    error = compare(series, exact).max_dv_chain
    assert error <= TOL
    # the stored check is the run's error as DOP853 gives it, to the reference's own error (a tenth of tol)
    assert series.attrs["check_max_dv_chain"] == pytest.approx(error, abs=accuracy.REFERENCE_SHARE * TOL)
    assert series.attrs["dt_choice"] == "measured" and series.attrs["check_passed"]
    # the trap was real: dt 0.01 misses the tolerance on this scene's chain beads, by far
    old = run_lammps(scene, None, RunSettings(), progress=False)
    assert compare(old, exact).max_dv_chain > 3 * TOL


@pytest.mark.usefixtures("lammps_module")
def test_every_run_says_and_stores_its_check_and_no_check_turns_it_off(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "chain-1d", "--dt", "0.02", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    line = next(x for x in text.splitlines() if "checked against the reference" in x)
    series = Series.from_h5(out / "series.h5")
    exact = truth(series.scene, RunSettings())
    c = compare(series, exact)
    assert series.attrs["check_max_dv_chain"] == pytest.approx(c.max_dv_chain, abs=1e-6)
    assert f"{series.attrs['check_max_dv_chain']:.2g}" in line and "within --tol 0.001" in line
    assert series.attrs["dt_choice"] == "given" and series.attrs["check_reference"] == "reference-rk4"
    assert series.attrs["check_arrival_shift_tau"] == pytest.approx(c.arrival_shift_tau, abs=1e-3)

    assert main(["run", "chain-1d", "--tau-end", "40", "--out", str(out), "--quiet", "--force", "--no-check"]) == 0
    assert "not checked against the reference: asked not to (--no-check)" in capsys.readouterr().out
    series = Series.from_h5(out / "series.h5")
    assert "check_max_dv_chain" not in series.attrs and series.attrs["dt_choice"] == "heavy-bead model"
    assert main(["run", "chain-1d", "--out", str(tmp_path / "x"), "--check", "--no-check"]) == 2
    assert "--no-check" in capsys.readouterr().err and not (tmp_path / "x").exists()


@pytest.mark.usefixtures("lammps_module")
def test_a_run_above_its_tolerance_warns(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "paper-homogeneous", "--dt", "0.05", "--out", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "ABOVE --tol 0.001" in captured.out
    assert "warning: the run is off by" in captured.err and "above --tol 0.001" in captured.err
    series = Series.from_h5(out / "series.h5")
    assert not series.attrs["check_passed"] and series.attrs["check_max_dv_chain"] > TOL


def test_big_scenes_on_many_ranks_skip_the_check_and_say_why():
    p = prepare(channel([("heavy", 400, True)], chains=12))   # 4,800 chain beads and 4,400 coupling beads
    settings = RunSettings()
    cost = accuracy.estimate(p, settings, choosing=False, n_ranks=16)
    assert cost.check_s > max(accuracy.CHECK_MAX_SHARE * cost.run_s, accuracy.CHECK_FREE_S)
    plan = accuracy.plan_run(p, settings, dt_given=True, n_ranks=16)
    assert plan.reference is None and "force_check=True runs it" in plan.skipped
    assert accuracy.estimate(p, settings, choosing=False, n_ranks=1).affordable   # on one rank it is checked
    with pytest.raises(SettingsError):
        accuracy.plan_run(p, settings, dt_given=True, check=False, force_check=True)


@pytest.mark.parametrize("method", ["rk4", "verlet"])
def test_the_reference_fixed_step_methods_choose_their_dt_too(method, tmp_path, capsys):
    # the light aluminium beads to tau 400: a scene whose dt the tolerance sets (RK4 against DOP853, measured:
    # 2.9e-4 V0 on the chain beads at dt 0.01, 1.7e-2 at dt 0.05)
    path = tmp_path / "scene.toml"
    path.write_text(aluminium_light().to_toml(), encoding="utf-8")
    out = tmp_path / method
    assert main(["reference", str(path), "--method", method, "--out", str(out)]) == 0
    assert "chosen for --tol 0.001" in capsys.readouterr().out
    series = Series.from_h5(out / "series.h5")
    assert compare(series, truth(series.scene, RunSettings())).max_dv_chain <= TOL
    assert main(["reference", "chain-1d", "--method", "dop853", "--tol", "1e-3", "--out", str(tmp_path / "d")]) == 2
    assert "dop853 takes --rtol" in capsys.readouterr().err


def one_d_aluminium() -> Scene:
    """10 steel beads then 10 aluminium beads of R1/2 (mass ratio 1/23), V0_bar 1e-3: the heavy-bead model,
    which does not see the light beads, gives a first trial dt that misses tol there (several times over), so
    the trials, not the first guess, set the choice."""
    data = preset("chain-1d").to_dict()
    data["name"] = "one-d-aluminium"
    data["materials"]["aluminium"] = {"youngs_modulus_pa": 70e9, "poisson_ratio": 0.33, "density_kg_m3": 2700.0}
    data["kinds"]["light"] = {"radius_m": 0.00625, "material": "aluminium"}
    data["layout"]["segments"] = [{"kind": "heavy", "count": 10}, {"kind": "light", "count": 10}]
    data["excitation"]["v0_bar"] = 1e-3
    return Scene.from_dict(data)


@pytest.mark.usefixtures("lammps_module")
@pytest.mark.parametrize("scene, tau_end", [(preset("paper-homogeneous"), 100.0), (one_d_aluminium(), 200.0)],
                         ids=["paper-homogeneous", "one-d-aluminium"])
def test_the_chosen_dt_is_near_the_largest_that_meets_the_tolerance(scene, tau_end):
    p = prepare(scene)
    settings = RunSettings(tau_end=tau_end)
    plan = accuracy.plan_run(p, settings, dt_given=False)
    exact = truth(p, settings)
    chosen = plan.settings.dt_tau
    assert compare(run_lammps(p, None, plan.settings, progress=False), exact).max_dv_chain <= TOL
    # the first dt on the frame grid 1.3x above the choice misses the tolerance (the bound on the cost)
    every = plan.settings.frame_every_tau
    above = accuracy.on_frames(plan.settings, every / math.floor(every / (1.3 * chosen)))
    assert above.dt_tau >= 1.3 * chosen
    assert compare(run_lammps(p, None, above, progress=False), exact).max_dv_chain > TOL


def test_the_reference_estimate_bounds_its_error():
    # Richardson's estimate against twice the dt, where it matters most: RK4 as the result, at the largest dt it
    # allows. The true error (DOP853) is within RK4_RESULT_SHARE's allowance of it (the estimate falls short by
    # up to 3.2x at tens of steps a contact), so the run meets tol (validation/default_dt.md lists every scene)
    for scene in (aluminium_light(), preset("paper-homogeneous")):
        p = prepare(scene)
        settings = RunSettings(tau_end=100.0)
        ref = accuracy.reference_solution(p, accuracy.frame_grid(settings), TOL, share=accuracy.RK4_RESULT_SHARE,
                                          largest=True)
        true = compare(ref.series, truth(p, settings)).max_dv_chain
        assert ref.error_estimate <= accuracy.RK4_RESULT_SHARE * TOL
        assert true <= TOL and true <= 1 / accuracy.RK4_RESULT_SHARE * ref.error_estimate
