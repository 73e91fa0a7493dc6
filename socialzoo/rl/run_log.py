"""What a training run writes as it goes: its CSV tables (``episodes.csv``,
``validation.csv``, ``il.csv``, the crowd trainer's ``iterations.csv``), TensorBoard when
asked, and the summary of a block of episodes."""

from __future__ import annotations

import csv
import io
import logging
import math
from pathlib import Path
from typing import Any

import numpy as np

from socialzoo.utils.io import atomic_write_text

EPISODE_COLUMNS = ("episode", "outcome", "success", "collision", "timeout", "return", "steps",
                   "time_to_goal", "epsilon", "loss", "memory", "return_ma", "success_ma",
                   "wall_s")
VALIDATION_COLUMNS = ("episode", "success", "collision", "timeout", "return", "time_to_goal")


class CsvTable:
    """One CSV table of a run, rewritten whole and atomically on :meth:`flush`: a reader
    never sees half a row, and a resumed run keeps exactly the rows its checkpoint covers.

    Args:
        path: the CSV file.
        columns: its columns (other keys of a row are not written).
        rows: the rows it starts with (e.g. those of a restored checkpoint).
    """

    def __init__(self, path: Path, columns: tuple[str, ...], rows: list[dict]) -> None:
        self.path, self.columns, self.rows = Path(path), columns, rows

    @classmethod
    def read(cls, path: Path, columns: tuple[str, ...], before: int,
             key: str = "episode") -> CsvTable:
        """The table at ``path`` with its rows whose ``key`` is below ``before``: those a
        run resumed at ``before`` keeps (the others it redoes)."""
        return cls(path, columns, [r for r in _read_csv(path) if int(r[key]) < before])

    def append(self, row: dict) -> None:
        self.rows.append(row)

    def flush(self) -> None:
        _write_csv(self.path, self.columns, self.rows)


class RunLog:
    """A robot trainer's ``episodes.csv`` and ``validation.csv`` (rows before
    ``start_episode`` kept) and optional TensorBoard logging."""

    def __init__(self, run_dir: Path, start_episode: int, tensorboard: bool) -> None:
        self.run_dir = run_dir
        self.episodes = CsvTable.read(run_dir / "episodes.csv", EPISODE_COLUMNS,
                                      start_episode)
        self.validations = CsvTable.read(run_dir / "validation.csv", VALIDATION_COLUMNS,
                                         start_episode)
        self.rows, self.val_rows = self.episodes.rows, self.validations.rows
        self.writer = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError:  # the optional tensorboard package is not installed
                logging.getLogger(__name__).warning(
                    "tensorboard is not installed (pip install tensorboard): logging to CSV "
                    "only")
            else:
                self.writer = SummaryWriter(str(run_dir / "tensorboard"),
                                            purge_step=start_episode)
        self._dirty = 0

    def scalar(self, tag: str, value: float, step: int) -> None:
        if self.writer is not None and value is not None and math.isfinite(value):
            self.writer.add_scalar(tag, value, step)

    def episode(self, row: dict) -> None:
        self.rows.append(row)
        k = int(row["episode"])
        for key in ("return", "success", "collision", "timeout", "epsilon", "loss",
                    "return_ma", "success_ma", "time_to_goal"):
            self.scalar(f"train/{key}", float(row[key]), k)
        self._dirty += 1

    def validation(self, row: dict) -> None:
        self.val_rows.append(row)
        self.val_rows.sort(key=lambda r: int(r["episode"]))
        for key in VALIDATION_COLUMNS[1:]:
            self.scalar(f"val/{key}", float(row[key]), int(row["episode"]))
        self.flush()

    def flush(self) -> None:
        self.episodes.flush()
        self.validations.flush()
        if self.writer is not None:
            self.writer.flush()
        self._dirty = 0

    def close(self) -> None:
        self.flush()
        if self.writer is not None:
            self.writer.close()


def _read_csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _write_csv(path: Path, columns: tuple[str, ...], rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _fmt(v) for k, v in row.items()})
    atomic_write_text(path, buffer.getvalue())


def _fmt(value: Any) -> Any:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return value


def summarize(rows: list[dict]) -> dict:
    """Success/collision/timeout rates, mean return and time to goal of episode summaries."""
    n = len(rows)
    if n == 0:
        return {"episodes": 0}
    outcomes = [r["outcome"] for r in rows]
    ttg = [r["time_to_goal"] for r in rows if r["outcome"] == "success"]
    return {"episodes": n,
            "success": outcomes.count("success") / n,
            "collision": outcomes.count("collision") / n,
            "timeout": outcomes.count("timeout") / n,
            "return": float(np.mean([r["return"] for r in rows])),
            "time_to_goal": float(np.mean(ttg)) if ttg else math.nan}
