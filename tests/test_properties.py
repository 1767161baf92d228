"""Bad input, tried systematically: property-based tests over scene files and CLI arguments.

The property: whatever the file or the flags, `granlmp deck` either writes a
complete deck (exit 0) or prints one line `granlmp: error: ...` and exits
with status 2, leaving no output directory; never a traceback. Scene files
are the paper's heterogeneous scene with one to three leaves replaced by
hostile values (NaN, inf, zero, negative, huge, wrong types), removed, or
joined by unknown keys. `deck` exercises the whole validation (scene, contact
network, settings, rendering) without running LAMMPS, so many examples fit in
seconds; the run commands share that validation (tests/test_bad_input.py
checks them on hand-picked cases with real LAMMPS).

Bead positions are derived from the layout, so "beads outside the walls" can
only arise from kinds too large for the channel; they and overlapping beads
are among the generated cases (radius mutations).
"""

from __future__ import annotations

import contextlib
import copy
import io
import re
import math
import tempfile
from pathlib import Path

import tomli_w
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from granlmp import paper_heterogeneous
from granlmp.cli import main

BASE = paper_heterogeneous().to_dict()
SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def leaf_paths(d, prefix=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from leaf_paths(v, prefix + (k,))
    elif isinstance(d, list) and d and isinstance(d[0], dict):
        for i, v in enumerate(d):
            yield from leaf_paths(v, prefix + (i,))
    else:
        yield prefix


PATHS = sorted(leaf_paths(BASE), key=str)
TABLES = sorted({p[:-1] for p in PATHS if p[:-1] and isinstance(p[-2], str)} | {()}, key=str)

hostile_numbers = st.one_of(
    st.sampled_from([0, -1, 0.0, -0.0, -1e-300, 1e-300, 1e300, math.nan, math.inf, -math.inf, 193e6, 1e30]),
    st.floats(allow_nan=True, allow_infinity=True),
    # counts: small ones are built; huge ones must be refused before anything is built
    st.integers(-5, 3000), st.integers(10**8, 10**30),
)
hostile_values = st.one_of(
    hostile_numbers,
    st.text(max_size=6), st.booleans(),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


def set_path(d, path, value):
    for key in path[:-1]:
        d = d[key]
    d[path[-1]] = value


def delete_path(d, path):
    for key in path[:-1]:
        d = d[key]
    del d[path[-1]]


@st.composite
def mutated_scenes(draw):
    scene = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 3))):
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown"]))
        try:
            if action == "replace":
                set_path(scene, draw(st.sampled_from(PATHS)), draw(hostile_values))
            elif action == "delete":
                delete_path(scene, draw(st.sampled_from(PATHS)))
            else:
                table = draw(st.sampled_from(TABLES))
                target = scene
                for key in table:
                    target = target[key]
                if isinstance(target, dict):
                    target[draw(st.sampled_from(["colour", "radius", "V0", "Youngs", "extra_key"]))] = 1.0
        except (KeyError, IndexError, TypeError):
            pass  # an earlier mutation removed or retyped the parent: the scene is hostile enough
    return scene


