"""engine = "fastest": a sweep's engine and dt chosen for a tolerance, measured on samples of its points.

The 200-point sweep is the issue's 10,000-point benchmark (validation/bench_fastest.py) at a size for the
tests: it checks that every point runs once with the chosen engine and that points that were not
samples meet the tolerance against an independent truth (DOP853 at rtol 1e-12), not the speed.
"""

from __future__ import annotations

import json
import random
import warnings

import pytest

from granlmp import engines
from granlmp.analysis.comparison import compare
from granlmp.errors import SweepError
from granlmp.model import RunSettings, Scene
from granlmp.physics.prepared import prepare
from granlmp.studies import fastest
from granlmp.studies import sweep as sw

TOL = 1e-3
TAU_END = 400.0


def _grid(side_v0: int, side_e: int) -> dict:
    return {"name": "fast", "base": "paper-heterogeneous", "engine": "fastest", "keep_series": False,
            "run": {"tau_end": TAU_END, "tol": TOL, "frame_every_tau": 0.5},
            "grid": [{"v0_bar": [round(1e-4 + 4e-4 * i / (side_v0 - 1), 9) for i in range(side_v0)],
                      "materials.steel.youngs_modulus_pa": [180e9 + 5e9 * i for i in range(side_e)]}]}


@pytest.fixture(scope="module")
def fast_sweep(tmp_path_factory):
    """A 200-point sweep of engine fastest, run on two workers: (sweep, out, the log lines)."""
    lines: list[str] = []
    sweep = sw.sweep_from_dict(_grid(10, 20), log=lines.append)
    out = tmp_path_factory.mktemp("fastest") / "out"
    report = sw.run_sweep(sweep, out, jobs=2, progress=False, log=lines.append)
    assert len(report.done) == 200 and not report.failed
    return sweep, out, lines


def test_every_point_runs_once_with_the_engine_chosen_and_recorded(fast_sweep):
    sweep, out, lines = fast_sweep
    events = [json.loads(line) for line in (out / sw.EVENTS_FILE).read_text().splitlines()]
    done = [e["hash"] for e in events if e["state"] == sw.DONE]
    assert sorted(done) == sorted(p.hash for p in sweep.points)   # each point exactly once
    results = [json.loads((out / sw.POINTS_DIR / p.hash / sw.RESULT_FILE).read_text()) for p in sweep.points]
    # one engine for all, the one the choice names; never LAMMPS, which is Verlet's dt at six times its cost
    (engine,) = {r["engine"] for r in results}
    assert engine in ("reference-rk4", "reference-verlet")
    assert all(r["engine_choice"]["rule"] == "fastest" and r["engine_choice"]["tol"] == TOL
               and f"reference-{r['engine_choice']['engine']}" == engine for r in results)
    assert any(line.startswith("engine fastest for tol 0.001") for line in lines)
    # keep_series = false: a summary and its records, no run files
    assert not list((out / sw.POINTS_DIR).glob("*/series.h5"))
    rows = list((out / sw.SUMMARY_CSV).read_text().splitlines())
    assert len(rows) == 201 and engine in rows[1]
    assert all(set(r["timings"]) >= {"loop_s", "series_s", "write_s", "summary_s"} for r in results)


def test_points_that_were_not_samples_meet_the_tolerance_against_dop853(fast_sweep):
    sweep, _, _ = fast_sweep
    prepared = [prepare(Scene.from_dict(p.state["scene"])) for p in sweep.points]
    samples = set(fastest.pick_samples([fastest.hardness(p, TAU_END) for p in prepared]))
    # the hardest point (largest V0) and two others drawn at random
    picks = {len(sweep.points) - 2} | set(random.Random(1).sample(
        [k for k in range(len(sweep.points)) if k not in samples], 2))
    for k in sorted(picks - samples):
        state = sweep.points[k].state
        settings = RunSettings(**{key: v for key, v in state["run"].items() if key != "tol"})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run = engines.get(state["choice"]["engine"]).run(prepared[k], None, settings, progress=False)
            truth = engines.get("dop853").run(prepared[k], None, settings, progress=False, rtol=1e-12)
        error = compare(run, truth).max_dv_chain
        assert error <= TOL, (k, state["run"]["dt_tau"], error)
        # and not far below it: the choice is not a timestep that any tolerance would pass
        assert error > TOL / 30, (k, state["run"]["dt_tau"], error)


