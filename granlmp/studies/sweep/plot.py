"""Figures of a sweep: a metric against one parameter (a line per value of the others) or two (a map).

Here, with the sweep, because they read its summary table and parameter names; the figure helpers are
granlmp.plots's (studies sit above plots).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

from ...errors import SweepError
from ...plots.common import pyplot, save
from .spec import RADIUS_RATIO, canonical, canonical_json, safe_name
from .store import DONE
from .summary import METRICS, metric_info, metric_label, parameter_label, summary_rows

def plot_sweep(out: str | Path, metric: str, x: str, y: str | None = None, path: str | Path | None = None,
               where: Mapping[str, str] | None = None) -> Path:
    """Draw ``metric`` of the finished points against parameter ``x``: lines, one per value of the other
    varied parameters (points without ``x`` as horizontal reference lines), or with ``y`` a heat map.

    ``where`` keeps only the points whose parameter (canonical path) shows the given value.
    Returns the figure's path (default ``out/plots/<metric>-vs-<x>[-<y>][-<param>=<value>...].png``).
    """
    out = Path(out)
    names, rows = summary_rows(out)
    known = list(METRICS) + [c for c in (rows[0] if rows else {}) if c.startswith("sensor.")]
    if metric not in known or metric_info(metric) is None:
        raise SweepError(f"{metric!r} is not a metric. Please choose one of: {', '.join(known)}")
    x, y = canonical(x), (canonical(y) if y else None)
    for p in [x] + ([y] if y else []):
        if p not in names:
            raise SweepError(f"{p!r} is not a parameter of this sweep. Please choose one of: {', '.join(names)}")
    where = {canonical(k): v for k, v in (where or {}).items()}
    for k in where:
        if k not in names:
            raise SweepError(f"the where filter's {k!r} is not a parameter of this sweep. Please choose one of: "
                             f"{', '.join(names)}")
    rows = [r for r in rows if r["state"] == DONE and r[metric] is not None
            and all(_matches(r[k], v) for k, v in where.items())]
    if not rows:
        raise SweepError(f"no finished point has {metric}{' with ' + str(where) if where else ''}; "
                         f"see granlmp sweep --status {out}")
    others = [n for n in names if n not in (x, y) and len({_key(r[n]) for r in rows}) > 1]
    plt = pyplot()
    title = f"{metric_label(metric)}" + (f", {_where_text(where)}" if where else "")
    if path is None:
        # a filtered plot is named by its filter, so that it does not replace the unfiltered one
        filters = "".join(f"-{_file_part(k)}={_file_part(str(v))}" for k, v in where.items())
        path = out / "plots" / f"{metric}-vs-{_file_part(x)}{'-' + _file_part(y) if y else ''}{filters}.png"
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    if y is None:
        fig = _lines(plt, rows, metric, x, others, title)
    else:
        if others:
            raise SweepError(f"a heat map of {x} and {y} needs the other parameters fixed; "
                             f"{', '.join(others)} vary: filter them with where (--where PARAM=VALUE)")
        fig = _heat_map(plt, rows, metric, x, y, title)
    return save(fig, path)


#: A numeric x whose values span this factor or more is drawn on a log axis.
LOG_AXIS_SPAN = 10.0


def _lines(plt, rows: list[dict], metric: str, x: str, others: list[str], title: str):
    """The metric against x, a line per value of the other varied parameters; points without x as levels."""
    fig, ax = plt.subplots(figsize=(7.0, 4.4), constrained_layout=True)
    xs_all = [r[x] for r in rows if r[x] is not None]
    numeric = all(isinstance(v, (int, float)) for v in xs_all)
    categories = list(dict.fromkeys(xs_all))
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(_key(r[n]) for n in others), []).append(r)
    for g_no, (key, members) in enumerate(groups.items()):
        label = ", ".join(f"{_short(n)} = {_fmt(members[0][n])}" for n in others) or None
        with_x = [r for r in members if r[x] is not None]
        color = f"C{g_no % 10}"
        if with_x:
            with_x.sort(key=lambda r: r[x] if numeric else categories.index(r[x]))
            xv = [r[x] if numeric else categories.index(r[x]) for r in with_x]
            ax.plot(xv, [r[metric] for r in with_x], "o-", color=color, label=label)
        for r in members:
            if r[x] is None:  # a point that does not have this parameter: a reference level
                ax.axhline(r[metric], color=color, ls="--", lw=1.2, label=f"{label or 'baseline'} (no {_short(x)})")
    if not numeric:
        ax.set_xticks(range(len(categories)), [str(c) for c in categories], rotation=20, ha="right")
    elif xs_all and min(xs_all) > 0 and max(xs_all) >= LOG_AXIS_SPAN * min(xs_all):
        ax.set_xscale("log")   # values a decade or more apart (impact speeds): on a linear axis they bunch up
    ax.set_xlabel(parameter_label(x))
    ax.set_ylabel(metric_label(metric))
    ax.grid(alpha=0.3)
    n_labels = sum(1 for line in ax.get_lines() if line.get_label() and not line.get_label().startswith("_"))
    if n_labels > 4:  # a long legend would hide the lines: beside the axes
        fig.set_figwidth(fig.get_figwidth() + 3.0)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    elif n_labels:
        ax.legend(fontsize=8, loc="best")
    ax.set_title(title, fontsize=10)
    return fig


#: A heat map of at most this many cells has each labelled with its value; above, the colours alone (at 100 x 100
#: the labels are unreadable and take 16 s to draw).
LABELLED_CELLS_AT_MOST = 144
#: A heat-map axis shows at most this many tick labels (every k-th value beyond).
TICKS_AT_MOST = 10


def _ticks(ax_set, values: list, rotation: float = 0) -> None:
    step = max(1, math.ceil(len(values) / TICKS_AT_MOST))
    positions = list(range(0, len(values), step))
    # four digits: a tick names a grid value, and a generated grid's values carry many (1.0101e-4)
    ax_set(positions, [f"{values[k]:.4g}" if isinstance(values[k], float) else _fmt(values[k]) for k in positions],
           **({"rotation": rotation, "ha": "right"} if rotation else {}))


def _heat_map(plt, rows: list[dict], metric: str, x: str, y: str, title: str):
    """The metric over the grid of x and y, each cell labelled with its value on grids of up to
    LABELLED_CELLS_AT_MOST cells."""
    import numpy as np

    rows = [r for r in rows if r[x] is not None and r[y] is not None]
    xs = _axis_values([r[x] for r in rows])
    ys = _axis_values([r[y] for r in rows])
    grid = np.full((len(ys), len(xs)), np.nan)
    column = {_key(v): k for k, v in enumerate(xs)}
    line = {_key(v): k for k, v in enumerate(ys)}
    for r in rows:
        grid[line[_key(r[y])], column[_key(r[x])]] = r[metric]
    fig, ax = plt.subplots(figsize=(7.0, 4.8), constrained_layout=True)
    im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis",
                   interpolation="nearest")
    if grid.size <= LABELLED_CELLS_AT_MOST:
        mean = np.nanmean(grid)
        for (i, j), v in np.ndenumerate(grid):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.4g}", ha="center", va="center", fontsize=8,
                        color="white" if v < mean else "black")
    _ticks(ax.set_xticks, xs, rotation=20 if not _all_numbers(xs) or len(xs) > 5 else 0)
    _ticks(ax.set_yticks, ys)
    ax.set_xlabel(parameter_label(x))
    ax.set_ylabel(parameter_label(y))
    fig.colorbar(im, ax=ax, label=metric_label(metric))
    ax.set_title(title, fontsize=10)
    return fig


def _matches(value: Any, wanted: str) -> bool:
    if value is None:
        return False
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        try:
            return math.isclose(float(value), float(wanted), rel_tol=1e-9)
        except ValueError:
            return False
    return str(value) == wanted


def _key(value: Any) -> Any:
    return canonical_json(value) if isinstance(value, (list, dict)) else value


def _axis_values(values: list) -> list:
    unique = list(dict.fromkeys(values))
    return sorted(unique) if _all_numbers(unique) else unique


def _all_numbers(values: list) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _fmt(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _short(path: str) -> str:
    if path.startswith("kinds.") and path.endswith(RADIUS_RATIO):
        return f"{path.split('.')[1]} radius / R1"
    return {"excitation.v0_bar": "V0_bar", "layout.segments": "layout"}.get(path, path)


def _where_text(where: Mapping[str, str]) -> str:
    return ", ".join(f"{_short(k)} = {v}" for k, v in where.items())


def _file_part(path: str) -> str:
    return safe_name(path.replace(".", "_"))
