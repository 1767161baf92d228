"""series.h5 compressed or not: size and write and read times, on the paper scene and on a big one.

Each series is written (``Series.to_h5``) uncompressed and compressed (gzip level 1 with shuffle, chunks of
whole frames, as granlmp writes a series above ``COMPRESS_ABOVE_BYTES``) three times each, alternating, and
read back once each; the read series are checked equal to the written one. Scenes: paper-homogeneous to tau
400 (801 frames), and two chains of 3,000 heavy beads (8,999 beads with the coupling beads) to tau 100 with
a frame every 0.1 tau (1,001 frames), both from the reference's RK4. Writes validation/series_compression.md.

    python validation/series_compression.py
"""

from __future__ import annotations

import statistics
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
#: Writes of each series, each way (alternating).
WRITES = 3
#: A bead the pulse has reached: its speed has exceeded this share of V0 at some frame.
REACHED_V0 = 1e-3


def measure(series, work: Path) -> dict:
    rows = {}
    times = {False: [], True: []}
    for _ in range(WRITES):
        for compress in (False, True):
            path = work / f"{'gzip' if compress else 'plain'}.h5"
            start = time.perf_counter()
            series.to_h5(path, compress=compress)
            times[compress].append(time.perf_counter() - start)
    from granlmp.io.series import Series

    for compress in (False, True):
        path = work / f"{'gzip' if compress else 'plain'}.h5"
        start = time.perf_counter()
        back = Series.from_h5(path)
        read = time.perf_counter() - start
        assert np.array_equal(back.vx, series.vx) and np.array_equal(back.pair_energy, series.pair_energy)
        rows[compress] = {"mb": path.stat().st_size / 1e6, "write": times[compress], "read": read}
    return rows


def main() -> None:
    import granlmp
    from granlmp.io.series import COMPRESS_ABOVE_BYTES
    from granlmp.machine import machine_text

    scenes = [("paper-homogeneous", granlmp.preset("paper-homogeneous"),
               granlmp.RunSettings(dt_tau=0.05, tau_end=400, frame_every_tau=0.5)),
              ("two chains of 3,000 heavy beads", granlmp.two_chain([("heavy", 3000, True)], name="two-chain-3000"),
               granlmp.RunSettings(dt_tau=0.05, tau_end=100, frame_every_tau=0.1))]
    lines = ["# series.h5 compressed or not", "",
             f"Written by `python validation/series_compression.py`; {machine_text()}. Medians (min-max) of "
             f"{WRITES} writes each, alternating, and one read.", "",
             f"granlmp compresses a series above {COMPRESS_ABOVE_BYTES / 1e6:g} MB of per-frame arrays "
             "(`granlmp.io.series.COMPRESS_ABOVE_BYTES`): gzip level 1 with the shuffle filter, chunks of whole "
             "frames, lossless (every HDF5 and netCDF tool reads it).", "",
             "| series | beads | arrays (MB) | file, plain (MB) | file, gzip 1 (MB) | write plain (s) | "
             "write gzip 1 (s) | read plain (s) | read gzip 1 (s) |", "|---|---|---|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory(prefix="granlmp-compression-") as tmp:
        for label, scene, settings in scenes:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                series = granlmp.get_engine("rk4").run(scene, None, settings, progress=False)
            r = measure(series, Path(tmp))
            reached = int((np.hypot(series.vx, series.vy).max(axis=0) > REACHED_V0 * series.v0_m_s).sum())
            label = f"{label}, tau {settings.tau_end:g}, {series.n_frames:,} frames"

            def t(v):
                return f"{statistics.median(v):.3f} ({min(v):.3f}-{max(v):.3f})"
            lines.append(f"| {label} | {series.prepared.n_beads} | {series.nbytes / 1e6:.1f} | {r[False]['mb']:.1f} | "
                         f"{r[True]['mb']:.1f} | {t(r[False]['write'])} | {t(r[True]['write'])} | "
                         f"{r[False]['read']:.3f} | {r[True]['read']:.3f} |")
            print(lines[-1], flush=True)
    lines += ["", f"The big scene's arrays are mostly exact zeros ahead of the wave: by tau {settings.tau_end:g} the "
              f"pulse has reached {reached:,} of its {series.prepared.n_beads:,} beads (speed above "
              f"{REACHED_V0:g} V0 at some frame), and the rest is what compresses; a run whose pulse has crossed "
              "the whole channel compresses less."]
    (HERE / "series_compression.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {HERE / 'series_compression.md'}")


if __name__ == "__main__":
    main()
