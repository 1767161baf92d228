"""Analysis quantities on hand-made series whose answers are known by construction.

The motions are synthetic (Gaussian pulses placed at chosen times and
heights on the geometry of the paper's homogeneous scene), passed through
series_from_motion like any engine's output, so the energies come from the
same code path as a real run's.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from granlmp import analysis, paper_homogeneous
from granlmp.physics import prepare
from granlmp.engines.motion import series_from_motion

# The channel's chain numbers (granlmp.model.layouts.ChannelLayout): 1 is struck, 2 absorbs.
CHAIN_EXCITED, CHAIN_ABSORBING = 1, 2

TAU = np.arange(0.0, 200.0 + 1e-9, 0.5)
PEAK_TAU = 151.3            # between frames on purpose
PEAK_N = 95.0
WIDTH = 4.0                 # tau


def pulse(center, height=1.0, width=WIDTH):
    return height * np.exp(-((TAU - center) / width) ** 2)


def synthetic(scene, a1, a2, last_ux_m=0.0, vy_near=0.0, vy_beads=None):
    """Bead i of chain 1 (2) carries a vx pulse of height a1[i] (a2[i]) * V0 at tau = 5 + 7 i.

    The struck bead starts at V0 (so E0 = 1/2 m V0^2); the right wall pushes
    back on the last bead with a Gaussian of PEAK_N at PEAK_TAU; the last
    bead is pressed ``last_ux_m`` into the right wall while its pulse passes;
    beads 2-5 of the excited chain get a vy pulse of ``vy_near`` V0, or bead i one of ``vy_beads[i]`` V0.
    """
    n_beads = len(scene.beads)
    v0 = scene.v0_m_s
    z = np.zeros((len(TAU), n_beads))
    vx, vy, ux = z.copy(), z.copy(), z.copy()
    n = scene.layout.chain_length(1)
    for i in range(1, n + 1):
        vx[:, scene.bead_position(CHAIN_EXCITED, i)] = pulse(5.0 + 7.0 * i, a1[i - 1] * v0)
        vx[:, scene.bead_position(CHAIN_ABSORBING, i)] = pulse(5.0 + 7.0 * i, a2[i - 1] * v0)
    first = scene.bead_position(CHAIN_EXCITED, 1)
    vx[:, first] = np.where(TAU < 12.0, v0, vx[:, first])
    vx[0, first] = v0
    last = scene.bead_position(CHAIN_EXCITED, n)
    ux[:, last] = last_ux_m * pulse(5.0 + 7.0 * n)
    for i, height in (vy_beads or {i: vy_near for i in range(2, 6)}).items():
        vy[:, scene.bead_position(CHAIN_EXCITED, i)] = pulse(5.0 + 7.0 * i, height * v0)
    walls = {w: z.copy() for w in scene.walls}
    walls["right"][:, last] = pulse(PEAK_TAU, PEAK_N)
    time_s = TAU / math.sqrt(scene.zeta)
    return series_from_motion(prepare(scene), "synthetic", dt_s=time_s[1], frame_stride=1, time_s=time_s,
                              vx=vx, vy=vy, ux=ux, uy=z.copy(), wall_force=walls)


@pytest.fixture(scope="module")
def scene():
    return paper_homogeneous()


def crossing_peaks(n=20):
    """Chain 1 falls linearly, a1 = 1 - 0.05 (i - 1) (1.0 -> 0.05); chain 2 rises, a2 = 0.05 + 0.03 (i - 1)
    (0.05 -> 0.62); they cross at i = 1 + 0.95 / 0.08 = 12.875."""
    i = np.arange(1, n + 1)
    a1 = 1.0 - 0.05 * (i - 1)
    a2 = 0.05 + 0.03 * (i - 1)
    return a1, a2


def test_peak_force_and_its_time(scene):
    s = synthetic(scene, *crossing_peaks())
    force, when = analysis.peak_transmitted_force(s)
    # a parabola through 3 frames of a width-4 Gaussian at 0.5-tau spacing: measured 4.9e-5 low and 5.6e-4 tau
    # late; the nearest frame (151.5) is 2.5e-3 low (1 - exp(-(0.2/4)^2)) and 0.2 tau late, so these bounds
    # reject an unrefined peak
    assert force == pytest.approx(PEAK_N, rel=1e-3)
    assert when == pytest.approx(PEAK_TAU, abs=5e-3)


def test_equipartition_bead_and_crossing(scene):
    a1, a2 = crossing_peaks()
    s = synthetic(scene, a1, a2)
    # a1 - a2 = 0.95 - 0.08 (i - 1) vanishes at i = 1 + 0.95 / 0.08 = 12.875
    assert analysis.equipartition_crossing(s) == pytest.approx(12.875, abs=1e-6)
    np.testing.assert_allclose(analysis.primary_peaks(s, CHAIN_EXCITED)[1:], a1[1:], rtol=1e-12)
    # first bead with |a1 - a2| <= rtol max(a1, a2), by hand
    for rtol in (0.03, 0.05, 0.2):
        expected = next(i for i in range(2, 21) if abs(a1[i - 1] - a2[i - 1]) <= rtol * max(a1[i - 1], a2[i - 1]))
        assert analysis.equipartition_bead(s, rtol) == expected
    # bead 13: |0.40 - 0.41| = 0.01 <= 0.05 * 0.41; bead 12: |0.45 - 0.38| = 0.07 > 0.05 * 0.45
    assert analysis.equipartition_bead(s, 0.05) == 13


def test_pulses_after_the_peak_force_are_outside_the_primary_window(scene):
    a1, a2 = crossing_peaks()
    s = synthetic(scene, a1, a2)
    late = s.tau > PEAK_TAU
    col = s.bead(CHAIN_EXCITED, 20)   # its pulse is at tau = 145, inside; make a later, larger one
    s.vx[late, col] = 5.0 * s.v0_m_s
    assert analysis.primary_peaks(s, CHAIN_EXCITED)[-1] == pytest.approx(a1[-1], rel=1e-12)


def test_no_equipartition_when_peaks_never_meet(scene):
    n = scene.layout.chain_length(1)
    s = synthetic(scene, np.full(n, 0.8), np.full(n, 0.2))
    assert analysis.equipartition_bead(s) is None
    assert math.isnan(analysis.equipartition_crossing(s))


def test_attenuation_under_both_definitions(scene):
    a1, a2 = crossing_peaks()
    d = 2e-6   # m pressed into the right wall at the last bead's peak
    s = synthetic(scene, a1, a2, last_ux_m=d)
    att = analysis.energy_attenuation(s)
    # equal masses: max KE_last / E0 = a1[-1]^2
    assert att["kinetic"] == pytest.approx(1.0 - a1[-1] ** 2, rel=1e-9)
    # the wall contact's energy 2/5 k_w d^2.5 adds at the same instant (the pair contacts open as it moves right)
    steel = scene.material("steel")
    # eq. 3 written out, the wall of the bead's steel: k_w = 4/3 E / (2 (1 - nu^2)) sqrt(R1)
    k_w = 4.0 / 3.0 * steel.youngs_modulus_pa / (2 * (1 - steel.poisson_ratio**2)) * math.sqrt(scene.r1_m)
    e0 = 0.5 * s.scene.beads[0].radius_m ** 3 * 4.0 / 3.0 * math.pi * steel.density_kg_m3 * s.v0_m_s ** 2
    assert analysis.impact_energy(s) == pytest.approx(e0, rel=1e-12)
    expected_total = 1.0 - (a1[-1] ** 2 * e0 + 0.4 * k_w * d ** 2.5) / e0
    assert att["total"] == pytest.approx(expected_total, rel=1e-9)   # exact up to rounding (measured 6e-13)
    assert att["total"] < att["kinetic"]


def test_energy_shares_sum_to_one(scene):
    a1, a2 = crossing_peaks()
    s = synthetic(scene, a1, a2)
    share = analysis.chain_energy_share(s)
    np.testing.assert_allclose(sum(share.values()), 1.0, rtol=1e-12)
    assert share[CHAIN_EXCITED][0] == pytest.approx(1.0)   # only the struck bead moves at t = 0
    # at tau = 5 + 7 i both chains' bead i carry a1^2 : a2^2 of the kinetic energy; the neighbours at +-7 tau add
    # exp(-2 (7/4)^2) = 2e-3 of a bead's KE to each chain almost equally: measured 2.7e-5 off
    k = int(np.argmin(np.abs(TAU - (5.0 + 7.0 * 12))))
    ratio = share[CHAIN_ABSORBING][k] / share[CHAIN_EXCITED][k]
    assert ratio == pytest.approx(a2[11] ** 2 / a1[11] ** 2, rel=1e-3)


def test_transverse_reach_and_summary(scene):
    a1, a2 = crossing_peaks()
    s = synthetic(scene, a1, a2, vy_near=0.3)
    reach = analysis.transverse_reach(s)
    np.testing.assert_allclose(reach[1:5], 0.3, rtol=1e-12)
    assert np.all(reach[10:] == 0.0)
    summary = analysis.summarize(s)
    assert summary.peak_force_n == pytest.approx(PEAK_N, rel=1e-3)   # as in test_peak_force_and_its_time
    assert summary.equipartition_bead == 13   # summarize's default rtol is 0.05: bead 13 as in the test above
    assert math.isinf(summary.vy_near_over_far)   # no vy at the far end
    d = summary.as_dict()
    json.dumps(d, allow_nan=False)   # nan/inf are not JSON: they must come out as None
    assert d["vy_near_over_far"] is None
    text = summary.text()
    assert "equipartition" in text and "not measurable (no transverse motion at the far end)" in text
    assert "nan" not in text and "inf" not in text


def test_a_summary_says_what_does_not_apply_and_why():
    from granlmp import RunSettings, chain_1d, run_reference

    # one chain, to tau 5: the pulse (contacts of 15 tau) has not reached the wall, and there are no chains
    # to share energy with, no coupling beads and no S waves between chains
    series = run_reference(chain_1d(n=5), None, RunSettings(tau_end=5.0), method="rk4", progress=False)
    text = analysis.summarize(series).text()
    assert "none yet: the pulse has not reached the right wall by tau = 5" in text
    assert "attenuation at the excited chain's end  does not apply: the pulse has not reached the right wall" in text
    assert analysis.summarize(series).as_dict()["attenuation_total"] is None   # not 100 %: nothing arrived
    assert text.count("does not apply (one chain") == 3
    assert "excited 1.000" in text and "absorbing" not in text and "coupling" not in text
    assert "nan" not in text and "none (" not in text


def test_s_wave_reach_is_the_ratio_of_mean_amplitudes(scene):
    """vy_near_over_far = mean max|vy| of beads 2-5 over that of the last 5 beads (analysis module): with
    amplitudes 0.1-0.4 V0 near the impact and 0.01-0.05 V0 at the far end it is 0.25 / 0.03 (by hand;
    max over max would give 8, max over mean 13.3)."""
    near = {2: 0.1, 3: 0.2, 4: 0.3, 5: 0.4}
    far = {16: 0.01, 17: 0.02, 18: 0.03, 19: 0.04, 20: 0.05}
    s = synthetic(scene, *crossing_peaks(), vy_beads={**near, **far})
    assert analysis.summarize(s).vy_near_over_far == pytest.approx(0.25 / 0.03, rel=1e-9)
