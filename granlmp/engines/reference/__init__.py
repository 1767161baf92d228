"""The reference ODE solver of the same equations, independent of LAMMPS.

    equations    the right-hand side (numpy, the readable definition) and the model checks
    kernels      the same right-hand side and RK4 loop compiled with numba (tested equal)
    integrators  RK4 (fixed step) and DOP853 (adaptive); solve
    engine       ReferenceEngine: frames -> series.h5
"""
