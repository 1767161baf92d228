"""Bad input to the ``granlmp`` CLI: one line on stderr, exit status 2, no
traceback, and nothing written.

Every case runs the CLI as a real subprocess (``python -m granlmp.cli``) in
``tmp_path``. All bad-input cases must be refused before LAMMPS runs; the
only run that could reach LAMMPS is capped at --tau-end 1.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import granlmp
from granlmp.model import PRESETS

OUT = "out"
TIMEOUT_S = 120


# --------------------------------------------------------------------------- helpers

def run_cli(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granlmp.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=TIMEOUT_S)


def run_code(cwd: Path, code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd,
                          capture_output=True, text=True, timeout=TIMEOUT_S)


def assert_one_line_error(proc: subprocess.CompletedProcess) -> str:
    """Exit 2, exactly one non-empty line on stderr, no traceback; return that line."""
    detail = f"rc={proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
    assert proc.returncode == 2, detail
    assert "Traceback" not in proc.stderr, detail
    assert "Traceback" not in proc.stdout, detail
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, detail
    assert proc.stderr.endswith("\n"), detail
    assert lines[0].strip(), detail
    # "granlmp: error: ..." from the package, "granlmp run: error: ..." from argparse
    assert lines[0].startswith("granlmp") and ": error: " in lines[0], detail
    return lines[0]


def assert_nothing_written(parent: Path, out: str = OUT, allowed: set[str] = frozenset()) -> None:
    """No ``out`` directory, no ``.out.tmp-*`` / ``.out.old-*`` / ``out.failed`` left,
    nothing in ``parent`` but ``allowed``."""
    assert not (parent / out).exists(), f"{out} was created"
    assert not (parent / f"{out}.failed").exists(), f"{out}.failed was created"
    stray = sorted(p.name for p in parent.glob(f".{out}.*"))
    assert not stray, f"stray temporary directories: {stray}"
    extra = sorted({p.name for p in parent.iterdir()} - set(allowed))
    assert not extra, f"unexpected files written: {extra}"


def base_toml(preset: str = "paper-homogeneous") -> str:
    return granlmp.preset(preset).to_toml()


def replace_once(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in the base TOML"
    return text.replace(old, new)


def write_scene(tmp_path: Path, text: str, name: str = "scene.toml") -> str:
    (tmp_path / name).write_text(text, encoding="utf-8")
    return name


def check_refused(tmp_path: Path, command: str, scene: str, *extra: str) -> str:
    """Run ``granlmp COMMAND SCENE --out out ...`` expecting a one-line refusal, nothing written."""
    before = {p.name for p in tmp_path.iterdir()}
    args = [command, scene, "--out", OUT, *extra]
    if command == "run" and "--tau-end" not in extra:
        args += ["--tau-end", "1"]  # should never run; if it did, keep it short
    line = assert_one_line_error(run_cli(tmp_path, *args))
    assert_nothing_written(tmp_path, allowed=before)
    return line


COMMANDS = ["run", "deck"]

# sanity of the base TOML the cases edit
R1 = granlmp.preset("paper-homogeneous").r1_m
COUPLING_RADIUS_TEXT = f"radius_m = {granlmp.preset('paper-homogeneous').kind('coupling').radius_m!r}"
HEAVY_RADIUS_TEXT = f"radius_m = {R1!r}"


# --------------------------------------------------------------------------- scene names and TOML syntax

@pytest.mark.parametrize("command", COMMANDS)
def test_unknown_preset(tmp_path, command):
    line = check_refused(tmp_path, command, "no-such-preset")
    assert "no-such-preset" in line
    for name in PRESETS:
        assert name in line, f"valid preset {name!r} not listed in: {line}"


@pytest.mark.parametrize("command", COMMANDS)
def test_missing_toml_file(tmp_path, command):
    line = check_refused(tmp_path, command, "does-not-exist.toml")
    assert "does-not-exist.toml" in line


@pytest.mark.parametrize("command", COMMANDS)
def test_invalid_toml_syntax(tmp_path, command):
    text = replace_once(base_toml(), "chains = 2", "chains = = 2")
    scene = write_scene(tmp_path, text)
    line = check_refused(tmp_path, command, scene)
    assert "not valid TOML" in line
    assert scene in line


@pytest.mark.parametrize("command", COMMANDS)
def test_invalid_toml_unterminated_string(tmp_path, command):
    text = replace_once(base_toml(), 'name = "paper-homogeneous"', 'name = "paper-homogeneous')
    line = check_refused(tmp_path, command, write_scene(tmp_path, text))
    assert "not valid TOML" in line


# --------------------------------------------------------------------------- keys

def _without_excitation(text: str) -> str:
    return replace_once(text, "[excitation]\nchain = 1\nindex = 1\nv0_bar = 0.0001\n", "")


MISSING_KEY_CASES = {
    "no-excitation-table": (_without_excitation, "excitation"),
    "no-name": (lambda t: replace_once(t, 'name = "paper-homogeneous"\n', ""), "name"),
    "no-segments": (lambda t: replace_once(
        t, 'segments = [\n    { kind = "heavy", count = 20, coupled = true },\n]\n', ""), "segments"),
    "no-radius": (lambda t: replace_once(t, HEAVY_RADIUS_TEXT + "\n", ""), "radius_m"),
    "no-poisson": (lambda t: replace_once(t, "poisson_ratio = 0.3\n", ""), "poisson_ratio"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", sorted(MISSING_KEY_CASES))
def test_missing_required_key(tmp_path, command, case):
    edit, key = MISSING_KEY_CASES[case]
    line = check_refused(tmp_path, command, write_scene(tmp_path, edit(base_toml())))
    assert "missing key" in line
    assert key in line


UNKNOWN_KEY_CASES = {
    # where the unknown key goes, and valid keys the message must list
    "top-level": ("[layout]\n", "colour = \"red\"\n\n[layout]\n", "colour",
                  ["name", "layout", "excitation", "materials", "kinds", "walls", "run"]),
    "excitation": ("[excitation]\n", "[excitation]\nspeed = 3.0\n", "speed",
                   ["chain", "index", "v0_m_s", "v0_bar"]),
    "material": ("poisson_ratio = 0.3\n", "poisson_ratio = 0.3\nhardness = 1.0\n", "hardness",
                 ["youngs_modulus_pa", "poisson_ratio", "density_kg_m3"]),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", sorted(UNKNOWN_KEY_CASES))
def test_unknown_key(tmp_path, command, case):
    old, new, key, valid = UNKNOWN_KEY_CASES[case]
    line = check_refused(tmp_path, command, write_scene(tmp_path, replace_once(base_toml(), old, new)))
    assert key in line
    assert "not a valid key" in line
    for v in valid:
        assert v in line, f"valid key {v!r} not listed in: {line}"


def test_unknown_key_in_run_table(tmp_path):
    text = base_toml() + "\n[run]\ntau_end = 1.0\nsteps = 10\n"
    line = check_refused(tmp_path, "run", write_scene(tmp_path, text))
    assert "steps" in line
    for v in ("dt_tau", "tau_end", "frame_every_tau"):
        assert v in line


# --------------------------------------------------------------------------- geometry and materials

@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("factor", [1.01, 1.5])
def test_overlapping_coupling_beads(tmp_path, command, factor):
    radius = factor * (math.sqrt(2.0) - 1.0) * R1
    text = replace_once(base_toml(), COUPLING_RADIUS_TEXT, f"radius_m = {radius!r}")
    line = check_refused(tmp_path, command, write_scene(tmp_path, text))
    assert "overlap" in line


def test_coupling_radius_exactly_touching_is_accepted(tmp_path):
    """Control for the overlap case: the preset's own coupling radius renders fine."""
    scene = write_scene(tmp_path, base_toml())
    proc = run_cli(tmp_path, "deck", scene, "--out", OUT)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / OUT / "in.granlmp").is_file()


