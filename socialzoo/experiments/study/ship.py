"""Shipping finished training runs: weights, validation curve and a generated model card."""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path

log = logging.getLogger(__name__)


def ship_runs(runs: Sequence[str | os.PathLike], out: str | os.PathLike) -> list[Path]:
    """Ship every finished train run in ``runs`` (run directories, or folders holding
    them) to ``out/<run name>/`` (:func:`socialzoo.experiments.model_card.ship`); unfinished
    runs are skipped with a log line. Returns the folders written."""
    from socialzoo.experiments.model_card import ship

    found: list[Path] = []
    for entry in map(Path, runs):
        if not entry.is_dir():
            raise FileNotFoundError(f"run directory {entry} does not exist")
        found += [entry] if (entry / "config.yaml").is_file() else \
            sorted(p for p in entry.iterdir() if (p / "config.yaml").is_file())
    shipped = []
    for run_dir in found:
        try:
            shipped.append(ship(run_dir, Path(out) / run_dir.name))
        except FileNotFoundError as error:
            log.info("skipped: %s", error)
    return shipped
