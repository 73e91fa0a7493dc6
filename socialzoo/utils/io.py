"""Atomic file writes: a reader (or a resumed sweep) never sees a half-written file; plain
values for JSON and checkpoints."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np


def _atomic_replace(path: Path, write) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` via a temporary file and an atomic rename."""
    _atomic_replace(Path(path), lambda handle: handle.write(text.encode("utf-8")))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file and an atomic rename."""
    _atomic_replace(Path(path), lambda handle: handle.write(data))


def save_npz_atomic(path: str | os.PathLike, **arrays: Any) -> None:
    """``numpy.savez_compressed`` to ``path``, atomically."""
    _atomic_replace(Path(path), lambda handle: np.savez_compressed(handle, **arrays))


def plain(value: Any) -> Any:
    """``value`` as plain Python: mappings as dicts with string keys, tuples as lists, numpy
    scalars as Python numbers (for checkpoints and configs; floats are left as they are)."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def json_ready(value: Any) -> Any:
    """:func:`plain`, with NaN and infinities as ``None``: strict JSON has neither."""
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: str | os.PathLike, value: Any) -> None:
    """``value`` (:func:`json_ready`) as indented, strict JSON at ``path``, atomically."""
    atomic_write_text(path, json.dumps(json_ready(value), indent=2, allow_nan=False))
