"""Timestep from a tolerance by the heavy-bead error model: contact times, the choice of dt, `--tol`'s refusals
(the measured choice of `granlmp run` is tests/test_accuracy.py's)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlmp import RunSettings, preset, run_lammps
from granlmp.cli import main
from granlmp.analysis import compare
from granlmp.errors import SettingsError
from granlmp.engines.reference.engine import series_from_frames
from granlmp.engines.reference.integrators import solve
from granlmp.model import BeadKind, paper_heterogeneous, paper_homogeneous
from granlmp.physics import HERTZ
from granlmp.physics.timestep import (HORIZON_T_REF, ROUNDING_FLOOR, SAFETY_FACTOR, VERLET_ERROR_CONSTANT,
                                      check_reachable, contact_times, dt_for_tolerance, error_constant,
                                      heavy_contact_time_tau, model_horizon_tau, on_frame_grid, predicted_error,
                                      reference_contact_time_tau, rounding_floor, scene_class, settings_for_tolerance)

from anchors import CONTACT_TIME_FACTOR


def test_contact_time_is_johnsons_formula_and_scales_as_v_to_minus_one_fifth():
    # Johnson's formula with the exact factor 2 (2/5) B(2/5, 1/2) (15/16)^(2/5) = 2.86827 (tests/anchors.py, from
    # scipy's beta; Johnson prints it rounded, 2.868, which is 9.3e-5 below): the same number, to rounding
    t = HERTZ.contact_time_s(1.0, 0.01, 1e11, 0.1)
    assert t == pytest.approx(CONTACT_TIME_FACTOR * (1.0 / (0.01 * 1e22 * 0.1)) ** 0.2, rel=1e-13)
    assert HERTZ.contact_time_s(1.0, 0.01, 1e11, 3.2) == pytest.approx(t * 32.0 ** -0.2)


def test_contact_time_matches_a_solved_two_bead_collision():
    # relative coordinate of two equal beads: mu x'' = -k x^1.5 from x' = v; contact lasts until x = 0 again
    scene = preset("chain-1d")
    c = next(c for c in contact_times(scene) if c.label == "heavy-heavy" and c.speed_m_s == scene.v0_m_s)
    k = 4.0 / 3.0 * c.e_eff_pa * math.sqrt(c.r_eff_m)
    from scipy.integrate import solve_ivp

    def separated(t, y):
        return y[0] if t > 0 else 1.0
    separated.terminal, separated.direction = True, -1
    tc_s = c.time_tau / math.sqrt(scene.zeta)
    hit = solve_ivp(lambda t, y: [y[1], -k / c.m_eff_kg * max(y[0], 0.0) ** 1.5], (0, 2 * tc_s),
                    [0.0, c.speed_m_s], events=separated, rtol=1e-10, atol=1e-16, max_step=tc_s / 2000)
    duration_tau = hit.t_events[0][0] * math.sqrt(scene.zeta)
    # c.time_tau uses the exact factor (2.86827); the solve (rtol 1e-10, 4000 steps a contact at least) agrees to
    # 9.4e-12 (measured), so rel 1e-9 leaves a factor 100 and rejects Johnson's rounded 2.868 (9.3e-5 off)
    assert duration_tau == pytest.approx(c.time_tau, rel=1e-9)


def test_the_shortest_contact_is_the_light_one():
    hom = contact_times(preset("paper-homogeneous"))
    assert hom[0].label == "coupling-heavy"
    assert contact_times(preset("chain-1d"))[0].label == "heavy-heavy"
    assert scene_class(preset("paper-homogeneous")) == "coupled"
    assert scene_class(preset("paper-heterogeneous")) == "coupled-light"
    assert scene_class(preset("chain-1d")) == "uncoupled"


def quarter_light():
    r1 = 0.0125
    return paper_heterogeneous(kinds=(BeadKind("heavy", r1, "steel"), BeadKind("light", r1 / 4, "steel"),
                                      BeadKind("coupling", (2**0.5 - 1) * r1, "steel")))


def test_tighter_tolerance_faster_impact_lighter_beads_give_smaller_dt():
    hom = preset("paper-homogeneous")
    assert dt_for_tolerance(hom, 1e-5, 400) < dt_for_tolerance(hom, 1e-4, 400) < dt_for_tolerance(hom, 1e-3, 400)
    assert dt_for_tolerance(hom, 1e-3, 50) > dt_for_tolerance(hom, 1e-3, 400)  # the error grows with time
    assert dt_for_tolerance(paper_homogeneous(v0_bar=1e-3), 1e-3, 400) < dt_for_tolerance(hom, 1e-3, 400)
    assert dt_for_tolerance(paper_homogeneous(v0_bar=1e-5), 1e-3, 400) > dt_for_tolerance(hom, 1e-3, 400)
    het = preset("paper-heterogeneous")
    assert dt_for_tolerance(quarter_light(), 1e-3, 400) < dt_for_tolerance(het, 1e-3, 400)


def test_dt_is_the_model_inverted():
    hom = preset("paper-homogeneous")
    for tol, tau_end in ((1e-3, 400.0), (1e-6, 30.0), (1e-2, 2000.0)):
        dt = dt_for_tolerance(hom, tol, tau_end, check_floor=False)
        assert predicted_error(hom, dt, tau_end) == pytest.approx(tol / SAFETY_FACTOR)


def test_the_model_bounds_a_run_up_to_its_classes_horizon():
    """Past the horizon no dt bounds a run pointwise (granlmp/studies/accuracy/horizon.py): the model reads its
    error constant at the calibrated horizon, so every run longer than it gets the dt of a run to it, and a
    1D chain, whose class has no horizon, the dt of its own length."""
    hom, one_d = preset("paper-homogeneous"), preset("chain-1d")
    horizon = model_horizon_tau(hom)
    assert horizon == pytest.approx(HORIZON_T_REF["coupled"] * reference_contact_time_tau(hom))
    assert 300 < horizon < 500 and math.isinf(model_horizon_tau(one_d))
    at = dt_for_tolerance(hom, 1e-3, horizon, check_floor=False)
    for tau_end in (horizon * 1.01, 2000.0, 4000.0):
        assert dt_for_tolerance(hom, 1e-3, tau_end, check_floor=False) == at
    assert dt_for_tolerance(hom, 1e-3, 0.5 * horizon, check_floor=False) > at
    # and the error it predicts at a dt is that of the horizon for any longer run
    assert predicted_error(hom, 0.01, 4000.0) == predicted_error(hom, 0.01, horizon) > predicted_error(hom, 0.01, 0.5 * horizon)
    assert dt_for_tolerance(one_d, 1e-3, 2000.0, check_floor=False) <= dt_for_tolerance(one_d, 1e-3, 400.0,
                                                                                       check_floor=False)


def test_safety_factor_leaves_room_for_the_2x_window():
    # dt^2: a factor 2 in dt is 4 in error, so the margin must stay well below 4 to keep the choice within 2x
    assert 1.0 < SAFETY_FACTOR < 2.0


def test_error_constant_is_monotone_and_extrapolates_upwards():
    for kind, table in VERLET_ERROR_CONSTANT.items():
        ts = np.geomspace(0.1, 3 * table[-1][0], 200)
        cs = [error_constant(kind, t) for t in ts]
        assert np.all(np.diff(cs) >= 0) and all(c > 0 for c in cs)
    # a light segment only adds error
    for t in np.geomspace(0.1, 100, 50):
        assert error_constant("coupled-light", t) >= error_constant("coupled", t)


def test_rounding_floor_grows_with_the_run_and_with_smaller_v0():
    for table in ROUNDING_FLOOR.values():
        assert all(b[1] >= a[1] for a, b in zip(table, table[1:]))
    hom = preset("paper-homogeneous")
    floors = [rounding_floor(hom, t) for t in (100, 200, 300, 400, 800, 1600)]
    # validation/work_precision/tolerance.md: 5.3e-9 V0 at tau 100 (paper-homogeneous)
    assert np.all(np.diff(floors) > 0) and floors[0] < 1e-7
    # Hertz scaling: the same number of contact times at a smaller V0 has larger overlaps' rounding
    assert rounding_floor(paper_homogeneous(v0_bar=1e-5), 400 * 10**0.2) > rounding_floor(hom, 400)


# Refused where tol < SAFETY_FACTOR (1.5) x the rounding floor (validation/work_precision/tolerance.md) up to the
# run's end or the horizon (tau 382 on the coupled presets): hom and het to tau 400 and beyond, 6.5e-7 there ->
# 9.8e-7 > 5e-7 (refused; 1e-6 is now accepted, the bound ending at the horizon); hom to tau 100, 5.3e-9 -> 7.9e-9
# (accepted); hom to tau 800, 6.5e-7 -> 9.8e-7 < 1e-3 (accepted); chain-1d to tau 400, 3.6e-7 -> 5.4e-7 < 1e-6.
@pytest.mark.parametrize("name, tol, tau_end, refused", [
    ("paper-homogeneous", 5e-7, 400, True),
    ("paper-heterogeneous", 5e-7, 2000, True),
    ("paper-homogeneous", 1e-6, 400, False),
    ("paper-homogeneous", 1e-6, 100, False),
    ("paper-homogeneous", 1e-3, 800, False),
    ("chain-1d", 1e-6, 400, False),            # tolerance.md: 6.75e-7 measured at the chosen dt
])
def test_a_tolerance_below_the_rounding_floor_is_refused(name, tol, tau_end, refused):
    scene = preset(name)
    span = min(tau_end, model_horizon_tau(scene))
    assert (tol < SAFETY_FACTOR * rounding_floor(scene, span)) == refused
    if not refused:
        check_reachable(scene, tol, span)
        assert dt_for_tolerance(scene, tol, tau_end) == dt_for_tolerance(scene, tol, tau_end, check_floor=False)
        return
    with pytest.raises(SettingsError) as info:
        dt_for_tolerance(scene, tol, tau_end)
    message = str(info.value)
    assert "\n" not in message and "rounding" in message and "tau_end" in message
    assert "the reference engine rk4" in message and f"{rounding_floor(scene, span):.2g}" in message
    # the model's dt is still there for whoever checks the refusal
    assert dt_for_tolerance(scene, tol, tau_end, check_floor=False) > 0
    # the remedies it offers are accepted: the tolerance it names, and the run length it names
    need = float(message.split("ask for tol ")[1].split()[0])
    dt_for_tolerance(scene, need * 1.01, tau_end)
    shorter = float(message.split("a tau_end of at most ")[1].split(",")[0])
    assert 0 < shorter < span
    dt_for_tolerance(scene, tol, shorter)


def test_refused_tolerance_is_one_line_exit_2_before_running(capsys, tmp_path):
    out = tmp_path / "run"
    assert main(["run", "paper-homogeneous", "--tol", "5e-7", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rounding" in err
    # in the command's terms: its flags, and the command that reaches such tolerances
    assert "ask for --tol " in err and "a --tau-end of at most" in err and "granlmp reference --method rk4" in err
    assert "tau_end" not in err and not out.exists()


def test_on_frame_grid():
    assert on_frame_grid(0.013, 0.5) == pytest.approx(0.5 / 39)
    assert on_frame_grid(0.01, 0.5) == pytest.approx(0.01)
    assert on_frame_grid(0.7, 0.5) == 0.7
    for dt in (0.0003, 0.0123, 0.26, 0.49):
        g = on_frame_grid(dt, 0.5)
        assert g <= dt and abs(0.5 / g - round(0.5 / g)) < 1e-9


@pytest.mark.parametrize("bad", ["0", "-1e-3", "nan", "1", "2", "inf"])
def test_bad_tol_is_one_line_exit_2(bad, capsys, tmp_path):
    assert main(["run", "chain-1d", f"--tol={bad}", "--out", str(tmp_path / "run"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--tol" in err
    assert not (tmp_path / "run").exists()


def test_tol_and_dt_together_is_an_error(capsys, tmp_path):
    assert main(["run", "chain-1d", "--tol", "1e-3", "--dt", "0.01", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--dt" in err and "--tol" in err


def test_tolerance_checks_in_python():
    with pytest.raises(SettingsError):
        dt_for_tolerance(preset("chain-1d"), 0.0, 10)
    with pytest.raises(SettingsError):
        dt_for_tolerance(preset("chain-1d"), 1e-3, math.nan)


@pytest.mark.usefixtures("lammps_module")
@pytest.mark.parametrize("name, tau_end", [("paper-homogeneous", 20.0), ("chain-1d", 40.0)])
def test_loose_tolerance_is_met_on_a_short_run(name, tau_end, tmp_path):
    # the heavy-bead model (what a run without the check, or a sweep's tol, uses): settings_for_tolerance
    tol = 1e-3
    scene = preset(name)
    settings = settings_for_tolerance(scene, RunSettings(tau_end=tau_end), tol)
    series = run_lammps(scene, tmp_path / "run", settings, progress=False)
    dt = settings.dt_tau
    assert dt == pytest.approx(on_frame_grid(dt_for_tolerance(scene, tol, tau_end), 0.5))
    # the truth: RK4 at t_c / 4000 (0.002-0.004 tau) errs ~1e-10 V0 (validation/stability/chain-1d.csv: 4.8e-10
    # at dt 0.005), negligible against tol 1e-3
    fine = RunSettings(dt_tau=heavy_contact_time_tau(scene) / 4000, tau_end=tau_end, frame_every_tau=0.5)
    fine = RunSettings(dt_tau=on_frame_grid(fine.dt_tau, 0.5), tau_end=tau_end, frame_every_tau=0.5)
    truth = series_from_frames(scene, fine, *solve(scene, fine, "rk4"), "rk4")
    err = compare(series, truth).max_dv_heavy
    # the margin is honoured: the error stays below the tolerance by the safety factor (C is the largest
    # of the calibration curves, so on the calibration presets the model is an upper bound)
    assert err <= tol / SAFETY_FACTOR
    # and the choice is within 2x of the largest dt that meets the tolerance (README, tolerance.md): twice
    # the chosen dt misses it (measured: 1.16e-3 V0 on paper-homogeneous, 1.86e-3 on chain-1d; the
    # paper-homogeneous margin is thin, 1.16x, a known property of this short run, not a fitted bound)
    twice = run_lammps(scene, None, RunSettings(dt_tau=2 * dt, tau_end=tau_end, frame_every_tau=max(0.5, 2 * dt)),
                       progress=False)
    assert compare(twice, truth).max_dv_heavy > tol
