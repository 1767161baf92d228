"""granlmp animate: a run's film, read back frame by frame.

The check is the physics on screen: in every frame the brightest bead is the fastest one of the series at
that frame (inferno's colours grow brighter with the value), and at t = 0 only the struck bead moves.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from granlmp import RunSettings, engines
from granlmp.errors import GranlmpError
from granlmp.io.series import Series
from granlmp.model import presets
from granlmp.plots import animation


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("film") / "chain"
    engines.get("rk4").run(presets.preset("chain-1d"), out, RunSettings(dt_tau=0.05, tau_end=60.0, frame_every_tau=0.5),
                           progress=False)
    return out


def _luminance(rgb: np.ndarray) -> np.ndarray:
    return rgb[..., :3] @ np.array([0.2126, 0.7152, 0.0722])


def test_the_brightest_bead_of_each_frame_is_the_fastest(run_dir, tmp_path):
    from PIL import Image

    series = Series.from_h5(run_dir)
    film = animation.animate(series, tmp_path / "wave.gif", max_frames=30, progress=False)
    assert film.frames == tuple(range(0, series.n_frames, 5))          # 121 frames, every 5th: 25
    speed = np.hypot(series.vx, series.vy)
    with Image.open(film.path) as gif:
        assert gif.n_frames == len(film.frames) and gif.size == film.size
        checked = 0
        for k, n in enumerate(film.frames):
            gif.seek(k)
            rgb = np.asarray(gif.convert("RGB"), dtype=float)
            cols, rows = np.round(film.bead_pixels).astype(int).T
            lum = _luminance(rgb[rows, cols])
            fastest = np.argsort(speed[n])[::-1]
            if speed[n, fastest[0]] > 1.5 * speed[n, fastest[1]]:   # a clear fastest bead
                assert np.argmax(lum) == fastest[0], (k, n)
                checked += 1
            if k == 0:   # only the struck bead moves: it is the brightest, every other bead the darkest colour
                assert np.argmax(lum) == series.prepared.excited_bead
                assert np.ptp(np.delete(lum, series.prepared.excited_bead)) < 1.0
        assert checked >= 10


def test_the_command_writes_the_run_directorys_film(run_dir):
    """--quantity and --max-frames reach the film: its scale ends at the run's largest kinetic energy, 1/2 m v^2
    from the series (not its largest speed), and 121 frames at most 10 are every 13th."""
    from PIL import Image

    done = subprocess.run([sys.executable, "-m", "granlmp.cli", "animate", str(run_dir), "--max-frames", "10",
                           "--quantity", "kinetic_energy", "--quiet"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    series = Series.from_h5(run_dir)
    energy = 0.5 * series.prepared.mass * (series.vx ** 2 + series.vy ** 2)
    assert f"to {energy.max():.3g} (J)" in done.stdout and "coloured by kinetic_energy" in done.stdout
    with Image.open(run_dir / "wave.gif") as gif:
        assert gif.n_frames == len(range(0, series.n_frames, 13)) == 10


def test_mp4_is_written_with_ffmpeg_or_says_how_to_get_it(run_dir, tmp_path):
    """Decoded back, the MP4 has every frame, and its first shows what t = 0 is: the struck bead brightest."""
    series = Series.from_h5(run_dir)
    if not animation._ffmpeg_ready():
        with pytest.raises(GranlmpError, match="needs ffmpeg.*imageio-ffmpeg"):
            animation.animate(series, tmp_path / "wave.mp4", progress=False)
        assert not (tmp_path / "wave.mp4").exists()
        return
    film = animation.animate(series, tmp_path / "wave.mp4", max_frames=10, progress=False)
    assert film.path.read_bytes()[4:8] == b"ftyp"   # an MP4 container
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")   # the decoder (in the test extra)
    frames = imageio_ffmpeg.read_frames(str(film.path))
    meta = next(frames)
    width, height = meta["size"]
    assert width >= film.size[0] and height >= film.size[1]   # (padded to even sizes)
    decoded = [np.frombuffer(f, dtype=np.uint8).reshape(height, width, 3) for f in frames]
    assert len(decoded) == len(film.frames)   # every frame
    cols, rows = np.round(film.bead_pixels).astype(int).T
    lum = _luminance(decoded[0][rows, cols].astype(float))
    struck = series.prepared.excited_bead
    assert np.argmax(lum) == struck and lum[struck] > np.delete(lum, struck).max() + 100   # of 255


@pytest.mark.parametrize("kwargs, message", [({"quantity": "force"}, "quantity 'force' is not valid"),
                                             ({"max_frames": 1}, "max_frames must be"),
                                             ({"path": "wave.avi"}, "suffix must be one of")])
def test_bad_requests_say_what_is_valid(run_dir, tmp_path, kwargs, message):
    series = Series.from_h5(run_dir)
    path = tmp_path / kwargs.pop("path", "wave.gif")
    with pytest.raises(GranlmpError, match=message):
        animation.animate(series, path, progress=False, **kwargs)
