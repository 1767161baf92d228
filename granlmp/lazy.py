"""Packages whose names load on first use (PEP 562): one helper for every package __init__ that wants it.

``import granlmp`` must stay free of numpy (the LAMMPS worker process imports it), and the command line
should not import figures and tables it does not draw: such packages list their public names and the
submodule each lives in, and :func:`exports` gives them the module-level ``__getattr__`` and ``__dir__`` that
import a submodule the first time one of its names is asked for. Standard library only.
"""

from __future__ import annotations

import importlib


def exports(package: str, names: dict[str, str], renamed: dict[str, str] | None = None):
    """(__getattr__, __dir__) for ``package``: ``names`` maps a public name to the submodule (relative to the
    package) that defines it; ``renamed`` maps a public name to its name in that submodule."""
    renamed = renamed or {}

    def __getattr__(name):
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), renamed.get(name, name))
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__():
        return sorted(set(vars(importlib.import_module(package))) | set(names))

    return __getattr__, __dir__