def run_cli(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(args)
        except SystemExit as exc:  # argparse usage errors
            rc = exc.code
    return rc, err.getvalue()


def assert_clean_outcome(rc, stderr, out: Path):
    assert "Traceback" not in stderr
    errors = [line for line in stderr.splitlines() if line.startswith("granlmp")]
    if rc == 0:
        assert (out / "in.granlmp").is_file() and (out / "data.granlmp").is_file()
        assert not any("error" in line for line in errors)
    else:
        assert rc == 2, f"exit status {rc}: {stderr}"
        lines = [line for line in stderr.splitlines() if line.strip()]
        non_warning = [line for line in lines if not line.startswith("granlmp: warning:")]
        assert len(non_warning) == 1, stderr
        # granlmp's own one-line error, or argparse's for a bad flag ("granlmp deck: error: ...")
        assert re.match(r"granlmp( deck)?: error: \S", non_warning[0]), non_warning[0]
        assert not out.exists(), "a failed command left its output directory"
        assert not list(out.parent.glob(f".{out.name}.tmp-*")), "a failed command left a temporary directory"


def toml_text(scene: dict) -> str | None:
    try:
        return tomli_w.dumps(scene)
    except (TypeError, ValueError):
        return None   # a value TOML cannot hold (e.g. a mixed-type list): not a file a user could write


@SETTINGS
@given(mutated_scenes())
def test_any_scene_file_gives_a_deck_or_one_line_error(scene):
    text = toml_text(scene)
    if text is None:
        event("not TOML")
        return
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scene.toml"
        path.write_text(text, encoding="utf-8")
        out = Path(tmp) / "deck"
        rc, stderr = run_cli(["deck", str(path), "--out", str(out)])
        event(f"exit {rc}")
        assert_clean_outcome(rc, stderr, out)


flag_values = st.one_of(
    st.sampled_from(["0", "-1", "nan", "inf", "-inf", "1e308", "1e-308", "abc", "", "0x10", "1e9", "5"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)


@SETTINGS
@given(dt=st.none() | flag_values, tau_end=st.none() | flag_values, frame=st.none() | flag_values,
       preset=st.sampled_from(["paper-homogeneous", "chain-1d", "no-such-preset"]))
@example(dt="1e-308", tau_end="1e-308", frame=None, preset="paper-homogeneous")   # dt in s underflows
@example(dt=None, tau_end=None, frame="1e308", preset="paper-homogeneous")        # frame / dt overflows
def test_any_run_flags_give_a_deck_or_one_line_error(dt, tau_end, frame, preset):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "deck"
        args = ["deck", preset, "--out", str(out)]
        for flag, value in (("--dt", dt), ("--tau-end", tau_end), ("--frame-every", frame)):
            if value is not None:
                args.append(f"{flag}={value}")
        rc, stderr = run_cli(args)
        event(f"exit {rc}")
        assert_clean_outcome(rc, stderr, out)


def test_unknown_keys_are_listed_with_the_valid_ones(tmp_path):
    scene = copy.deepcopy(BASE)
    scene["kinds"]["heavy"]["radius_mm"] = 12.5
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(scene), encoding="utf-8")
    rc, stderr = run_cli(["deck", str(path), "--out", str(tmp_path / "o")])
    assert rc == 2 and "radius_mm" in stderr and "radius_m" in stderr


def test_youngs_modulus_in_mpa_warns_with_the_papers_typo(tmp_path):
    scene = copy.deepcopy(BASE)
    scene["materials"]["steel"]["youngs_modulus_pa"] = 193e6
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(scene), encoding="utf-8")
    rc, stderr = run_cli(["deck", str(path), "--out", str(tmp_path / "o")])
    assert rc == 0
    assert "granlmp: warning:" in stderr and "193 MPa" in stderr and "193e9 Pa" in stderr
    assert len(stderr.strip().splitlines()) == 1


def test_radius_in_mm_warns(tmp_path):
    scene = copy.deepcopy(BASE)
    for kind in scene["kinds"].values():
        kind["radius_m"] *= 1000.0
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(scene), encoding="utf-8")
    rc, stderr = run_cli(["deck", str(path), "--out", str(tmp_path / "o")])
    assert rc == 0 and "was it given in mm?" in stderr


def test_empty_and_one_bead_scenes(tmp_path):
    from granlmp import chain_1d

    one = chain_1d(n=1).to_dict()
    path = tmp_path / "one.toml"
    path.write_text(tomli_w.dumps(one), encoding="utf-8")
    rc, stderr = run_cli(["deck", str(path), "--out", str(tmp_path / "one")])
    assert rc == 0, stderr       # one bead against the right wall is a valid (Hertz two-body) problem
    one["layout"]["segments"] = []
    path.write_text(tomli_w.dumps(one), encoding="utf-8")
    rc, stderr = run_cli(["deck", str(path), "--out", str(tmp_path / "empty")])
    assert rc == 2 and "at least one segment" in stderr


def test_impacts_beyond_hertz_are_refused_or_warned(tmp_path):
    # MAX_V0_BAR = 0.3 (largest overlap ~ R1 / 3) refuses, WARN_V0_BAR = 0.03 warns (the overlap goes as
    # V0_bar^(4/5): 2.3e-2 R1 at 1e-2, validation/STABILITY.md), granlmp/model/scene.py; 0.05 and 1e-2 straddle
    # the warning. 7.7e150 came from the property tests (commit 2e7aa1e): V0 = 1.3e154 m/s, whose square
    # (1.78e308) is at the edge of double overflow; it must get the same refusal, not a crash
    scene = copy.deepcopy(BASE)
    for v0_bar, rc_expected, text in ((7.7e150, 2, "small-strain contact law"), (0.3, 2, "not below 0.3"),
                                      (0.05, 0, "beyond the small strains"), (1e-2, 0, None)):
        scene["excitation"]["v0_bar"] = v0_bar
        path = tmp_path / "s.toml"
        path.write_text(tomli_w.dumps(scene), encoding="utf-8")
        out = tmp_path / f"o-{v0_bar:g}"
        rc, stderr = run_cli(["deck", str(path), "--out", str(out)])
        assert rc == rc_expected, stderr
        assert (text in stderr) if text else stderr == ""


def test_materials_no_bead_can_be_made_of_are_refused(tmp_path):
    # outside POSSIBLE_DENSITY_KG_M3 = (1e-3, 1e6) and POSSIBLE_E_PA = (1, 1e15) (granlmp/model/validate.py).
    # At 4.76e136 kg/m^3 the contact time's m*^2 / (R* E*^2 V0) overflows a double (computed: inf), at E = 1e300 Pa
    # E*^2 does: both must be refused by the range check, before any arithmetic
    for key, value in (("density_kg_m3", 4.76e136), ("youngs_modulus_pa", 1e300), ("density_kg_m3", 1e-10)):
        scene = copy.deepcopy(BASE)
        scene["materials"]["steel"][key] = value
        path = tmp_path / "s.toml"
        path.write_text(tomli_w.dumps(scene), encoding="utf-8")
        rc, stderr = run_cli(["deck", str(path), "--out", str(tmp_path / "o")])
        assert rc == 2 and "outside what any bead can be" in stderr, stderr
