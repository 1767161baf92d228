"""Accurate by default over what can be predicted (granlmp.studies.accuracy, `granlmp run` without --dt).

The truth every test holds the runs to is DOP853 at rtol 1e-12 (an independent, adaptive, order-8 solve of
the same equations); the tolerance, 1e-3 V0 on the chain beads up to the run's horizon, is the default's
definition. Past the horizon (granlmp/studies/accuracy/horizon.py) runs are held to their statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlmp import RunSettings, Series, preset, run_lammps
from granlmp.analysis import compare
from granlmp.analysis.observed import against_ensemble, observed_from_series
from granlmp.cli import main
from granlmp.engines import run_reference
from granlmp.engines.reference.interrupt import StopFlag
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


def error_to(series, exact, tau: float) -> float:
    """max |dv| / V0 on the chain beads of ``series`` against ``exact`` on their frames up to ``tau``."""
    keep = series.tau <= tau * (1 + 1e-12)
    chain = ~series.prepared.is_coupling
    dv = np.hypot(series.vx[keep] - exact.vx[keep], series.vy[keep] - exact.vy[keep]) / series.v0_m_s
    return float(dv[:, chain].max())


@pytest.mark.usefixtures("lammps_module")
def test_a_default_run_meets_the_tolerance_up_to_its_horizon_on_light_beads(tmp_path, capsys):
    """The scene a new user tried. Its old figure, 3.9e-2 V0 at dt 0.01 to tau 400, was chaos past the horizon
    (tau 247 here): up to it dt 0.01 is within tol too, and past it no dt bounds the run pointwise."""
    scene = aluminium_light()
    path = tmp_path / "scene.toml"
    path.write_text(scene.to_toml(), encoding="utf-8")
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0   # tau 400, as the user ran it
    text = capsys.readouterr().out
    assert "horizon tau" in text and "checked against the reference" in text
    series = Series.from_h5(out / "series.h5")
    horizon = series.attrs["horizon_tau"]
    assert 0 < horizon < 400 and series.attrs["check_until_tau"] == horizon
    exact = truth(scene, RunSettings())
    error = error_to(series, exact, horizon)
    assert error <= TOL
    # the stored check is the run's error as DOP853 gives it, to the reference's own error (a tenth of tol)
    assert series.attrs["check_max_dv_chain"] == pytest.approx(error, abs=accuracy.REFERENCE_SHARE * TOL)
    assert compare(series, exact).max_dv_chain_to_horizon == pytest.approx(error, rel=1e-12)
    assert series.attrs["check_passed"]


@pytest.mark.usefixtures("lammps_module")
def test_every_run_says_and_stores_its_check_and_no_check_turns_it_off(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "chain-1d", "--dt", "0.02", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    line = next(x for x in text.splitlines() if "checked against the reference" in x)
    series = Series.from_h5(out / "series.h5")
    exact = truth(series.scene, RunSettings())
    c = compare(series, exact)
    # a 1D chain is not chaotic: its horizon lies beyond the run, and the bound covers the whole run
    assert math.isinf(series.attrs["horizon_tau"]) and "to its end" in line
    assert series.attrs["check_max_dv_chain"] == pytest.approx(c.max_dv_chain, abs=accuracy.REFERENCE_SHARE * TOL)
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
def test_a_run_above_its_tolerance_warns_with_a_dt_that_meets_it(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "paper-homogeneous", "--dt", "0.1", "--tau-end", "200", "--out", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "ABOVE --tol 0.001" in captured.out
    warning = next(line for line in captured.err.splitlines() if "warning: the run is off by" in line)
    series = Series.from_h5(out / "series.h5")
    assert not series.attrs["check_passed"] and series.attrs["check_max_dv_chain"] > TOL
    # the advice can be acted upon: the dt it names meets the tolerance (against DOP853, up to the horizon)
    advised = float(warning.split("--dt ")[1].split()[0])
    run = run_lammps(series.prepared, None, RunSettings(dt_tau=advised, tau_end=200.0), progress=False)
    assert error_to(run, truth(series.prepared, RunSettings(tau_end=200.0)), series.attrs["horizon_tau"]) <= TOL


def test_big_scenes_on_many_ranks_skip_the_check_and_say_why():
    p = prepare(channel([("heavy", 400, True)], chains=12))   # 4,800 chain beads and 4,400 coupling beads
    settings = RunSettings()
    cost = accuracy.estimate(p, accuracy.frame_grid(settings), settings.dt_tau, measure_first=False, n_ranks=16)
    assert not cost.affordable(cost.beside_s)
    plan = accuracy.plan_run(p, settings, dt_given=True, n_ranks=16)
    assert not plan.checked and "force_check=True runs it" in plan.skipped
    one = accuracy.estimate(p, accuracy.frame_grid(settings), settings.dt_tau, measure_first=False, n_ranks=1)
    assert one.affordable(one.beside_s)   # on one rank it is checked
    with pytest.raises(SettingsError):
        accuracy.plan_run(p, settings, dt_given=True, check=False, force_check=True)


@pytest.mark.parametrize("method", ["rk4", "verlet"])
def test_the_reference_fixed_step_methods_choose_their_dt_too(method, tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text(aluminium_light().to_toml(), encoding="utf-8")
    out = tmp_path / method
    assert main(["reference", str(path), "--method", method, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "chosen for --tol 0.001 up to the horizon" in text and "horizon tau" in text
    series = Series.from_h5(out / "series.h5")
    assert error_to(series, truth(series.scene, RunSettings()), series.attrs["horizon_tau"]) <= TOL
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
def test_the_measured_dt_is_near_the_largest_that_meets_the_tolerance(scene, tau_end):
    p = prepare(scene)
    grid = accuracy.frame_grid(RunSettings(tau_end=tau_end))
    reference = accuracy.reference_solution(p, grid, TOL)
    choice = accuracy.choose_dt(p, grid, reference, TOL)
    chosen = accuracy.on_frames(grid, choice.dt_tau)
    exact = truth(p, grid)
    assert compare(run_lammps(p, None, chosen, progress=False), exact).max_dv_chain <= TOL
    # the first dt on the frame grid 1.3x above the choice misses the tolerance (issue 13's bound on the cost)
    every = grid.frame_every_tau
    above = accuracy.on_frames(grid, every / math.floor(every / (1.3 * chosen.dt_tau)))
    assert above.dt_tau >= 1.3 * chosen.dt_tau
    assert compare(run_lammps(p, None, above, progress=False), exact).max_dv_chain > TOL


@pytest.mark.usefixtures("lammps_module")
def test_a_run_at_the_models_dt_that_misses_is_run_again_at_the_measured_dt():
    """A run the check finds above tol at the error model's dt is made again at the dt the trials measure, and
    that one meets tol against DOP853. The model's dt is rarely so far off on the scenes it bounds (validation/
    default_dt.md), so it is set here four times the model's, as if the model had said so; the rest is the run
    granlmp run makes."""
    from dataclasses import replace

    p = prepare(preset("paper-homogeneous"))
    settings = RunSettings(tau_end=200.0)
    model = accuracy.plan_run(p, settings, dt_given=False)
    assert model.policy == "model"
    coarse = accuracy.on_frames(model.grid, 4 * model.settings.dt_tau)
    plan = replace(model, settings=coarse, side=None)
    told = []
    series, final = accuracy.run_checked(plan, None, progress=False, log=told.append)
    assert told and "running it again" in told[0] and final.policy == "measured"
    assert series.attrs["dt_tau"] < coarse.dt_tau and series.attrs["check_passed"]
    exact = truth(p, settings)
    assert error_to(series, exact, series.attrs["horizon_tau"]) <= TOL
    assert error_to(run_lammps(p, None, coarse, progress=False), exact, series.attrs["horizon_tau"]) > TOL


def test_trials_that_start_far_below_the_tolerance_grow_dt_into_the_accept_band():
    """choose_dt accepts an error in [tol / 1.5, tol], not any error below tol: started at a dt whose error is
    a hundredth of tol, its trials grow dt until the error is at least tol / 1.5 (or the frame grid stops it)."""
    p = prepare(preset("paper-homogeneous"))
    grid = accuracy.frame_grid(RunSettings(tau_end=100.0))
    reference = accuracy.reference_solution(p, grid, TOL)
    choice = accuracy.choose_dt(p, grid, reference, TOL, first_dt=0.001)
    assert choice.probes[0][1] < TOL / 50 and len(choice.probes) > 1
    assert TOL / accuracy.ACCEPT_BAND <= choice.error <= TOL or math.isfinite(choice.wanted_dt_tau)


def test_the_reference_estimate_is_its_true_error():
    """Richardson's estimate against twice the dt, in RK4's asymptotic range (here 0.05 tau, about 150 steps of
    the shortest contact), is the reference's true error (DOP853) within a factor 2: with order 4 in place of
    RK4's measured 2.5 on Hertz contacts it would fall 3.2 times short."""
    p = prepare(preset("paper-homogeneous"))
    settings = RunSettings(tau_end=100.0)
    exact = observed_from_series(truth(p, settings))
    every, end = 0.5, 100.0
    fine = accuracy.reference.observed_solution(p, "rk4", RunSettings(dt_tau=every / 10, tau_end=end,
                                                                      frame_every_tau=every))
    coarse = accuracy.reference.observed_solution(p, "rk4", RunSettings(dt_tau=every / 5, tau_end=end,
                                                                        frame_every_tau=every))
    estimate = accuracy.reference.chain_error(p, fine, coarse) / (2 ** accuracy.RK4_ORDER - 1)
    true = accuracy.reference.chain_error(p, fine, exact)
    assert 0.5 <= true / estimate <= 2.0, (true, estimate)
    # and reference_solution's own, at the largest dt it allows for a result, bounds the truth within its share
    ref = accuracy.reference_solution(p, accuracy.frame_grid(settings), TOL, share=accuracy.RK4_RESULT_SHARE,
                                      largest=True)
    assert ref.error_estimate <= accuracy.RK4_RESULT_SHARE * TOL
    assert accuracy.reference.chain_error(p, ref.observed, exact) <= TOL
    # it is the estimate just validated: the same two runs (its dt and twice it), over 2^2.5 - 1
    twice = accuracy.reference.observed_solution(p, "rk4", RunSettings(dt_tau=2 * ref.dt_tau, tau_end=end,
                                                                       frame_every_tau=every))
    assert ref.error_estimate == pytest.approx(accuracy.reference.chain_error(p, ref.observed, twice)
                                               / (2 ** 2.5 - 1), rel=1e-9)


