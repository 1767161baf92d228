"""The layers of ARCHITECTURE.md, read from the code: no module imports a layer above its own, and neither
engine imports the other. Imports inside functions count too (a lazy import is still a dependency)."""

from __future__ import annotations

import ast
from pathlib import Path

import granlmp

PACKAGE = Path(granlmp.__file__).parent
#: Bottom to top, as ARCHITECTURE.md draws them.
LAYERS = ("model", "physics", "io", "engines", "analysis", "plots", "studies", "cli")
RANK = {name: rank for rank, name in enumerate(LAYERS)}
ENGINES = ("lammps", "reference")


def _module(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[str]:
    """The granlmp modules ``path`` imports, as absolute dotted names."""
    module = _module(path)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                found.append(".".join(base + ([node.module] if node.module else [])))
            else:
                found.append(node.module or "")
        elif isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
    return [name for name in found if name == "granlmp" or name.startswith("granlmp.")]


def _part(name: str, depth: int) -> str | None:
    parts = name.split(".")
    return parts[depth] if len(parts) > depth else None


def upward_imports() -> list[str]:
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        me = _module(path)
        mine = _part(me, 1)
        for target in _imports(path):
            theirs = _part(target, 1)
            if mine in RANK and theirs in RANK and RANK[theirs] > RANK[mine]:
                bad.append(f"{me} imports {target} (a layer above)")
            if mine == theirs == "engines" and {_part(me, 2), _part(target, 2)} == set(ENGINES):
                bad.append(f"{me} imports {target} (the other engine)")
    return bad


def test_every_layer_is_in_the_package_and_in_architecture_md():
    folders = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").is_file()}
    assert folders == set(LAYERS)
    text = (PACKAGE.parent / "ARCHITECTURE.md").read_text(encoding="utf-8")
    drawn = text[text.index("```") : text.index("```", text.index("```") + 3)]
    # the layers are the names at the diagram's left margin (three spaces in), top to bottom
    margin = [line.split()[0] for line in drawn.splitlines()[1:] if line[:3] == "   " and line[3:4].isalpha()]
    assert margin == [f"{name}/" for name in reversed(LAYERS)]


def test_no_module_imports_a_layer_above_its_own():
    assert upward_imports() == []


def test_the_check_sees_an_upward_import(tmp_path, monkeypatch):
    """The check itself: a physics module that imports the analysis layer is reported."""
    fake = tmp_path / "granlmp"
    (fake / "physics").mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    (fake / "physics" / "__init__.py").write_text("")
    (fake / "physics" / "bad.py").write_text("def f():\n    from ..analysis import summarize\n")
    monkeypatch.setattr(__import__(__name__), "PACKAGE", fake)
    assert upward_imports() == ["granlmp.physics.bad imports granlmp.analysis (a layer above)"]
