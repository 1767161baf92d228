"""The files layer: run directories, atomic writes, LAMMPS dumps, and series.h5.

    atomic    the one atomic writer (temporary name, then rename)
    rundir    a run directory's file names; staged directories; resume
    dump      LAMMPS dumps -> float64 arrays (text, binary, a follower thread, MDAnalysis)
    series    Series and its HDF5 file, series.h5

It reads and writes; the physics of what it holds is computed elsewhere.
"""
