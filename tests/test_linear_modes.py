"""Linear modes and band gaps of precompressed chains (granlmp/physics/linear.py) and spectra of series
(granlmp/analysis/spectra.py), against the lattice dynamics of textbooks (Kittel, Introduction to Solid State
Physics, ch. 4; Herbold et al. 2009; Boechler, Theocharis & Daraio 2011)."""

from __future__ import annotations

import math
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

import granlmp
from granlmp import Precompression, RunSettings, SceneError, run_lammps
from granlmp.analysis.spectra import spectrum
from granlmp.model import ChannelLayout, Segment
from granlmp.physics.linear import dispersion, linear_modes, unit_cell

F0 = 50.0


def _k_lin(k):
    """The linear stiffness of a Hertz contact carrying F0: dF/d delta at delta0 = (F0 / k)^(2/3)."""
    return 1.5 * k ** (2 / 3) * F0 ** (1 / 3)


def monatomic(n=100):
    return granlmp.prepare(granlmp.chain_1d(n).with_changes(precompression=Precompression(F0)))


def diatomic(cells=40):
    het = granlmp.preset("paper-heterogeneous")
    layout = ChannelLayout(segments=tuple(Segment(k, 1) for _ in range(cells) for k in ("heavy", "light")), chains=1,
                           reference_kind="heavy", coupling_kind=None)
    return granlmp.prepare(het.with_changes(name="diatomic", layout=layout, walls=("right",),
                                            precompression=Precompression(F0)))


def test_a_monatomic_chain_is_cut_off_at_twice_its_contacts_frequency():
    p = monatomic()
    k, m = _k_lin(p.network.pair_k[0]), p.mass[0]
    cutoff = 2 * math.sqrt(k / m)
    bands = dispersion(p)
    assert bands.kinds == ("heavy",) and not bands.gaps
    # omega(q) = 2 sqrt(k/m) sin(q/2): the Bloch band of one bead per cell, exactly
    np.testing.assert_allclose(bands.omega[:, 0], cutoff * np.sin(bands.q / 2), rtol=1e-9, atol=1e-9 * cutoff)
    modes = linear_modes(p)
    assert modes.longitudinal_only and len(modes.omega) == 100 and (modes.omega > 0).all()
    # the finite chain's 100 modes fill the band up to the cutoff; its slowest: a chain held at one end and
    # pushed by a constant force at the other (a free end), 2 sqrt(k/m) sin(pi / (2 (2N + 1)))
    assert 0.999 * cutoff < modes.omega.max() < cutoff
    assert modes.omega.min() == pytest.approx(cutoff * math.sin(math.pi / (2 * 201)), rel=0.01)


def test_a_diatomic_chain_has_its_gap_between_the_textbook_edges():
    p = diatomic()
    k = _k_lin(p.network.pair_k[0])
    assert p.network.pair_k.max() == pytest.approx(p.network.pair_k.min(), rel=1e-12)   # every contact alike
    heavy, light = p.mass[p.is_reference_kind][0], p.mass[~p.is_reference_kind][0]
    acoustic_top, optical_bottom = math.sqrt(2 * k / heavy), math.sqrt(2 * k / light)
    optical_top = math.sqrt(2 * k * (1 / heavy + 1 / light))
    bands = dispersion(p)
    assert bands.kinds == ("heavy", "light")
    ((low, high),) = bands.gaps
    assert low == pytest.approx(acoustic_top, rel=1e-9) and high == pytest.approx(optical_bottom, rel=1e-9)
    assert bands.omega.max() == pytest.approx(optical_top, rel=1e-9)
    # the finite chain has no mode inside the gap (a surface mode at most, here none)
    modes = linear_modes(p)
    assert ((modes.omega > 1.001 * low) & (modes.omega < 0.999 * high)).sum() == 0
    assert ((modes.omega > 0.999 * high)).sum() == 40 and ((modes.omega < 1.001 * low)).sum() == 40


def test_inside_the_gap_the_transfer_matrix_gives_the_textbook_decay():
    p = diatomic()
    k = _k_lin(p.network.pair_k[0])
    m1, m2 = p.mass[p.is_reference_kind][0], p.mass[~p.is_reference_kind][0]
    bands = dispersion(p)
    ((low, high),) = bands.gaps
    omega = np.linspace(low, high, 9)[1:-1]
    # the diatomic chain's cos q = 1 - (2 k (m1 + m2) w^2 - m1 m2 w^4) / (2 k^2); in the gap cos q = -cosh mu
    cosh_mu = (2 * k * (m1 + m2) * omega**2 - m1 * m2 * omega**4) / (2 * k**2) - 1
    np.testing.assert_allclose(bands.decay_per_cell(omega), np.arccosh(cosh_mu), rtol=1e-9)
    # in the bands a wave passes undamped
    inside = np.concatenate([np.linspace(0.01, 0.99, 7) * low, high + np.linspace(0.01, 0.99, 7) * (bands.omega.max() - high)])
    assert (bands.decay_per_cell(inside) == 0.0).all()
    assert bands.decay_per_cell(1.2 * bands.omega.max()) > 0   # above the optical band, nothing passes either


def test_a_scene_without_precompression_has_no_linearization():
    with pytest.raises(SceneError, match="linearization is singular"):
        linear_modes(granlmp.prepare(granlmp.chain_1d(10)))
    with pytest.raises(SceneError, match="does not repeat a unit cell"):
        dispersion(granlmp.prepare(granlmp.preset("paper-heterogeneous").with_changes(precompression=Precompression(F0))))
    assert unit_cell(["a", "b", "a", "b", "a"]) == 2 and unit_cell(["a", "b", "b"]) == 3


