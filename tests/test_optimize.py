"""granlmp optimize: a study's trials are sweep points, told back to optuna, resumable.

The physics check: a 1D chain's peak wall force grows as V0^(6/5) (the Hertz solitary wave: force ~ delta^(3/2),
overlap ~ V0^(4/5); Nesterenko, Dynamics of Heterogeneous Materials), so the trials' (V0, force) pairs the study
records must lie on that law: a trial told another trial's result would not.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from granlmp.errors import SweepError
from granlmp.studies import optimize as opt
from granlmp.studies import sweep as sw

optuna = pytest.importorskip("optuna")

BASE = {"name": "chain", "base": "chain-1d", "engine": "rk4", "metric": "peak_force_n", "batch": 3, "seed": 0,
        "keep_series": False, "run": {"tau_end": 200.0, "dt_tau": 0.05, "frame_every_tau": 0.5},
        "space": {"v0_bar": {"low": 1e-5, "high": 1e-3, "log": True}},
        "derived": {}}
LAYOUT = {"layout.segments.0.count": 8}


def _study(**changes):
    data = json.loads(json.dumps(BASE))
    data.update(changes)
    return opt.study_from_dict(data)


def _trials(out) -> list:
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / opt.JOURNAL_FILE)))
    return optuna.load_study(study_name="chain", storage=storage).get_trials()


def test_trials_follow_the_solitary_wave_law_and_the_best_is_the_smallest_impact(tmp_path):
    study = _study(trials=9, space={"v0_bar": {"low": 1e-5, "high": 1e-3, "log": True},
                                    "layout.segments.0.count": [8]})
    report = opt.run_optimize(study, tmp_path / "o", jobs=2, progress=False, log=lambda m: None)
    assert report.trials == 9 and report.ran == 9
    trials = [t for t in _trials(tmp_path / "o") if t.value is not None]
    v0 = np.array([t.params["excitation.v0_bar"] for t in trials])
    force = np.array([t.value for t in trials])
    assert (force > 0).all()
    slope = np.polyfit(np.log(v0), np.log(force), 1)[0]
    assert slope == pytest.approx(6 / 5, rel=0.03)
    # minimize: the smallest impact, and optimize.json says so
    best = json.loads((tmp_path / "o" / opt.BEST_FILE).read_text())
    assert best["value"] == min(force) and best["parameters"]["excitation.v0_bar"] == min(v0)
    assert (tmp_path / "o" / "plots" / "optimize-history.png").stat().st_size > 10_000
    # every trial is a row of the sweep summary, its metric the one optuna holds
    _, rows = sw.summary_rows(tmp_path / "o")
    by_hash = {r["hash"]: r for r in rows}
    for t in trials:
        assert by_hash[t.user_attrs["hash"]]["peak_force_n"] == t.value
    # in trial order, and the three batches ran on one pool of two workers (not a pool started per batch)
    assert [r["hash"] for r in rows] == [t.user_attrs["hash"] for t in trials]
    pids = {json.loads((tmp_path / "o" / sw.POINTS_DIR / t.user_attrs["hash"] / sw.RESULT_FILE).read_text())["pid"]
            for t in trials}
    assert len(pids) <= 2


def test_a_second_run_goes_on_and_a_stopped_trial_is_finished(tmp_path):
    out = tmp_path / "o"
    study = _study(trials=4, space={"v0_bar": {"low": 1e-5, "high": 1e-3, "log": True}})
    opt.run_optimize(study, out, jobs=2, progress=False, log=lambda m: None)
    first = {p.name: (p / sw.RESULT_FILE).stat().st_ino for p in (out / sw.POINTS_DIR).iterdir()}
    # a run stopped after asking for a trial and before telling it: RUNNING in the journal
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / opt.JOURNAL_FILE)))
    ost = optuna.load_study(study_name="chain", storage=storage)
    trial = ost.ask()
    params = {"excitation.v0_bar": trial.suggest_float("excitation.v0_bar", 1e-5, 1e-3, log=True)}
    (point,) = opt.points_of(study, [params]).points
    trial.set_user_attr("hash", point.hash)
    trial.set_user_attr("parameters", params)
    report = opt.run_optimize(study, out, jobs=2, trials=7, progress=False, log=lambda m: None)
    trials = _trials(out)
    assert report.trials == 7 and len(trials) == 7
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert trials[4].user_attrs["hash"] == point.hash and trials[4].value is not None
    again = {p.name: (p / sw.RESULT_FILE).stat().st_ino for p in (out / sw.POINTS_DIR).iterdir()}
    assert all(again[h] == ino for h, ino in first.items())   # finished points are not run again
    assert len(again) == 7


def test_derived_parameters_and_the_command_line(tmp_path):
    study_file = tmp_path / "study.toml"
    study_file.write_text("""
base = "paper-heterogeneous"
engine = "rk4"
trials = 3
batch = 3
keep_series = false
[run]
tau_end = 5
dt_tau = 0.05
[space]
"layout.segments.0.count" = {low = 3, high = 9}
[derived]
"layout.segments.2.count" = "12 - {layout.segments.0.count}"
""", encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "granlmp.cli", "optimize", str(study_file), "--out",
                           str(tmp_path / "o"), "--jobs", "2", "--quiet"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "best: peak_force_n" in done.stdout
    for p in (tmp_path / "o" / sw.POINTS_DIR).iterdir():
        segments = json.loads((p / sw.POINT_FILE).read_text())["state_point"]["scene"]["layout"]["segments"]
        assert segments[0]["count"] + segments[2]["count"] == 12   # the light segment moves, the chain stays 23


def test_expressions_hold_arithmetic_only():
    assert opt.evaluate("12 - {a.b} * 2", {"a.b": 3}) == 6
    assert math.isclose(opt.evaluate("-(1 + {x}) / 4", {"x": 1.0}), -0.5)
    for bad in ("__import__('os')", "{x}.real", "[1]", "2 ** 10", "'7' * 3", "True + 1"):
        with pytest.raises(SweepError, match="may hold numbers|not an expression"):
            opt.evaluate(bad, {"x": 1})


@pytest.mark.parametrize("changes, message", [
    ({"engine": "fastest"}, "give an engine by name"),
    ({"bogus": 1}, "not a valid key of a study file"),
    ({"metric": "speed"}, "metric 'speed' is not valid"),
    ({"direction": "down"}, "direction must be one of"),
    ({"space": {}}, r"\[space\] must name at least one parameter"),
    ({"space": {"v0_bar": {"low": 2e-3, "high": 1e-3}}}, "low < high"),
    ({"space": {"v0_bar": {"low": 1e-4, "high": 1e-3, "step": 1}}}, "step applies to integer ranges"),
    ({"derived": {"layout.segments.0.count": "{nowhere} + 1"}}, "not a parameter of the space"),
    ({"space": {"layout.segments.7.count": {"low": 1, "high": 3}}}, "is a list of 1"),
    ({"trials": 0}, "trials must be a whole number >= 1"),
])
def test_bad_study_files_say_what_is_valid(changes, message):
    with pytest.raises(SweepError, match=message):
        _study(**changes)


def test_the_worked_example_study_file_loads():
    from pathlib import Path

    study = opt.load_study(Path(__file__).parents[1] / "validation" / "optimize_light_segment.toml")
    assert study.trials == 36 and {d.path for d in study.space} == {"layout.segments.0.count",
                                                                     "kinds.light.radius_over_r1"}
    assert study.parameters({"layout.segments.0.count": 11, "kinds.light.radius_over_r1": 0.3})[
        "layout.segments.2.count"] == 1