RADIUS_CASES = {
    "heavy-negative": (HEAVY_RADIUS_TEXT, "radius_m = -0.0125"),
    "heavy-zero": (HEAVY_RADIUS_TEXT, "radius_m = 0.0"),
    "heavy-zero-int": (HEAVY_RADIUS_TEXT, "radius_m = 0"),
    "coupling-negative": (COUPLING_RADIUS_TEXT, "radius_m = -0.005"),
    "coupling-zero": (COUPLING_RADIUS_TEXT, "radius_m = 0.0"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", sorted(RADIUS_CASES))
def test_non_positive_radius(tmp_path, command, case):
    old, new = RADIUS_CASES[case]
    line = check_refused(tmp_path, command, write_scene(tmp_path, replace_once(base_toml(), old, new)))
    assert "radius_m" in line
    assert "> 0" in line


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("nu", ["0.5", "-1.0", "0.7", "-1", "-3.0"])
def test_poisson_ratio_outside_range(tmp_path, command, nu):
    text = replace_once(base_toml(), "poisson_ratio = 0.3", f"poisson_ratio = {nu}")
    line = check_refused(tmp_path, command, write_scene(tmp_path, text))
    assert "poisson_ratio" in line
    assert "(-1, 0.5)" in line


NONFINITE_CASES = {
    "radius-nan": (HEAVY_RADIUS_TEXT, "radius_m = nan", "radius_m"),
    "radius-inf": (HEAVY_RADIUS_TEXT, "radius_m = inf", "radius_m"),
    "coupling-radius-nan": (COUPLING_RADIUS_TEXT, "radius_m = nan", "radius_m"),
    "poisson-nan": ("poisson_ratio = 0.3", "poisson_ratio = nan", "poisson_ratio"),
    "poisson-minus-inf": ("poisson_ratio = 0.3", "poisson_ratio = -inf", "poisson_ratio"),
    "youngs-inf": ("youngs_modulus_pa = 193000000000.0", "youngs_modulus_pa = +inf", "youngs_modulus_pa"),
    "youngs-nan": ("youngs_modulus_pa = 193000000000.0", "youngs_modulus_pa = nan", "youngs_modulus_pa"),
    "density-nan": ("density_kg_m3 = 7930.0", "density_kg_m3 = -nan", "density_kg_m3"),
    "v0-bar-inf": ("v0_bar = 0.0001", "v0_bar = inf", "v0_bar"),
    "v0-bar-nan": ("v0_bar = 0.0001", "v0_bar = nan", "v0_bar"),
    "v0-m-s-nan": ("v0_bar = 0.0001", "v0_m_s = nan", "v0_m_s"),
    "chains-nan": ("chains = 2", "chains = nan", "chains"),
    "count-inf": ("count = 20", "count = inf", "count"),
    "index-nan": ("index = 1", "index = nan", "index"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", sorted(NONFINITE_CASES))
def test_nan_and_inf_in_toml(tmp_path, command, case):
    old, new, field = NONFINITE_CASES[case]
    line = check_refused(tmp_path, command, write_scene(tmp_path, replace_once(base_toml(), old, new)))
    assert field in line


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
@pytest.mark.parametrize("field", ["dt_tau", "tau_end", "frame_every_tau"])
def test_nan_and_inf_in_run_table(tmp_path, command, field, value):
    text = base_toml() + f"\n[run]\n{field} = {value}\n"
    line = check_refused(tmp_path, command, write_scene(tmp_path, text))
    assert field in line
    assert "finite" in line


# --------------------------------------------------------------------------- run settings on the command line

DT_CASES = [
    (["--dt", "0"], "--dt"),
    (["--dt", "-0.01"], "--dt"),
    (["--dt", "nan"], "--dt"),
    (["--dt", "inf"], "--dt"),
    (["--tau-end", "0"], "--tau-end"),
    (["--tau-end", "-5"], "--tau-end"),
    (["--tau-end", "nan"], "--tau-end"),
    (["--frame-every", "0"], "--frame-every"),
    (["--frame-every", "-1"], "--frame-every"),
    (["--dt", "abc"], "--dt"),
    (["--tau-end", "0.001", "--dt", "0.01"], "--tau-end (0.001) must be at least one timestep --dt"),
]


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("flags,mentions", DT_CASES, ids=[" ".join(f) for f, _ in DT_CASES])
def test_bad_run_settings_on_command_line(tmp_path, command, flags, mentions):
    extra = list(flags)
    if command == "run" and "--tau-end" not in extra:
        extra += ["--tau-end", "1"]
    line = check_refused(tmp_path, command, "chain-1d", *extra)
    assert mentions in line


def test_bad_dt_override_of_toml_run_table(tmp_path):
    """A valid [run] table in the file, a bad --dt on the command line."""
    text = base_toml("chain-1d") + "\n[run]\ndt_tau = 0.01\ntau_end = 1.0\nframe_every_tau = 0.5\n"
    line = check_refused(tmp_path, "run", write_scene(tmp_path, text), "--dt", "-0.01", "--tau-end", "1")
    assert "--dt" in line


# --------------------------------------------------------------------------- excitation

EXCITATION_CASES = {
    "chain1-index99-two-chain": ("paper-homogeneous", "index = 1", "index = 99"),
    "chain1-index99-one-chain": ("chain-1d", "index = 1", "index = 99"),
    "chain2-in-one-chain": ("chain-1d", "chain = 1\n", "chain = 2\n"),
    "chain3-in-two-chain": ("paper-homogeneous", "chain = 1\n", "chain = 3\n"),
    "index0": ("chain-1d", "index = 1", "index = 0"),
    "chain0": ("chain-1d", "chain = 1\n", "chain = 0\n"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", sorted(EXCITATION_CASES))
def test_excitation_naming_no_bead(tmp_path, command, case):
    preset, old, new = EXCITATION_CASES[case]
    line = check_refused(tmp_path, command, write_scene(tmp_path, replace_once(base_toml(preset), old, new)))
    assert "excitation" in line


# --------------------------------------------------------------------------- output directory in the way

@pytest.mark.parametrize("command", COMMANDS)
def test_existing_output_directory_without_force(tmp_path, command):
    out = tmp_path / OUT
    out.mkdir()
    marker = out / "marker.txt"
    marker.write_text("keep me\n", encoding="utf-8")
    mtime = marker.stat().st_mtime_ns
    args = [command, "chain-1d", "--out", OUT] + (["--tau-end", "1"] if command == "run" else [])
    line = assert_one_line_error(run_cli(tmp_path, *args))
    assert "already exists" in line
    assert "--force" in line
    assert sorted(p.name for p in out.iterdir()) == ["marker.txt"]
    assert marker.read_text(encoding="utf-8") == "keep me\n"
    assert marker.stat().st_mtime_ns == mtime
    assert sorted(p.name for p in tmp_path.iterdir()) == [OUT]


@pytest.mark.parametrize("command", COMMANDS)
def test_output_path_is_a_file(tmp_path, command):
    (tmp_path / OUT).write_text("a file\n", encoding="utf-8")
    args = [command, "chain-1d", "--out", OUT] + (["--tau-end", "1"] if command == "run" else [])
    assert_one_line_error(run_cli(tmp_path, *args))
    assert (tmp_path / OUT).read_text(encoding="utf-8") == "a file\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [OUT]


# --------------------------------------------------------------------------- LAMMPS missing

@pytest.fixture
def without_lammps(tmp_path_factory):
    """An environment in which `import lammps` fails, in granlmp and in its LAMMPS worker process alike."""
    fake = tmp_path_factory.mktemp("no-lammps")
    (fake / "lammps").mkdir()
    (fake / "lammps" / "__init__.py").write_text("raise ImportError('no module named lammps (simulated)')\n")
    return {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(fake), os.environ.get("PYTHONPATH")]))}


@pytest.mark.parametrize("flags", [["--tau-end", "100", "--frame-every", "0.01"], ["--tau-end", "1"]],
                         ids=["worker", "in-process"])
def test_lammps_not_importable(tmp_path, without_lammps, flags):
    from granlmp.engines.lammps.engine import dump_numbers_at_most, use_worker
    from granlmp.model import RunSettings

    settings = RunSettings(tau_end=float(flags[1]), **({"frame_every_tau": float(flags[3])} if len(flags) > 2 else {}))
    # 10001 frames x 59 beads x (5 motion columns + 3 wall columns) = 4.7e6 >= WORKER_MIN_NUMBERS = 4e6
    # (granlmp/engines/lammps/engine.py); --tau-end 1 (3 frames, 1416 numbers) is far below
    assert use_worker(dump_numbers_at_most(granlmp.preset("paper-homogeneous"), settings)) == (len(flags) > 2)
    code = ("import sys; from granlmp.cli import main; "
            f"sys.exit(main(['run', 'paper-homogeneous', '--out', 'x', *{flags!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=without_lammps,
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    line = assert_one_line_error(proc)
    assert "LAMMPS" in line
    assert "pip install" in line and "lammps" in line.split("pip install", 1)[1]
    assert not (tmp_path / "x").exists()
    assert list(tmp_path.iterdir()) == []


def test_lammps_not_importable_default_out(tmp_path, without_lammps):
    """Without --out the run would go to runs/chain-1d: that must not appear either."""
    code = "import sys; from granlmp.cli import main; sys.exit(main(['run', 'chain-1d', '--tau-end', '1']))"
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=without_lammps,
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    line = assert_one_line_error(proc)
    assert "LAMMPS" in line
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- argparse errors are one line too

@pytest.mark.parametrize("args", [
    ["deck", "chain-1d"],                  # --out is required for deck
    ["frobnicate"],                        # unknown command
    [],                                    # no command
    ["run", "chain-1d", "--bogus"],        # unknown option
])
def test_usage_errors_are_one_line(tmp_path, args):
    proc = run_cli(tmp_path, *args)
    detail = f"rc={proc.returncode}\nstderr:\n{proc.stderr}"
    assert proc.returncode == 2, detail
    assert "Traceback" not in proc.stderr, detail
    assert len(proc.stderr.splitlines()) == 1, detail
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- the positive case

def test_deck_writes_and_force_replaces(tmp_path):
    proc = run_cli(tmp_path, "deck", "chain-1d", "--out", "d")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    d = tmp_path / "d"
    assert (d / "in.granlmp").is_file()
    assert (d / "data.granlmp").is_file()
    assert (d / "in.granlmp").read_text(encoding="utf-8").strip()
    assert (d / "data.granlmp").read_text(encoding="utf-8").strip()
    first = (d / "in.granlmp").read_text(encoding="utf-8")

    # without --force: refused, unchanged
    assert_one_line_error(run_cli(tmp_path, "deck", "chain-1d", "--out", "d"))
    assert (d / "in.granlmp").read_text(encoding="utf-8") == first

    # with --force: replaced, and nothing stray beside it
    (d / "marker.txt").write_text("old run\n", encoding="utf-8")
    proc = run_cli(tmp_path, "deck", "chain-1d", "--out", "d", "--force")
    assert proc.returncode == 0, proc.stderr
    assert (d / "in.granlmp").is_file()
    assert (d / "data.granlmp").is_file()
    assert not (d / "marker.txt").exists(), "--force kept a file of the old directory"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


# --------------------------------------------------------------------------- derived quantities, paths, long chains

OVERFLOW_CASES = {
    # finite inputs whose derived quantities overflow; the validators only check the inputs
    "radius-1e308": (HEAVY_RADIUS_TEXT, "radius_m = 1e308"),       # zeta overflows
    "density-1e308": ("density_kg_m3 = 7930.0", "density_kg_m3 = 1e308"),  # sqrt(zeta) underflows to 0
    "youngs-1e308": ("youngs_modulus_pa = 193000000000.0", "youngs_modulus_pa = 1e308"),  # E* = nan
    "v0-bar-1e308": ("v0_bar = 0.0001", "v0_bar = 1e308"),  # V0 = inf
}


@pytest.mark.parametrize("case", sorted(OVERFLOW_CASES))
def test_finite_values_that_overflow(tmp_path, case):
    """Finite inputs whose derived scales are not: refused like any other bad number."""
    old, new = OVERFLOW_CASES[case]
    check_refused(tmp_path, "deck", write_scene(tmp_path, replace_once(base_toml(), old, new)))


def test_output_parent_is_a_file(tmp_path):
    (tmp_path / "afile").write_text("x\n", encoding="utf-8")
    assert_one_line_error(run_cli(tmp_path, "deck", "chain-1d", "--out", "afile/d"))
    assert (tmp_path / "afile").read_text(encoding="utf-8") == "x\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_long_valid_chain_is_accepted(tmp_path):
    """Bead positions and the right wall come from one running sum: no rounding gap, however long the chain."""
    text = replace_once(base_toml("chain-1d"), "count = 20", "count = 6000")
    proc = run_cli(tmp_path, "deck", write_scene(tmp_path, text), "--out", OUT)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / OUT / "in.granlmp").is_file()


@pytest.mark.parametrize("old, new", [
    ("count = 20", "count = 100000000000"),  # far too many beads: refused, not built
    ("chains = 2", "chains = 1000000000000"),  # as many chains: refused before any is walked (the property tests)
    ('names = [\n    "bottom",', 'names = [\n    ["bottom"],'),  # a nested wall list
])
def test_absurd_scenes_are_refused_quickly(tmp_path, old, new):
    check_refused(tmp_path, "deck", write_scene(tmp_path, replace_once(base_toml(), old, new)))


def test_run_lengths_beyond_lammps_are_refused(tmp_path):
    check_refused(tmp_path, "deck", "chain-1d", "--dt", "1e-300")


def test_frame_interval_longer_than_the_run_gives_first_and_last_frame(tmp_path):
    proc = run_cli(tmp_path, "deck", "chain-1d", "--out", OUT, "--tau-end", "2", "--frame-every", "1e300",
                   "--dt", "0.01")
    assert proc.returncode == 0, proc.stderr
    deck = (tmp_path / OUT / "in.granlmp").read_text(encoding="utf-8")
    # tau_end 2 / dt_tau 0.01 = 200 steps; an interval longer than the run is clamped to it: frames at
    # steps 0 and 200
    assert "dump            frames all custom 200 " in deck and "variable        nsteps index 200" in deck


def test_debug_after_the_subcommand_shows_the_traceback(tmp_path):
    proc = run_cli(tmp_path, "deck", "no-such-preset", "--out", OUT, "--debug")
    assert proc.returncode != 0 and "Traceback" in proc.stderr and "SceneError" in proc.stderr


# --------------------------------------------------------------------------- each command in its own words

@pytest.mark.parametrize("name", ["tol", "my dt_tau = 3", "n_ranks (old)"])
def test_what_the_user_typed_is_never_rewritten(tmp_path, name):
    """A path holding a library name (tol, dt_tau) is named as typed, not as a flag."""
    (tmp_path / name).mkdir()
    line = assert_one_line_error(run_cli(tmp_path, "run", "chain-1d", "--out", name, "--tau-end", "1"))
    assert f"output directory {name} already exists" in line and "--force replaces it" in line


def test_each_command_names_only_its_own_flags(tmp_path):
    from granlmp.cli import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    names = {c: commands[c].get_default("vocabulary").names for c in ("deck", "run", "reference", "bench", "sweep")}
    assert "tol" not in names["deck"] and "n_ranks" not in names["deck"] and names["run"]["tol"] == "--tol"
    assert names["reference"]["tol"] == "--tol" and names["reference"]["rtol"] == "--rtol"
    assert names["bench"]["lammps_dt_tau"] == "--lammps-dt" and names["sweep"] == {"jobs": "--jobs"}
    # RK4 at 5 tau (0.69 of the 7.27 tau contact time, stable to tau 20) drifts 2e-1: a smaller --dt is the remedy
    # (--tol would not go with the --dt given)
    proc = run_cli(tmp_path, "reference", "paper-homogeneous", "--method", "rk4", "--dt", "5", "--tau-end", "20",
                   "--out", OUT)
    assert proc.returncode == 0, proc.stderr
    assert "a smaller --dt fixes it" in proc.stderr and "tol" not in proc.stderr
    (tmp_path / "bench").mkdir()
    line = check_refused(tmp_path / "bench", "bench", "chain-1d", "--lammps-dt=-1")
    assert line.startswith("granlmp: error: --lammps-dt must")


def test_output_to_a_closed_pipe_is_no_traceback(tmp_path):
    """granlmp scenes | head -1: the reader has gone when granlmp writes; it stops quietly (141: a SIGPIPE exit)."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    proc = subprocess.run([sys.executable, "-m", "granlmp.cli", "scenes"], stdout=write_end, stderr=subprocess.PIPE,
                          cwd=tmp_path, text=True, timeout=TIMEOUT_S)
    os.close(write_end)
    assert proc.returncode == 141 and proc.stderr == ""


# --------------------------------------------------------------------------- runs too big to hold or count

@pytest.mark.parametrize("command", ["run", "reference"])
def test_a_series_too_big_for_memory_is_refused_before_it_runs(tmp_path, command):
    """1e9 tau in frames of 0.01 tau: 1e11 frames x 59 beads x (9 + contacts) doubles is about 5e5 GB, far more
    than any machine this runs on; refused at once, in the command's flags, with nothing written."""
    line = check_refused(tmp_path, command, "paper-homogeneous", "--tau-end", "1e9", "--frame-every", "0.01")
    assert "GB of memory" in line and "--frame-every" in line and "--tau-end" in line


def test_steps_that_cannot_be_counted_are_refused(tmp_path):
    line = check_refused(tmp_path, "deck", "paper-homogeneous", "--tau-end", "1e308", "--dt", "1e-9")
    assert "--tau-end" in line and "than can be counted" in line
    line = check_refused(tmp_path, "deck", "paper-homogeneous", "--tau-end", "1e12", "--dt", "0.01")
    # LAMMPS runs at most 2^31 - 1 steps in one run command
    assert "more than LAMMPS runs at once (2147483647)" in line


# --------------------------------------------------------------------------- the general systems' tables

def _extended(preset: str, extra: str) -> str:
    return base_toml(preset) + "\n" + extra


GENERAL_CASES = {
    # (scene text, what the line must say)
    "restitution-above-1": (_extended("chain-1d", '[[damping]]\nmaterials = ["steel", "steel"]\n'
                                      'model = "coeff_restitution"\nvalue = 1.5\n'), "restitution must lie in (0, 1]"),
    "restitution-zero": (_extended("chain-1d", '[[damping]]\nmaterials = ["steel", "steel"]\n'
                                   'model = "coeff_restitution"\nvalue = 0.0\n'), "restitution must lie in (0, 1]"),
    "damping-unknown-model": (_extended("chain-1d", '[[damping]]\nmaterials = ["steel", "steel"]\n'
                                        'model = "sticky"\nvalue = 0.5\n'), "not a valid damping model"),
    "damping-unknown-material": (_extended("chain-1d", '[[damping]]\nmaterials = ["steel", "rubber"]\n'
                                           'model = "viscoelastic"\nvalue = 1.0\n'), "'rubber'"),
    "precompression-no-wall": (replace_once(_extended("chain-1d", "[precompression]\nforce_n = 10.0\n"),
                                            'names = [\n    "right",\n]', "names = []"), "no wall to push against"),
    "precompression-negative": (_extended("chain-1d", "[precompression]\nforce_n = -10.0\n"), "force_n"),
    "striker-overlapping": (_extended("chain-1d", '[excitation.striker]\nkind = "heavy"\ngap_m = -0.001\n'),
                            "striker overlapping its target"),
    "striker-into-a-wall": (replace_once(_extended("chain-1d", '[excitation.striker]\nkind = "heavy"\n'),
                                         'names = [\n    "right",\n]', 'names = ["left", "right"]'),
                            "striker bead 1 overlaps or crosses the left wall"),
    "layout-unknown-type": (replace_once(base_toml("chain-1d"), "[layout]\n", '[layout]\ntype = "cubic"\n'),
                            "not a valid layout"),
    "hexagonal-no-rows": ('name = "h"\n[layout]\ntype = "hexagonal"\nrows = 0\nbeads = 5\n' +
                          base_toml("chain-1d").split("[walls]")[1].join(["[walls]", ""]), "rows must be"),
    "bead-list-overlap": ('name = "b"\n[layout]\ntype = "beads"\nbeads = [{ x_m = 0.0125, y_m = 0.0125, kind = "heavy" }, '
                          '{ x_m = 0.037, y_m = 0.0125, kind = "heavy" }]\n' +
                          base_toml("chain-1d").split("[walls]")[1].join(["[walls]", ""]),
                          "beads overlap at t = 0: chain 1 bead 1 and chain 1 bead 2"),
    "bead-list-floating": ('name = "b"\n[layout]\ntype = "beads"\nbeads = [{ x_m = 0.0125, y_m = 0.0125, kind = "heavy" }, '
                           '{ x_m = 0.0375, y_m = 0.0125, kind = "heavy" }, { x_m = 0.2, y_m = 0.0125, kind = "heavy" }]\n' +
                           base_toml("chain-1d").split("[walls]")[1].join(["[walls]", ""]).replace(
                               'names = [\n    "right",\n]', "names = []"), "float free"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", sorted(GENERAL_CASES))
def test_general_systems_bad_input(tmp_path, command, case):
    text, mentions = GENERAL_CASES[case]
    line = check_refused(tmp_path, command, write_scene(tmp_path, text))
    assert mentions in line, line


@pytest.mark.parametrize("command", ["run", "reference", "sweep"])
def test_an_unknown_flag_points_to_the_command_s_own_help(tmp_path, command):
    line = assert_one_line_error(run_cli(tmp_path, command, "chain-1d", "--bogus"))
    assert line == f"granlmp {command}: error: unrecognized arguments: --bogus (see granlmp {command} --help)"