def test_rk4_is_the_fastest_to_tau_400_and_verlet_to_tau_40():
    """To tau 400 the chaotic error growth of the paper scene asks Verlet for a dt 11-18 times smaller than
    RK4's (validation/bench_fastest.md; 11 times at the preset's V0_bar 1e-4), more than RK4's four force
    evaluations a step make up: RK4 at a third of Verlet's cost here by the per-contact costs of
    validation/bench_kernels.md (a quarter over the 10,000 points of bench_fastest.md). Before the error
    grows, to tau 40, Verlet's fewer force evaluations a step win."""
    p = prepare(Scene.from_dict(sw.sweep_from_dict({"base": "paper-heterogeneous"}).points[0].state["scene"]))
    choice = fastest.choose_fastest([(p, RunSettings(tau_end=400.0, frame_every_tau=0.5))], TOL)
    cost = {c.engine: c.cost_s for c in choice.candidates}
    assert choice.engine == "rk4" and cost["rk4"] < 0.7 * cost["verlet"], choice.text()
    short = fastest.choose_fastest([(p, RunSettings(tau_end=40.0, frame_every_tau=0.5))], TOL)
    assert short.engine == "verlet", short.text()


def test_a_point_between_samples_takes_the_smaller_of_their_timesteps():
    rk4 = fastest.Candidate("rk4", ((1.0, 0.02), (2.0, 0.01), (3.0, 0.012)), 0.0)
    choice = fastest.FastestChoice(TOL, "rk4", (rk4,))
    assert choice.dt_over_tc(1.0) == 0.02      # at a sample: its own
    assert choice.dt_over_tc(1.5) == 0.01      # between: the harder, smaller one
    assert choice.dt_over_tc(2.5) == 0.01      # between, the easier one smaller (chaotic spread): it
    assert choice.dt_over_tc(0.5) == 0.02 and choice.dt_over_tc(9.0) == 0.012   # beyond: the nearest


def test_samples_are_the_hardness_quantiles_each_once():
    assert fastest.pick_samples([5.0] * 7) == [0]
    assert fastest.pick_samples([3.0, 1.0, 2.0, 5.0, 4.0]) == [1, 2, 0, 4, 3]
    assert fastest.pick_samples([1.0, 1.0, 2.0, 2.0]) == [0, 2]
    # equal hardness, contact times apart (a light radius varied): the shortest and the longest join
    assert fastest.pick_samples([1.0, 1.0, 1.0, 1.0], [7.0, 5.0, 9.0, 7.0]) == [0, 1, 2]


@pytest.mark.parametrize("data, message", [
    ({"run": {"tau_end": 10, "dt_tau": 0.01}}, "chooses dt_tau for run.tol"),
    ({"run": {"tau_end": 10, "tol": 2.0}}, "tol must be a number in"),
    ({"keep_dump": True, "keep_series": False}, "give one of them"),
    ({"keep_series": "no"}, "keep_series must be true or false"),
])
def test_bad_fastest_sweeps_say_what_to_give(data, message):
    with pytest.raises(SweepError, match=message):
        sw.sweep_from_dict({"base": "chain-1d", "engine": "fastest", **data})


def test_fastest_drops_the_base_files_dt_and_defaults_to_the_default_tolerance(tmp_path):
    """A base scene file whose [run] sets dt_tau: engine fastest chooses its own dt (which that one, far below
    what chain-1d needs at 1e-3, is not), at the default tolerance."""
    from granlmp import RunSettings, preset
    from granlmp.studies.accuracy import DEFAULT_TOL

    (tmp_path / "base.toml").write_text(preset("chain-1d").to_toml(RunSettings(dt_tau=0.001, tau_end=20.0)))
    sweep = sw.sweep_from_dict({"base": "base.toml", "engine": "fastest", "run": {"tau_end": 20}},
                               base_dir=tmp_path)
    state = sweep.points[0].state
    assert state["run"]["tol"] == DEFAULT_TOL and state["choice"]["engine"] in fastest.CANDIDATES
    assert state["run"]["dt_tau"] > 0.01


def test_a_heat_map_of_many_points_is_colours_with_thinned_ticks(fast_sweep, saved_figures):
    """200 cells: no value labels (unreadable, and at 10,000 cells they took 16 s to draw), at most
    TICKS_AT_MOST tick labels an axis, the grid drawn."""
    from figures import assert_drawn

    from granlmp.studies.sweep import plot as sweep_plot

    _, out, _ = fast_sweep
    path = sw.plot_sweep(out, "peak_force_n", "v0_bar", "materials.steel.youngs_modulus_pa")
    fig = saved_figures[path]
    assert_drawn(fig, "heat map")
    ax = fig.axes[0]
    assert ax.images[0].get_array().shape == (20, 10)    # E by V0_bar
    assert not ax.texts
    assert 1 < len(ax.get_xticks()) <= sweep_plot.TICKS_AT_MOST
    assert 1 < len(ax.get_yticks()) <= sweep_plot.TICKS_AT_MOST
