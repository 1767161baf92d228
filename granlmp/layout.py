"""Names of the files in a run directory, shared by the stages that write and read them.

No imports: the LAMMPS worker process (granlmp/lammps_worker.py) uses these
names and must stay free of numpy (see granlmp/lammps_run.py).
"""

INPUT_FILE = "in.granlmp"
DATA_FILE = "data.granlmp"
DUMP_FILE = "dump.granlmp"
#: LAMMPS writes a dump in binary when its file name ends in .bin: exact doubles, no %.17g text to format
#: inside the loop or to parse after it (used where the dump is not kept, e.g. sweep points).
BINARY_DUMP_FILE = "dump.granlmp.bin"
LOG_FILE = "log.lammps"