def test_a_2d_strip_gets_both_directions():
    p = granlmp.prepare(granlmp.hexagonal_strip(rows=3, beads=6).with_changes(precompression=Precompression(F0)))
    modes = linear_modes(p)
    assert not modes.longitudinal_only and len(modes.omega) == 2 * p.n_beads
    # M-orthonormal modes: V^T M V = I
    mass = np.repeat(p.mass, 2)[modes.dof]
    np.testing.assert_allclose(modes.shapes.T @ (mass[:, None] * modes.shapes), np.eye(len(mass)), atol=1e-9)


def test_a_sinusoid_reads_its_amplitude_at_its_frequency():
    # x = F0 + A sin(2 pi f t) over T: the window-corrected transform reads A T / 2 at f
    t = np.arange(4096) / 4096.0
    amplitude, f = 3.0, 200.0
    fake = SimpleNamespace(transmitted_force=F0 + amplitude * np.sin(2 * math.pi * f * t), time_s=t, prepared=None,
                           scene=SimpleNamespace(name="fake", zeta=1.0))
    result = spectrum(fake, "transmitted")
    f_peak, m_peak = result.peak()
    assert f_peak == pytest.approx(f) and m_peak == pytest.approx(amplitude * t[-1] / 2, rel=2e-3)
    assert result.magnitude[0] < 1e-6 * m_peak   # the static part taken out (it would read F0 T = 33 A T / 2)


def test_a_weak_pulse_in_a_precompressed_chain_stays_below_the_cutoff(lammps_module):
    # V0_bar 1e-6 against F0 = 50 N: the dynamic overlaps are 1e-3 of the static ones, the chain linear, and a
    # bead's motion holds no frequency above 2 sqrt(k/m)
    scene = granlmp.chain_1d(40, v0_bar=1e-6).with_changes(precompression=Precompression(F0),
                                                           sensors=(granlmp.Sensor(1, 20),))
    series = run_lammps(scene, None, RunSettings(dt_tau=0.05, tau_end=400.0, frame_every_tau=0.5), progress=False)
    p = series.prepared
    cutoff_hz = 2 * math.sqrt(_k_lin(p.network.pair_k[0]) / p.mass[0]) / (2 * math.pi)
    for what in ("bead:1:20", "sensor:c1b20", "contact:1:20"):
        result = spectrum(series, what)
        assert result.share_above(1.02 * cutoff_hz) < 1e-3, what
        assert result.peak()[0] < cutoff_hz
    with pytest.raises(granlmp.GranlmpError, match="is not a signal"):
        spectrum(series, "pressure")
    with pytest.raises(granlmp.GranlmpError, match="no sensor 'x'"):
        spectrum(series, "sensor:x")


def test_the_commands_print_bands_and_spectra(lammps_module, tmp_path):
    scene = tmp_path / "diatomic.toml"
    scene.write_text(diatomic(10).scene.to_toml())

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "granlmp.cli", *map(str, args)], capture_output=True, text=True,
                              timeout=300)

    r = cli("modes", scene, "--dispersion", "--plot", tmp_path / "modes.png")
    assert r.returncode == 0, r.stderr
    assert "band gap" in r.stdout and "kHz" in r.stdout and (tmp_path / "modes.png").stat().st_size > 10_000
    r = cli("modes", "paper-homogeneous")
    assert r.returncode != 0 and "singular" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    run_lammps(diatomic(10).scene, tmp_path / "run", RunSettings(dt_tau=0.02, tau_end=100.0, frame_every_tau=0.5),
               progress=False)
    r = cli("spectrum", tmp_path / "run", "--plot", tmp_path / "spectrum.png")
    assert r.returncode == 0, r.stderr
    assert "largest component" in r.stdout and (tmp_path / "spectrum.png").is_file()


def test_the_stiffness_matrix_is_the_derivative_of_the_contact_forces():
    # K = -dF/du at the static state, against central differences of the nonlinear Hertz forces of a
    # precompressed 2D strip (oblique contacts: the geometric term -F/r across each normal counts)
    from granlmp.physics.statics import _net_force, stiffness_matrix

    p = granlmp.prepare(granlmp.hexagonal_strip(rows=3, beads=5).with_changes(precompression=Precompression(F0)))
    net = p.network
    d0 = p.offsets(net.pair_i, net.pair_j)
    k = stiffness_matrix(p).toarray()
    h = 1e-4 * float((F0 / net.pair_k.max()) ** (2 / 3))   # 1e-4 of a static overlap
    numeric = np.empty_like(k)
    zero_load = np.zeros((p.n_beads, 2))
    for column in range(2 * p.n_beads):
        step = np.zeros(2 * p.n_beads)
        step[column] = h
        plus = _net_force(net, p.law, d0, step.reshape(-1, 2), zero_load).ravel()
        minus = _net_force(net, p.law, d0, -step.reshape(-1, 2), zero_load).ravel()
        numeric[:, column] = -(plus - minus) / (2 * h)
    scale = np.abs(k).max()
    np.testing.assert_allclose(k, numeric, atol=1e-8 * scale, rtol=0)
    # the geometric term, F0 / r: 3e-5 of the normal stiffness (2 delta0 / 3 r), 3000 times the tolerance
    geometric = p.law.force(net.pair_k, net.pair_contact_m - np.sqrt((d0 ** 2).sum(axis=1))) / net.pair_contact_m
    assert geometric.max() > 1e3 * 1e-8 * scale