def test_the_horizon_is_the_dynamics_not_the_integrators():
    """Two DOP853 solutions from the members' perturbed starts (an adaptive order-8 method, against Verlet)
    part by tol where the members do, to a few tens of tau; a 1D chain, whose struck pulse runs off as a
    solitary wave, never reaches its horizon."""
    from granlmp.studies.accuracy.horizon import perturbed_start
    from granlmp.engines.reference.integrators import solve

    p = prepare(preset("paper-homogeneous"))
    grid = accuracy.frame_grid(RunSettings(tau_end=450.0))
    members = accuracy.Members(p, grid, TOL, 0.5 / 50, 50, StopFlag())
    horizon = members.find_horizon()
    assert 250 < horizon.tau < 450 and 20 < horizon.efold_tau < 150
    size = TOL / accuracy.HORIZON_GAIN
    settings = RunSettings(dt_tau=0.5, tau_end=450.0, frame_every_tau=0.5)
    # rtol 1e-9: the two solutions' own errors are far below their difference, which is what parts them
    taus, a = solve(p, settings, "dop853", y0=perturbed_start(p, size, 1), rtol=1e-9)
    _, b = solve(p, settings, "dop853", y0=perturbed_start(p, size, 2), rtol=1e-9)
    n = p.n_beads
    chain = ~p.is_coupling
    apart = np.linalg.norm((a[:, 2 * n:] - b[:, 2 * n:]).reshape(len(a), n, 2)[:, chain], axis=-1).max(axis=1)
    crossed = taus[np.argmax(apart / p.scene.v0_bar > TOL)]
    assert abs(crossed - horizon.tau) <= 30, (crossed, horizon.tau)

    one_d = prepare(preset("chain-1d"))
    assert not accuracy.Members(one_d, accuracy.frame_grid(RunSettings(tau_end=1000.0)), TOL, 0.1, 5,
                                StopFlag()).find_horizon().reached


