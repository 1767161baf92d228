"""Accurate by default, over what can be predicted: a run's timestep, its horizon, and its check.

A run's error is measured on its own scene rather than modelled from others, and only where a pointwise error
means something. The reference solver's velocity Verlet integrates the same equations with LAMMPS's
integrator and reproduces LAMMPS's trajectory to rounding (tests/test_engines_agree.py), so its error
against an accurate solution at a dt *is* LAMMPS's error there, at about a sixth of a LAMMPS loop's cost
(validation/bench_kernels.md). The modules:

    horizon.py    the predictability horizon: the first time two reference solutions started tol / 1e3 apart
                  differ by tol on a chain bead; the ensemble of such solutions the statistics past it are set beside
    reference.py  the RK4 reference up to the horizon (Richardson's estimate a tenth of tol), and the dt
                  velocity Verlet's trial runs against it choose (the error in [tol / 1.5, tol])
    check.py      a run held to tol: pointwise up to its horizon (chain beads, peak force, arrival), its energy
                  balance over the whole run; past the horizon its window statistics (energy shares of E0,
                  kinetic energy, a late peak force) reported beside the ensemble's, not judged
    plan.py       where dt comes from (given; measured first; the error model's, checked beside the run and run
                  again at the measured dt if it missed), and what the reference side may cost
    observe.py    the reference's solutions observed a stretch of frames at a time, several at once
    side.py       the reference side of one run (the horizon, the reference, the ensemble), between its calls
    side_process.py  that side in a process of its own, beside LAMMPS on the other core

The tolerance bounds the chain beads, heavy and light (and a striker's): the beads whose series a user reads.
Coupling beads rattle chaotically between four neighbours; their error is reported, not bounded.
"""

from ...lazy import exports

#: Public names and their modules, loaded on first use: the command starts the reference side's process
#: (side_process) before it imports numpy.
_LAZY = {
    **dict.fromkeys(["Check", "check_run"], "check"),
    **dict.fromkeys(["ENSEMBLE_MEMBERS", "HORIZON_GAIN", "Horizon", "Members"], "horizon"),
    **dict.fromkeys(["CHECK_FREE_S", "CHECK_MAX_SHARE", "DECK_BUDGET_S", "MEASURE_FIRST_SHARE", "Estimate", "Rerun",
                     "RunPlan", "estimate", "fixed_step_settings", "plan_run", "run_checked"], "plan"),
    **dict.fromkeys(["ACCEPT_BAND", "AIM", "COST_S", "DEFAULT_TOL", "ORDER", "REFERENCE_SHARE", "RK4_FIRST_TRIAL",
                     "RK4_ORDER", "RK4_RESULT_SHARE", "RK4_STEPS_PER_CONTACT", "Choice", "Reference", "check_tol",
                     "choose_dt", "frame_grid", "on_frames", "reference_solution"], "reference"),
}
__getattr__, __dir__ = exports(__name__, _LAZY)
__all__ = list(_LAZY)
