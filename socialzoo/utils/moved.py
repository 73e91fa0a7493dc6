"""Names kept at a module's earlier location for one release after the module moved.

A module that moved leaves a stub behind whose ``__getattr__`` is :func:`forward`: the
old import keeps working and warns (``DeprecationWarning``) with the new place.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from typing import Any


def forward(old: str, new: str) -> Callable[[str], Any]:
    """A module ``__getattr__`` for the stub ``old``: any attribute of module ``new`` but
    dunder names is read from there, with a DeprecationWarning."""

    def __getattr__(name: str) -> Any:
        if not name.startswith("__"):
            target = importlib.import_module(new)
            if hasattr(target, name):
                warnings.warn(f"{old}.{name} has moved to {new}.{name}; the old name is "
                              "kept for one release", DeprecationWarning, stacklevel=2)
                return getattr(target, name)
        raise AttributeError(f"module {old!r} has no attribute {name!r}")

    return __getattr__
