"""The LAMMPS engine: decks from templates, and three ways of running them.

    contract   the names the templates share with the runners and readers (standard library only)
    deck       Jinja2 templates -> deck directory (in.granlmp, data.granlmp); balance: MPI work split
    library    loading the lammps module and the MPI library it needs; mpiexec and lmp
    session    a LAMMPS instance in this process; run_deck
    worker     run_deck in a child process free of numpy (printf speed)
    mpi        mpiexec -n N lmp
    engine     LammpsEngine: deck -> run -> dump -> series.h5

This package's __init__ imports nothing: the worker process imports its session and must stay free of numpy.
"""
