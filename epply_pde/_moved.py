"""The deprecated import paths of renamed modules, kept for one release.

Release 0.2 renamed ``epply_pde.pde`` to :mod:`epply_pde.equation`,
``epply_pde.io`` to :mod:`epply_pde.atomic` and ``epply_pde.gap.pde`` to
:mod:`epply_pde.gap.equation`, so that no module of the package shares its name
with py-pde's ``pde`` or the standard library's ``io``. Each old path is a module
that warns once, on import, and hands every attribute on to the new module; the
aliases go in release 0.3.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from types import ModuleType


def forward(old: str, new: str) -> tuple[Callable[[str], object], Callable[[], list]]:
    """Warn that `old` is deprecated and return the ``__getattr__`` and
    ``__dir__`` of its alias module, which find every name in `new`."""
    target: ModuleType = importlib.import_module(new)
    warnings.warn(
        f"{old} is deprecated and goes in release 0.3; import {new} instead",
        DeprecationWarning,
        stacklevel=3,  # the importing line (warnings skips importlib's frames)
    )

    def __getattr__(name: str) -> object:
        return getattr(target, name)

    def __dir__() -> list:
        return dir(target)

    return __getattr__, __dir__
