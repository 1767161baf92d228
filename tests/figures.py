"""What a figure file written by granlmp shows: the matplotlib Figure behind it, recorded as it is saved.

granlmp saves every figure to a temporary ".<stem>.tmp-<pid>-<thread><suffix>" and renames it
(granlmp/io/atomic.py); :func:`record` maps each final path to its Figure. A file's size says little:
at granlmp's DPI 130 a blank canvas is 3.3 kB PNG (1.1 kB SVG, 1.2 kB PDF) and one empty axes 12.6 kB
PNG (measured), so size bounds reject a blank canvas at most, never empty axes.
"""

from __future__ import annotations

from pathlib import Path


def record(monkeypatch) -> dict:
    """Patch Figure.savefig (for the test) to keep each saved Figure under the path it ends up at."""
    from matplotlib.figure import Figure

    saved: dict[Path, object] = {}
    savefig = Figure.savefig

    def recording(fig, fname, *args, **kwargs):
        tmp = Path(fname)
        saved[tmp.with_name(tmp.name[1:].split(".tmp-")[0] + tmp.suffix)] = fig
        return savefig(fig, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", recording)
    return saved


def assert_drawn(fig, name: str = "figure") -> None:
    """Every axes of ``fig`` (colour bars aside) shows data: a line in data coordinates (not only reference
    lines such as axhline / axvline, drawn across the axes), an image, collections (scatter, fills) or bars."""
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert axes, f"{name} has no axes"
    for n, ax in enumerate(axes):
        curves = [line for line in ax.lines if line.get_transform() == ax.transData and len(line.get_xdata())]
        drawn = len(curves) + len(ax.images) + len(ax.collections) + len(ax.patches)
        assert drawn > 0, f"{name}: axes {n} shows no data"
