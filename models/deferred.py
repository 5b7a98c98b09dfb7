"""Modules imported on first use, for the few heavy ones that every ``parksuite`` command would
otherwise pay for at start while only some steps use them (matplotlib, scipy and its optimizers,
osqp, numba, trimesh). ``tests/test_imports.py`` lists each deferred module with its reason, as
it lists the lazy imports."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from types import ModuleType

from parksuite.models.process.interrupts import held


class Deferred:
    """Stands for the module ``name``: the first attribute asked for imports it (after
    ``before()``, for example choosing matplotlib's backend), then every access goes to it."""

    def __init__(self, name: str, before: Callable[[], None] | None = None) -> None:
        self._name, self._before, self._module = name, before, None

    def _load(self) -> ModuleType:
        if self._module is None:
            if self._before is not None:
                self._before()
            with held():  # an import cut short by Ctrl-C leaves the import system unwell
                self._module = importlib.import_module(self._name)
        return self._module

    def __getattr__(self, attr: str):
        return getattr(self._load(), attr)

    def __repr__(self) -> str:
        return f"<deferred module {self._name!r}{'' if self._module is None else ' (loaded)'}>"