def test_the_members_start_a_thousandth_of_tol_apart():
    """The horizon's definition: every bead's velocity perturbed, the largest perturbation tol / HORIZON_GAIN V0
    (HORIZON_GAIN = 1e3), positions untouched; two members differ."""
    from granlmp.engines.reference.equations import initial_state
    from granlmp.studies.accuracy.horizon import perturbed_start

    p = prepare(preset("paper-homogeneous"))
    start, n = initial_state(p), p.n_beads
    size = TOL / accuracy.HORIZON_GAIN
    assert accuracy.HORIZON_GAIN == 1e3
    for seed in (1, 2):
        dv = (perturbed_start(p, size, seed) - start)[2 * n:].reshape(n, 2) / p.scene.v0_bar
        assert np.hypot(dv[:, 0], dv[:, 1]).max() == pytest.approx(size, rel=1e-12)
        assert (np.hypot(dv[:, 0], dv[:, 1]) > 0).all() and not (perturbed_start(p, size, seed) - start)[:2 * n].any()
    assert not np.array_equal(perturbed_start(p, size, 1), perturbed_start(p, size, 2))


@pytest.mark.usefixtures("lammps_module")
def test_a_long_default_run_keeps_a_short_runs_dt_and_is_checked_past_its_horizon(tmp_path, capsys):
    out = tmp_path / "long"
    assert main(["run", "paper-homogeneous", "--tau-end", "1000", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    series = Series.from_h5(out / "series.h5")
    short = accuracy.plan_run(prepare(preset("paper-homogeneous")), RunSettings(tau_end=400.0), dt_given=False)
    assert series.attrs["dt_tau"] >= 0.8 * short.settings.dt_tau     # not the 0.000256 the old bound needed
    assert series.attrs["horizon_tau"] < 1000 and series.attrs["check_ensemble_passed"]
    assert "past the horizon, reported, not judged" in text and "against 4 reference solutions" in text
    assert "within their spread" in text
    # summary and compare say where the horizon is
    assert main(["summary", str(out)]) == 0 and "predictability horizon" in capsys.readouterr().out
    assert main(["compare", str(out / "series.h5"), str(out / "series.h5")]) == 0
    assert "predictability horizon" in capsys.readouterr().out


@pytest.mark.usefixtures("lammps_module")
def test_the_statistics_past_the_horizon_see_other_physics():
    """An ensemble of the paper's channel: LAMMPS's run of the same scene lies within its spread; a run whose
    coupling beads are brass (8500 kg/m^3, 100 GPa, against steel's 7930 kg/m^3 and 193 GPa) does not."""
    p = prepare(preset("paper-homogeneous"))
    settings = RunSettings(dt_tau=0.01, tau_end=1200.0)
    grid = accuracy.frame_grid(settings)
    members = accuracy.Members(p, grid, TOL, settings.dt_tau, settings.frame_stride, StopFlag())
    horizon = members.find_horizon()
    ensemble = members.run_to_end()
    width = accuracy.check.window_tau(p)
    ours = against_ensemble(observed_from_series(run_lammps(p, None, settings, progress=False)), ensemble,
                            horizon.tau, width, 2 * TOL, 0.5)
    assert ours.passed, ours.worst
    data = preset("paper-homogeneous").to_dict()
    data["materials"]["brass"] = {"youngs_modulus_pa": 100e9, "poisson_ratio": 0.34, "density_kg_m3": 8500.0}
    data["kinds"]["coupling"]["material"] = "brass"
    other = run_lammps(Scene.from_dict(data), None, settings, progress=False)
    assert not against_ensemble(observed_from_series(other), ensemble, horizon.tau, width, 2 * TOL, 0.5).passed


@pytest.mark.usefixtures("lammps_module")
def test_a_given_unstable_dt_is_stopped_by_the_guard_not_blocked_by_the_check(tmp_path, capsys):
    out = tmp_path / "unstable"
    assert main(["run", "paper-homogeneous", "--tau-end", "2000", "--dt", "5", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "LAMMPS run stopped at tau" in err and "the integration is unstable" in err and "try --dt" in err
    assert "reference" not in err and not out.exists()


def test_no_check_without_dt_gets_a_dt_that_runs_on_a_long_run():
    """The error model bounds a run up to its horizon (tau 382 for the paper's channels, from its calibration),
    so a run to tau 2000 or 4000 gets the dt of a run to tau 400, not the 6e-7 tau a bound to its end asked."""
    p = prepare(preset("paper-homogeneous"))
    short = accuracy.plan_run(p, RunSettings(tau_end=400.0), dt_given=False, check=False)
    for tau_end in (2000.0, 4000.0):
        long = accuracy.plan_run(p, RunSettings(tau_end=tau_end), dt_given=False, check=False)
        assert long.settings.dt_tau == short.settings.dt_tau > 0.005 and "asked not to" in long.skipped
