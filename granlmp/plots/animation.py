"""A run as a film: every bead a circle of its radius, coloured by its speed or kinetic energy, the walls, a
time stamp (``granlmp animate RUN --out wave.gif``).

Bead displacements are micrometres on millimetre beads, so the beads hardly move on screen; the colour shows
the wave. It is on a log scale from 1e-3 of the run's largest value (a pulse that spreads over the channel
loses speed quickly, and a linear scale would show only its first beads), in m/s or J. A GIF is written with
Pillow (matplotlib's own dependency); an MP4 needs ffmpeg (on PATH, or ``pip install ".[animate]"``, which
brings imageio-ffmpeg's).
At most ``max_frames`` frames are drawn, evenly spaced over the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import GranlmpError
from ..io.atomic import atomic_path
from .common import DPI, pyplot

#: What colours the beads: name -> (label, unit, per-frame values from a series).
QUANTITIES = {
    "speed": ("bead speed |v|", "m/s", lambda s: np.hypot(s.vx, s.vy)),
    "kinetic_energy": ("bead kinetic energy", "J", lambda s: 0.5 * s.prepared.mass * (s.vx ** 2 + s.vy ** 2)),
}
#: The colour scale spans this many decades below the run's largest value.
DECADES = 3
SUFFIXES = (".gif", ".mp4")


@dataclass(frozen=True)
class Film:
    """What :func:`animate` wrote: the file, the series frames it shows, and where each bead is drawn."""

    path: Path
    frames: tuple[int, ...]          # the series' frame numbers, in order
    bead_pixels: np.ndarray          # (n_beads, 2): each bead centre's pixel (column, row from the top)
    size: tuple[int, int]            # (width, height) in pixels
    vmin: float
    vmax: float


def _ffmpeg_ready() -> bool:
    import shutil

    import matplotlib

    if shutil.which(matplotlib.rcParams["animation.ffmpeg_path"]) or shutil.which("ffmpeg"):
        return True
    try:
        import imageio_ffmpeg
    except ImportError:
        return False
    matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    return True


def _check_request(path: Path, quantity: str, max_frames: int, fps: int) -> bool:
    """GranlmpError, in one line, for a film that cannot be made as asked; whether it is an MP4."""
    if path.suffix.lower() not in SUFFIXES:
        raise GranlmpError(f"cannot write a film as {path.name!r}: the suffix must be one of {', '.join(SUFFIXES)}")
    if quantity not in QUANTITIES:
        raise GranlmpError(f"quantity {quantity!r} is not valid. Please choose one of: {', '.join(QUANTITIES)}")
    for name, value, least in (("max_frames", max_frames, 2), ("fps", fps, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise GranlmpError(f"{name} must be a whole number >= {least}, got {value!r}")
    mp4 = path.suffix.lower() == ".mp4"
    if mp4 and not _ffmpeg_ready():
        raise GranlmpError('an MP4 needs ffmpeg, which is not on PATH: pip install ".[animate]" (imageio-ffmpeg), '
                           "or write a .gif")
    return mp4


def animate(series, path: str | Path, *, quantity: str = "speed", max_frames: int = 200, fps: int = 20,
            progress: bool = True) -> Film:
    """Write the film of ``series`` to ``path`` (.gif or .mp4); see the module docstring."""
    from matplotlib.collections import PatchCollection
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Circle

    from .arrangement import draw_walls

    path = Path(path)
    mp4 = _check_request(path, quantity, max_frames, fps)
    label, unit, values_of = QUANTITIES[quantity]
    values = values_of(series)
    step = max(1, math.ceil(series.n_frames / max_frames))
    frames = tuple(range(0, series.n_frames, step))
    vmax = float(np.max(values)) if values.size else 0.0
    if not vmax > 0:
        raise GranlmpError(f"nothing moves in this run ({label} is 0 throughout): there is no wave to show")
    vmin = vmax * 10.0 ** -DECADES

    plt = pyplot()
    p = series.prepared
    mm = 1e3
    x0, y0 = p.position[:, 0] * mm, p.position[:, 1] * mm
    radius = p.radius * mm
    lo = np.array([(x0 - radius).min(), (y0 - radius).min()])
    hi = np.array([(x0 + radius).max(), (y0 + radius).max()])
    span = hi - lo
    width = float(np.clip(0.3 * span[0] / max(radius.max(), 1e-12), 8.0, 16.0))
    height = float(np.clip(width * span[1] / max(span[0], 1e-12) + 1.8, 2.8, 9.0))
    fig, ax = plt.subplots(figsize=(width, height), dpi=DPI, constrained_layout=True)
    circles = PatchCollection([Circle((x0[n], y0[n]), radius[n]) for n in range(p.n_beads)], cmap="inferno",
                              norm=LogNorm(vmin, vmax, clip=True), edgecolors="0.5", linewidths=0.3)
    circles.set_array(np.maximum(values[0], vmin))
    ax.add_collection(circles)
    draw_walls(ax, p, lo, hi, mm)
    pad = 1.5 * radius.max()
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    fig.colorbar(circles, ax=ax, label=f"{label} ({unit})", shrink=0.9)
    stamp = ax.set_title("", fontsize=10)

    # The axes, walls, colour bar and labels are drawn once, as a background; each frame restores it and draws
    # the beads and the time stamp on it (drawing the whole figure per frame took 0.2 s a frame).
    circles.set_animated(True)
    stamp.set_animated(True)
    fig.canvas.draw()
    fig.set_layout_engine("none")
    background = fig.canvas.copy_from_bbox(fig.bbox)
    pixels = ax.transData.transform(np.column_stack([x0, y0]))
    canvas_w, canvas_h = fig.canvas.get_width_height()
    bead_pixels = np.column_stack([pixels[:, 0], canvas_h - pixels[:, 1]])

    def image(n: int) -> np.ndarray:
        fig.canvas.restore_region(background)
        circles.set_array(np.maximum(values[n], vmin))   # below the scale: its lowest colour
        stamp.set_text(f"{p.scene.name}: τ = {series.tau[n]:.1f}, t = {series.time_s[n] * 1e6:.1f} µs "
                       f"(frame {n} of {series.n_frames - 1})")
        ax.draw_artist(circles)
        ax.draw_artist(stamp)
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    from tqdm import tqdm

    from ..machine import bar_disabled

    bar = tqdm(total=len(frames), unit="frame", desc=f"animate {path.name}", disable=bar_disabled(progress))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            (_mp4 if mp4 else _gif)(tmp, (image(n) for n in frames), fps, bar)
    except OSError as exc:
        raise GranlmpError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        bar.close()
        plt.close(fig)
    return Film(path, frames, bead_pixels, (canvas_w, canvas_h), vmin, vmax)


def _counted(images, bar):
    """``images``, one at a time (drawn as the writer asks for them, not all held), counted on ``bar``."""
    for rgb in images:
        yield rgb
        bar.update(1)


def _gif(path: Path, images, fps: int, bar) -> None:
    """Frames (RGB arrays) as an animated GIF that loops, with Pillow."""
    from PIL import Image

    frames = (Image.fromarray(rgb) for rgb in _counted(images, bar))
    first = next(frames)
    first.save(path, format="GIF", save_all=True, append_images=frames, duration=round(1000 / fps), loop=0)


def _mp4(path: Path, images, fps: int, bar) -> None:
    """Frames (RGB arrays) as an H.264 MP4, piped to ffmpeg as raw video (sizes padded to even numbers)."""
    import itertools
    import subprocess

    import matplotlib

    images = _counted(images, bar)
    first = next(images)
    h, w = first.shape[:2]
    command = [matplotlib.rcParams["animation.ffmpeg_path"], "-y", "-loglevel", "error", "-f", "rawvideo",
               "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-vf",
               "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4", str(path)]
    with subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        try:
            for rgb in itertools.chain((first,), images):
                proc.stdin.write(np.ascontiguousarray(rgb).tobytes())
        finally:
            proc.stdin.close()
        error = proc.stderr.read().decode(errors="replace").strip()
    if proc.returncode:
        raise GranlmpError(f"ffmpeg could not write {path.name}: {error.splitlines()[-1] if error else proc.returncode}")
