"""The wave analysis (granlmp/analysis/waves.py): its measures on pulses of known shape, and the Hertz chain's
solitary wave against Nesterenko's law."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import granlmp
from granlmp import RunSettings, run_lammps
from granlmp.analysis.waves import CONTINUUM_FWHM_DIAMETERS, analyse_waves, first_hump, waves_dict, waves_text
from granlmp.model import ChannelLayout, Segment


def _cos4(tau, centre, omega):
    phase = omega * (tau - centre)
    return np.where(np.abs(phase) < math.pi / 2, np.cos(phase) ** 4, 0.0)


def test_a_pulse_of_known_shape_is_measured_as_its_formula_says():
    # cos^4(omega (t - t0)) on its support: peak 1 at t0, half height at t0 -+ arccos(2^(-1/4)) / omega
    tau = np.arange(0.0, 40.0, 0.01)
    omega = 0.4
    hump = first_hump(tau, _cos4(tau, 17.3, omega))
    half = math.acos(2 ** -0.25) / omega
    assert hump.peak == pytest.approx(1.0, abs=1e-6) and hump.peak_tau == pytest.approx(17.3, abs=1e-4)
    assert hump.rise_tau == pytest.approx(17.3 - half, abs=1e-4) and hump.fall_tau == pytest.approx(17.3 + half, abs=1e-4)
    # the continuum wave's width: the same half-height points, in diameters of a chain where x = a tau
    assert CONTINUUM_FWHM_DIAMETERS == pytest.approx(2 * math.acos(2 ** -0.25) * 5 / math.sqrt(10), rel=1e-15)


def test_the_leading_pulse_is_the_first_hump_not_the_highest_and_not_a_precursor():
    tau = np.arange(0.0, 60.0, 0.01)
    # a precursor below the hump share, the leading pulse, then a reflection twice as high
    s = 0.1 * _cos4(tau, 5.0, 1.0) + 0.6 * _cos4(tau, 20.0, 0.5) + 1.2 * _cos4(tau, 45.0, 0.5)
    hump = first_hump(tau, s)
    assert hump.peak == pytest.approx(0.6, rel=1e-6) and hump.peak_tau == pytest.approx(20.0, abs=1e-3)
    # a pulse still rising at the last frame has not passed
    assert math.isnan(first_hump(tau[:2000], s[:2000]).peak)


def _free_chain(n, v0_bar):
    return granlmp.chain_1d(n, walls=(), v0_bar=v0_bar)


@pytest.fixture(scope="module")
def solitary(lammps_module):
    """A free 30-bead steel chain struck at V0 and at 8 V0, frames of 0.1 tau: the pulse is 12 tau wide."""
    return {v: run_lammps(_free_chain(30, 1e-4 * v), None,
                          RunSettings(dt_tau=0.01, tau_end=250.0 / v ** 0.2, frame_every_tau=0.1), progress=False)
            for v in (1, 8)}


def test_the_solitary_wave_runs_at_nesterenkos_speed(solitary):
    # Nesterenko (Dynamics of Heterogeneous Materials, 2001, eq. 1.53): V_s = (16/25)^(1/5) c^(4/5) v_m^(1/5),
    # c^2 = 2 E / (pi rho (1 - nu^2)), v_m the wave's peak particle speed. The discrete chain's wave runs 0.8 %
    # below the continuum's (the issue that asked for this analysis measured 0.78 % at every speed)
    speeds, peaks = [], []
    for series in solitary.values():
        m = series.scene.materials[0]
        c = math.sqrt(2 * m.youngs_modulus_pa / (math.pi * m.density_kg_m3 * (1 - m.poisson_ratio ** 2)))
        chain = analyse_waves(series).chains[1]
        (stretch,) = chain.fitted
        assert stretch.speed_fit.beads == tuple(range(6, 26))   # 5 beads from either end
        inside = np.isin(chain.index, stretch.speed_fit.beads)
        v_m = float(np.mean(chain.peak_v0[inside])) * series.v0_m_s
        assert stretch.speed_m_s / ((16 / 25) ** 0.2 * c ** 0.8 * v_m ** 0.2) - 1 == pytest.approx(-0.008, abs=0.002)
        speeds.append(stretch.speed_m_s)
        peaks.append(v_m)
    # the law's exponent between the two speeds: 1/5 (Hertz chains are self-similar in the impact speed)
    assert math.log(speeds[1] / speeds[0]) / math.log(peaks[1] / peaks[0]) == pytest.approx(0.2, abs=2e-4)


def test_the_solitary_wave_is_steady_and_narrower_than_the_continuum_one(solitary):
    chain = analyse_waves(solitary[1]).chains[1]
    (stretch,) = chain.fitted
    inside = np.isin(chain.index, stretch.speed_fit.beads)
    # formed and steady from bead 9 on (SPEC: 0.682 V0 once formed, +-5e-4; tests/test_lammps.py), and no decay
    formed = inside & (chain.index >= 9)
    assert chain.peak_v0[formed] == pytest.approx(0.682, abs=1e-3)
    assert abs(stretch.decay_exponent) < 0.01
    # the discrete wave's velocity profile is sharper than cos^4: at a bead's peak its neighbours move at r = 0.33
    # of it (LAMMPS, this chain), against the continuum profile's cos^4(sqrt(10) / 5) = 0.42. Through those three
    # beads the profile is a Gaussian's, exp(-x^2 / 2 s^2) with s^2 = 1 / (2 ln(1 / r)) diameters^2, whose
    # half-height width 2 sqrt(2 ln 2) s, read off one frame in space, is the width measured in time at each bead
    series = solitary[1]
    k = int(np.argmax(series.vx[:, 14]))
    r = series.vx[k, [13, 15]] / series.vx[k, 14]
    assert r == pytest.approx(0.33, abs=0.01) and r[0] == pytest.approx(r[1], abs=5e-3)   # the frame is 0.1 tau off the peak, at most
    gaussian = 2 * math.sqrt(2 * math.log(2)) / math.sqrt(2 * math.log(1 / r.mean()))
    assert stretch.width_diameters == pytest.approx(gaussian, rel=0.01)
    assert stretch.width_diameters < 0.9 * CONTINUUM_FWHM_DIAMETERS


def test_a_mass_interface_is_found_and_the_pulse_speeds_up_in_the_light_beads(lammps_module):
    het = granlmp.preset("paper-heterogeneous")
    scene = het.with_changes(name="heavy-light", walls=(), layout=ChannelLayout(
        segments=(Segment("heavy", 15), Segment("light", 15)), chains=1, reference_kind="heavy", coupling_kind=None))
    series = run_lammps(scene, None, RunSettings(dt_tau=0.01, tau_end=250.0, frame_every_tau=0.1), progress=False)
    waves = analyse_waves(series)
    (interface,) = waves.interfaces
    assert (interface.index, interface.kinds) == (15, ("heavy", "light"))
    assert interface.mass_ratio == pytest.approx((het.kind("light").radius_m / het.kind("heavy").radius_m) ** 3)
    assert 0.0 < interface.energy_transmitted < 1.0 and interface.force_ratio < 1.0   # lighter beads, lower forces
    heavy, light = waves.chains[1].fitted
    assert (heavy.kind, heavy.first, heavy.last, light.kind, light.first) == ("heavy", 1, 15, "light", 16)
    assert light.speed_fit.beads[0] == 21   # 5 beads past the interface


def test_frames_too_coarse_for_a_width_say_so(lammps_module):
    with pytest.warns(RuntimeWarning, match="too sparse for the pulse"):   # the run says so too
        series = run_lammps(_free_chain(20, 1e-4), None, RunSettings(dt_tau=0.01, tau_end=160.0, frame_every_tau=4.0),
                            progress=False)
    waves = analyse_waves(series)
    assert math.isnan(waves.chains[1].fitted[0].width_diameters)
    assert any("no width (give --frame-every" in note for note in waves.notes)


def test_the_command_prints_text_and_json_and_refuses_a_chain_it_lacks(lammps_module, tmp_path):
    run_lammps(_free_chain(20, 1e-4), tmp_path / "run", RunSettings(dt_tau=0.01, tau_end=160.0, frame_every_tau=0.2),
               progress=False)

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "granlmp.cli", "waves", str(tmp_path / "run"), *args],
                              capture_output=True, text=True, timeout=300)

    r = cli("--plot", str(tmp_path / "waves.png"))
    assert r.returncode == 0, r.stderr
    assert "speed" in r.stdout and "m/s" in r.stdout and (tmp_path / "waves.png").stat().st_size > 10_000
    r = cli("--json")
    data = json.loads(r.stdout)
    assert data["chains"]["1"]["stretches"][0]["speed_m_s"] > 0
    r = cli("--chain", "7")
    assert r.returncode != 0 and "--chain 7" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_the_text_and_the_dict_say_the_same(solitary):
    waves = analyse_waves(solitary[8])
    text, data = waves_text(waves, beads=True), waves_dict(waves)
    speed = data["chains"]["1"]["stretches"][0]["speed_m_s"]
    assert f"speed {speed:.5g} m/s" in text
    assert len([line for line in text.splitlines() if line.startswith("      ") and line.split()[0].isdigit()]) == 30


def test_the_summary_and_the_sweep_table_name_the_pulse(solitary):
    from granlmp.analysis import summarize
    from granlmp.studies.sweep.summary import METRICS

    series = solitary[1]
    (stretch,) = analyse_waves(series).chains[1].fitted
    summary = summarize(series)
    assert summary.pulse_speed_m_s == stretch.speed_m_s and summary.pulse_beads == "6-25"
    assert f"{stretch.speed_m_s:.5g} m/s over beads 6-25" in summary.text()
    assert summary.as_dict()["pulse_width_diameters"] == stretch.width_diameters
    assert {"pulse_speed_m_s", "pulse_width_diameters"} <= set(METRICS)
