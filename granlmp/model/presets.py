"""The paper's scenes and builders of scenes like them; a SCENE argument (a preset name or a TOML file)."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

from ..errors import SceneError, SettingsError
from .impact import Striker
from .drives import inline_drive_files
from .layouts import ChannelLayout, HexagonalLayout, ListedLayout, Segment, coupling_radius, inline_bead_file
from .materials import STEEL, BeadKind, Material
from .scene import Excitation, Scene, read_toml_file
from .settings import RunSettings

PAPER_R1_M = 0.0125
PAPER_V0_BAR = 1e-4


def chain_1d(n: int = 20, *, material: Material = STEEL, radius_m: float = PAPER_R1_M,
             v0_bar: float | None = PAPER_V0_BAR, v0_m_s: float | None = None,
             walls: tuple[str, ...] = ("right",), name: str = "chain-1d") -> Scene:
    """A single chain of ``n`` equal beads, first bead struck along +x."""
    return Scene(
        name=name, materials=(material,), kinds=(BeadKind("heavy", radius_m, material.name),),
        layout=ChannelLayout(segments=(Segment("heavy", n),), chains=1), walls=walls,
        excitation=_excitation(v0_bar, v0_m_s))


def channel(segments: Iterable, chains: int = 2, *, kinds: Iterable[BeadKind] | None = None,
            material: Material = STEEL, r1_m: float = PAPER_R1_M, struck_chain: int = 1,
            v0_bar: float | None = PAPER_V0_BAR, v0_m_s: float | None = None,
            walls: tuple[str, ...] = ("bottom", "top", "right"), name: str = "channel") -> Scene:
    """``chains`` parallel chains in a channel (SPEC sec. 5), the first bead of ``struck_chain`` struck along +x.

    ``segments`` holds :class:`Segment` objects or ``(kind, count, coupled)`` tuples, the same for every
    chain; or one such list per chain, from chain 1. Coupling beads fill the square gaps where
    neighbouring chains are both coupled. Kinds default to 'heavy' (R1), 'light' (R1 / 2) and 'coupling'
    ((sqrt(2) - 1) R1), all of ``material``.
    """
    def row(items):
        return tuple(s if isinstance(s, Segment) else Segment(*s) for s in items)
    items = list(segments)
    per_chain = bool(items) and all(isinstance(s, (list, tuple)) and s and not isinstance(s[0], str)
                                    and not isinstance(s, Segment) for s in items)
    segs = tuple(row(r) for r in items) if per_chain else row(items)
    rows = segs if per_chain else (segs,)
    if kinds is None:
        kinds = (BeadKind("heavy", r1_m, material.name),
                 BeadKind("light", 0.5 * r1_m, material.name),
                 BeadKind("coupling", coupling_radius(r1_m), material.name))
    kinds = tuple(kinds)
    coupled = any(s.coupled for r in rows for s in r)
    used = {s.kind for r in rows for s in r} | {"heavy"}
    if coupled:
        used.add("coupling")
    kinds = tuple(k for k in kinds if k.name in used)
    return Scene(
        name=name, materials=(material,), kinds=kinds, walls=walls,
        layout=ChannelLayout(segments=segs, chains=chains, coupling_kind="coupling" if coupled else None),
        excitation=_excitation(v0_bar, v0_m_s, struck_chain))


def two_chain(segments: Iterable[Segment | tuple], **kw) -> Scene:
    """Two identical chains (excited and absorbing) from a segment list: :func:`channel` with two chains."""
    kw.setdefault("name", "two-chain")
    return channel(segments, 2, **kw)


def paper_homogeneous(**kw) -> Scene:
    """The paper's homogeneous 2D system (Fig. 1): 2 x 20 heavy beads, 19 coupling beads."""
    return two_chain([("heavy", 20, True)], name="paper-homogeneous", **kw)


def paper_heterogeneous(**kw) -> Scene:
    """The paper's heterogeneous 2D system (Fig. 6, read as in SPEC): segments of
    7 heavy (coupled), 6 light, 5 heavy, 5 heavy (coupled) beads per chain."""
    return two_chain([("heavy", 7, True), ("light", 6, False), ("heavy", 5, False), ("heavy", 5, True)],
                     name="paper-heterogeneous", **kw)


