"""engine = "fastest": the rules it states, each held to a number computed here (granlmp.studies.fastest).

- the samples are the points at the quantiles 0, 1/4, 1/2, 3/4, 1 of hardness, the sample at quantile q
  being the point of rank nearest to q (n - 1) among n points sorted by hardness;
- each sample is measured to tol / MARGIN, MARGIN = 1.5 in error (the module docstring): under an error law
  err = C (dt / t_c)^order, the largest dt meeting it is t_c (tol / (1.5 C))^(1 / order);
- a candidate's cost is steps x contacts x its cost per contact and step (accuracy.COST_S), the contacts
  being every pair and every bead-wall contact of the network, counted here from the geometry.

The measurement itself (RK4 references, trial runs) is replaced by an error law here, so that these run in
milliseconds; tests/test_sweep_fastest.py runs it for real.
"""

from __future__ import annotations

import types

import pytest

import granlmp
from granlmp.model import RunSettings
from granlmp.studies import accuracy, fastest

TOL = 1e-3
MARGIN = 1.5                                  # the module docstring's "1.5 in error"
ERROR_LAW = {"rk4": (2e4, 4), "verlet": (30.0, 2)}   # err = C (dt / t_c)^order, made up for the stub


def _ranks(hardnesses, picks):
    order = sorted(range(len(hardnesses)), key=lambda k: hardnesses[k])
    return sorted(order.index(k) for k in picks)


@pytest.mark.parametrize("n, step, certain, tie", [
    (6, 5, {0, 1, 4, 5}, {2, 3}),     # q (n - 1) = 0, 1.25, 2.5, 3.75, 5: nearest ranks 0, 1, 2 or 3, 4, 5
    (10, 7, {0, 2, 7, 9}, {4, 5}),    # q (n - 1) = 0, 2.25, 4.5, 6.75, 9: nearest ranks 0, 2, 4 or 5, 7, 9
])
def test_the_quantile_samples_are_the_nearest_ranks(n, step, certain, tie):
    """n distinct hardnesses, shuffled: five samples, at the ranks nearest to q (n - 1); the median of an
    even n is halfway between two ranks, and either may be the sample."""
    hardnesses = [float((step * k) % n) + 0.5 for k in range(n)]   # 0.5 .. n - 0.5, shuffled (step coprime to n)
    assert sorted(hardnesses) == [k + 0.5 for k in range(n)] and hardnesses != sorted(hardnesses)
    picks = fastest.pick_samples(hardnesses)
    ranks = set(_ranks(hardnesses, picks))
    assert len(picks) == 5 and certain <= ranks and len(ranks & tie) == 1, (picks, sorted(ranks))


def _stub_measurement(monkeypatch, seen, dt_of=None):
    """Replace the RK4 reference and the trial runs by the error law: choose_dt returns the largest dt whose
    error C (dt / t_c)^order is at most the tolerance it is given (or ``dt_of(method)`` if given)."""
    def reference_solution(p, settings, tol, *args, **kwargs):
        seen.append(("reference", tol))
        return object()

    def choose_dt(p, settings, reference, tol, *args, method="verlet", **kwargs):
        seen.append((method, tol))
        if dt_of is not None:
            return types.SimpleNamespace(dt_tau=dt_of(method))
        c, order = ERROR_LAW[method]
        return types.SimpleNamespace(dt_tau=fastest.contact_time(p) * (tol / c) ** (1.0 / order))
    monkeypatch.setattr(accuracy, "reference_solution", reference_solution)
    monkeypatch.setattr(accuracy, "choose_dt", choose_dt)


def test_each_sample_meets_the_tolerance_over_the_margin(monkeypatch):
    """The samples' dt / t_c is the one whose error by the law is tol / 1.5, not tol: the other points,
    whose errors spread around their sample's, then meet tol. The reference is at least as accurate."""
    seen = []
    _stub_measurement(monkeypatch, seen)
    p = granlmp.prepare(granlmp.chain_1d(5))
    choice = fastest.choose_fastest([(p, RunSettings(tau_end=20.0, frame_every_tau=0.5))], TOL)
    assert [t for what, t in seen if what == "reference"] and all(
        t <= TOL / MARGIN * (1 + 1e-12) for what, t in seen if what == "reference"), seen
    for candidate in choice.candidates:
        method = {"rk4": "rk4", "verlet": "verlet", "lammps": "verlet"}[candidate.engine]
        c, order = ERROR_LAW[method]
        ((_, ratio),) = candidate.ratios
        assert ratio == pytest.approx((TOL / (MARGIN * c)) ** (1.0 / order), rel=1e-9), candidate
        assert c * ratio**order == pytest.approx(TOL / MARGIN, rel=1e-9)   # the sample's own error


def test_the_cost_counts_every_pair_and_every_wall_contact(monkeypatch):
    """One chain of five heavy beads in a channel with bottom, top and right walls: 4 pairs, and 5 + 5 + 1
    bead-wall contacts (every bead touches both channel walls, the last the right wall): 15 contacts. At
    dt = 0.5 / 64 tau (on the frame grid of 0.5) to tau 10, 1280 steps: the cost is 1280 x 15 x COST_S."""
    every, tau_end = 0.5, 10.0
    dt = every / 64
    _stub_measurement(monkeypatch, [], dt_of=lambda method: dt)
    p = granlmp.prepare(granlmp.channel([("heavy", 5)], chains=1, walls=("bottom", "top", "right")))
    settings = RunSettings(tau_end=tau_end, frame_every_tau=every)
    choice = fastest.choose_fastest([(p, settings)], TOL)
    contacts = 4 + (5 + 5 + 1)
    steps = tau_end / dt
    for candidate in choice.candidates:
        assert choice.dt_tau(p, settings, candidate.engine) == dt
        expected = steps * contacts * accuracy.COST_S[candidate.engine]
        assert candidate.cost_s == pytest.approx(expected, rel=1e-12), (candidate, expected)
