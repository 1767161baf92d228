"""The compiled kernels compute what the numpy definition computes."""

from __future__ import annotations

import numpy as np
import pytest

from granlmp import Damping, Precompression, RunSettings, preset
from granlmp.engines.reference import kernels
from granlmp.engines.reference.equations import Equations
from granlmp.engines.reference.integrators import solve


@pytest.mark.parametrize("name", ["paper-homogeneous", "paper-heterogeneous", "chain-1d"])
def test_compiled_accelerations_equal_numpy(name):
    scene = preset(name)
    eq = Equations.of(scene)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = rng.uniform(-1, 1, (eq.n, 2)) * 3e-5
        out = np.empty((eq.n, 2))
        kernels.accelerations(q, *eq.kernel_args, out)
        ref = eq.accelerations(q)
        assert np.abs(ref).max() > 0
        # the two sum the same terms in other orders: agreement to rounding of the largest terms
        np.testing.assert_allclose(out, ref, rtol=0, atol=1e-10 * np.abs(ref).max())


def test_compiled_rk4_equals_the_step_function():
    scene = preset("paper-heterogeneous")
    settings = RunSettings(tau_end=15.0, dt_tau=0.01, frame_every_tau=1.0)
    _, fast = solve(scene, settings, "rk4", compiled=True)
    _, slow = solve(scene, settings, "rk4", compiled=False)
    # the same RK4 steps with sums in another order: measured 8e-14 after 1500 steps; a factor ~100 of room for
    # rounding growth
    assert np.abs(fast - slow).max() / scene.v0_bar < 1e-11


@pytest.mark.parametrize("make", [lambda: preset("paper-heterogeneous"),
                                  lambda: preset("paper-homogeneous").with_changes(
                                      damping=(Damping(("steel", "steel"), "coeff_restitution", 0.8),),
                                      precompression=Precompression(10.0))],
                         ids=["elastic", "damped-precompressed"])
def test_compiled_general_kernels_equal_the_numpy_definition(make):
    """The compiled velocity Verlet and the general (damped, loaded) RK4 and Verlet step what the numpy
    definition steps, dissipated energy included (rounding only: sums in another order)."""
    from granlmp.engines.reference.integrators import solve_with_dissipation

    scene = make()
    settings = RunSettings(tau_end=15.0, dt_tau=0.01, frame_every_tau=1.0)
    for method in ("verlet", "rk4"):
        _, fast, w_fast, _ = solve_with_dissipation(scene, settings, method, compiled=True)
        _, slow, w_slow, _ = solve_with_dissipation(scene, settings, method, compiled=False)
        assert np.abs(fast - slow).max() / scene.v0_bar < 1e-11, method
        if w_fast is not None:
            assert np.abs(w_fast - w_slow).max() <= 1e-11 * np.abs(w_slow).max(), method


@pytest.mark.parametrize("make", [lambda: preset("paper-homogeneous"),
                                  lambda: preset("chain-1d").with_changes(
                                      damping=(Damping(("steel", "steel"), "coeff_restitution", 0.8),),
                                      precompression=Precompression(10.0))],
                         ids=["elastic", "damped-precompressed"])
@pytest.mark.parametrize("method", ["verlet", "rk4"])
def test_a_trajectory_in_stretches_is_one_run_bit_for_bit(make, method):
    _stretches_are_one_run(make(), method)


@pytest.mark.parametrize("method", ["verlet", "rk4"])
def test_a_driven_trajectory_in_stretches_is_one_run_bit_for_bit(method):
    """The drives' forces of a stretch are read at the half steps of the whole run, and their work carried on."""
    from granlmp.model import units
    from granlmp.model.drives import Drive, Signal

    base = preset("chain-1d").with_changes(precompression=Precompression(10.0))
    burst = Signal("tone_burst", amplitude=0.2, frequency_hz=1.0 / units.seconds_from_tau(7.0, base.zeta), cycles=4)
    _stretches_are_one_run(base.with_changes(drives=(Drive(1, 1, burst),)), method)


def _stretches_are_one_run(scene, method):
    """A check continues its solutions a stretch at a time (granlmp/engines/reference/trajectory.py): RK4 from
    its state, velocity Verlet from its state and its last step's acceleration (on damped contacts the forces
    of that step saw half-step velocities, so recomputing it from the frame would be another integrator)."""
    from granlmp.engines.reference.integrators import solve_with_dissipation
    from granlmp.engines.reference.trajectory import Trajectory

    settings = RunSettings(dt_tau=0.01, tau_end=50.0, frame_every_tau=0.5)
    taus, frames, w, work = solve_with_dissipation(scene, settings, method)
    trajectory = Trajectory(scene, method, 0.01, settings.frame_stride)
    parts = [trajectory.advance(k) for k in (3, 17, 40, 40)]
    np.testing.assert_array_equal(np.concatenate([frames[:1]] + [part[1] for part in parts]), frames)
    np.testing.assert_array_equal(np.concatenate([[0.0]] + [part[0] for part in parts]), taus)
    if w is not None:
        np.testing.assert_array_equal(np.concatenate([part[2] for part in parts]), w[1:])
    if work is not None:
        assert trajectory.wd == work[-1]