def hexagonal_strip(rows: int = 5, beads: int | Iterable[int] = 20, *, material: Material = STEEL,
                    radius_m: float = PAPER_R1_M, struck_row: int | None = None, v0_bar: float | None = PAPER_V0_BAR,
                    v0_m_s: float | None = None, walls: tuple[str, ...] = ("bottom", "top", "right"),
                    intruders: Iterable = (), name: str = "hexagonal") -> Scene:
    """A close-packed strip of ``rows`` rows of ``beads`` equal beads each (SPEC sec. 5), the first bead of
    ``struck_row`` (default the middle row) struck along +x; ``intruders`` as (row, index, kind) tuples or
    :class:`~granlmp.model.layouts.Intruder`."""
    struck_row = (rows + 1) // 2 if struck_row is None else struck_row
    per_row = beads if isinstance(beads, int) else tuple(beads)
    return Scene(
        name=name, materials=(material,), kinds=(BeadKind("heavy", radius_m, material.name),), walls=walls,
        layout=HexagonalLayout(rows=rows, per_row=per_row, intruders=tuple(intruders)),
        excitation=_excitation(v0_bar, v0_m_s, struck_row))


def bead_list(beads: Iterable, *, kinds: Iterable[BeadKind], materials: Iterable[Material] = (STEEL,),
              reference_kind: str = "heavy", struck: tuple[int, int] = (1, 1), v0_bar: float | None = PAPER_V0_BAR,
              v0_m_s: float | None = None, direction: tuple[float, float] = (1.0, 0.0),
              walls: tuple[str, ...] = (), name: str = "beads") -> Scene:
    """Beads where a list puts them: (x_m, y_m, kind[, chain[, role]]) tuples, or tables of those keys;
    the bead ``struck`` = (chain, index) moves at V0 along ``direction``. Walls touch the list's extremes."""
    return Scene(name=name, materials=tuple(materials), kinds=tuple(kinds), walls=walls,
                 layout=ListedLayout(listed=tuple(beads), reference_kind=reference_kind),
                 excitation=Excitation(chain=struck[0], index=struck[1], v0_bar=None if v0_m_s is not None else v0_bar,
                                       v0_m_s=v0_m_s, direction=direction))


def with_striker(scene: Scene, kind: BeadKind | str, *, count: int = 1, gap_m: float = 0.0,
                 materials: Iterable[Material] = ()) -> Scene:
    """``scene`` with its struck bead hit by a free striker of ``count`` beads of ``kind`` (a BeadKind is
    added to the scene's kinds, with any new ``materials``) at V0, ``gap_m`` m before it."""
    kinds, mats = scene.kinds, scene.materials + tuple(m for m in materials if m not in scene.materials)
    if isinstance(kind, BeadKind):
        kinds = tuple(k for k in kinds if k.name != kind.name) + (kind,)
        kind = kind.name
    exc = scene.excitation
    if exc.also:
        raise SceneError("with_striker: the scene's impact sets further beads moving (also); a striker does not "
                         "go with them")
    return scene.with_changes(kinds=kinds, materials=mats, excitation=Excitation(
        chain=exc.chain, index=exc.index, v0_m_s=exc.v0_m_s, v0_bar=exc.v0_bar, direction=exc.direction,
        striker=Striker(kind, count, gap_m)))


def _excitation(v0_bar: float | None, v0_m_s: float | None, chain: int = 1) -> Excitation:
    if v0_m_s is not None:
        return Excitation(chain=chain, v0_m_s=v0_m_s)
    return Excitation(chain=chain, v0_bar=v0_bar)


PRESETS = {
    "paper-homogeneous": paper_homogeneous,
    "paper-heterogeneous": paper_heterogeneous,
    "chain-1d": chain_1d,
}


def preset(name: str) -> Scene:
    """One of the built-in scenes: see ``PRESETS``."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise SceneError(f"{name!r} is not a preset or an existing .toml file. "
                         f"Please choose one of: {', '.join(PRESETS)}") from None


def load(spec: str | Path) -> tuple[Scene, RunSettings | None]:
    """A scene from a preset name or a TOML file path, with the file's [run] settings if any."""
    path = Path(spec)
    if str(spec) in PRESETS:
        return preset(str(spec)), None
    if path.suffix == ".toml" or path.exists():
        data = read_toml_file(path)
        run = data.pop("run", None)
        try:
            data = inline_drive_files(inline_bead_file(data, path.parent), path.parent)
            scene = Scene.from_dict(data)
            settings = RunSettings.from_dict(run) if run is not None else None
        except (SceneError, SettingsError) as exc:
            raise type(exc)(f"{path}: {exc}") from None
        except TypeError as exc:  # e.g. a table where a value was expected
            raise SceneError(f"{path}: {exc}") from None
        return scene, settings
    return preset(str(spec)), None
