"""What a run says about itself where the old words misled: a pulse that has not arrived, a timestep the frame
interval caps, progress bars in logs, and scene names with a dot."""

from __future__ import annotations

import json
import math
import time

import pytest

import granlmp
from granlmp import RunSettings, Series
from granlmp.cli import main
from granlmp.errors import SceneError


@pytest.mark.usefixtures("lammps_module")
def test_a_check_before_the_pulse_arrives_compares_no_peak(tmp_path, capsys):
    """A chain precompressed by 50 N, run to tau 10: the wall carries F0 from t = 0, and the pulse is still far
    from it (the static force's rounding is no peak, and its "arrival" no time)."""
    scene = granlmp.preset("chain-1d").with_changes(precompression=granlmp.Precompression(50.0), name="loaded")
    path = tmp_path / "loaded.toml"
    path.write_text(scene.to_toml(), encoding="utf-8")
    out = tmp_path / "run"
    assert main(["run", str(path), "--tau-end", "10", "--dt", "0.02", "--out", str(out), "--quiet"]) == 0
    check = next(line for line in capsys.readouterr().out.splitlines() if "checked against the reference" in line)
    assert "peak force" not in check and "arrival" not in check
    series = Series.from_h5(out / "series.h5")
    assert math.isnan(series.attrs["check_peak_force_rel_error"]) and math.isnan(series.attrs["check_arrival_shift_tau"])
    # the static load is there all along, so "no pulse" is not "no force"
    assert series.transmitted_force[0] == pytest.approx(50.0, rel=1e-6)
    assert main(["summary", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["pulse_arrived"] is False and summary["attenuation_kinetic"] is None
    assert main(["summary", str(out)]) == 0
    text = capsys.readouterr().out
    assert "energy attenuation at the excited chain's end  does not apply: the pulse has not reached" in text
    assert "100.0%" not in text


def test_a_dt_the_frame_interval_caps_is_said(tmp_path, capsys):
    """chain-1d to tau 400 with frames every 0.5 tau: velocity Verlet's trials want a dt between 0.5 / 6 and
    0.5 / 5, which no whole number of steps a frame gives; the choice says so and which frames would allow it."""
    assert main(["reference", "chain-1d", "--method", "verlet", "--out", str(tmp_path / "v")]) == 0
    text = capsys.readouterr().out
    assert "the frame interval 0.5 tau allows no dt between 0.08333 and the" in text
    wanted = float(text.split("and the ")[1].split()[0])
    better = float(text.split("frames every ")[1].split()[0])
    assert 0.08333 < wanted < 0.1 and better == pytest.approx(round(0.5 / wanted) * wanted, rel=1e-2)


def test_progress_bars_stay_out_of_logs(capsys):
    """A bar redrawn with carriage returns would fill a log with its every state: where stderr is not a
    terminal (here, pytest's capture), the run's progress bar draws nothing."""
    from granlmp.engines.lammps.session import stepping

    with stepping(100, progress=True) as bar:
        time.sleep(2.2)   # past the bar's two-second delay
        for _ in range(100):
            bar.update(1)
    assert "\r" not in capsys.readouterr().err


def test_a_scene_name_may_hold_a_dot_but_not_begin_with_one():
    scene = granlmp.chain_1d(20).with_changes(name="chain100-0.0001")
    assert granlmp.model.Scene.from_dict(scene.to_dict()).name == "chain100-0.0001"
    with pytest.raises(SceneError, match=r"'\.' \(not first\)"):
        granlmp.chain_1d(20).with_changes(name=".hidden")
    with pytest.raises(SceneError, match="may hold only"):   # kinds and materials become LAMMPS ids: no dots
        granlmp.model.BeadKind("light.1", 0.01, "steel")


def test_a_run_settings_frame_past_the_horizon_is_still_a_run(tmp_path):
    """Frames further apart than the horizon: the horizon is seen at the first frame past it."""
    p = granlmp.prepare(granlmp.preset("paper-homogeneous"))
    plan = granlmp.studies.accuracy.plan_run(p, RunSettings(tau_end=900.0, frame_every_tau=450.0), dt_given=False)
    assert plan.settings.frame_every_tau == 450.0 and plan.settings.dt_tau > 0.001
