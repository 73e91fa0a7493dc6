"""Reader for pedestrian trajectory files in the ETH/UCY ``frame id x y`` format.

A file holds one row per observation: frame number, pedestrian id, x and y (m), separated
by white space. Consecutive annotated frames of a recording are ``frame_step`` frame
numbers apart (10 in ETH/UCY) and ``frame_dt`` seconds apart (0.4 s, 2.5 Hz).

Each file becomes a :class:`Recording`: a table ``position[F, I, 2]`` over the recording's
regular frame grid (every ``frame_step`` from its first to its last frame) and its
pedestrians, NaN where a pedestrian is not observed. Handling of irregular tracks:

* gaps (a pedestrian missing on some grid frames) split its track into separate runs;
  a prediction window never spans a gap, and a pedestrian counts as a neighbour only on
  the frames it is observed;
* short runs (fewer frames than a window) give no window but are still neighbours;
* velocities are finite differences, ``(p[f] - p[f-1]) / frame_dt`` (backward), forward
  at a run's first frame, 0 for a run of a single frame.

Scenes group files as the field's leave-one-scene-out split does (:data:`SCENE_FILES`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import reduce
from pathlib import Path

import numpy as np

#: Seconds between consecutive annotated frames of ETH/UCY (2.5 Hz).
FRAME_DT = 0.4

#: Scene name -> its files (the usual file names of the public ETH/UCY copies).
SCENE_FILES: dict[str, tuple[str, ...]] = {
    "eth": ("biwi_eth.txt",),
    "hotel": ("biwi_hotel.txt",),
    "univ": ("students001.txt", "students003.txt"),
    "zara1": ("crowds_zara01.txt",),
    "zara2": ("crowds_zara02.txt",),
    "zara3": ("crowds_zara03.txt",),
    "uni_examples": ("uni_examples.txt",),
}

#: The five test scenes of the leave-one-scene-out protocol.
TEST_SCENES: tuple[str, ...] = ("eth", "hotel", "univ", "zara1", "zara2")

#: Scenes used for training only (never a test scene).
TRAIN_ONLY_SCENES: tuple[str, ...] = ("zara3", "uni_examples")


@dataclass(frozen=True)
class Recording:
    """One recording (file) on its regular frame grid.

    Attributes:
        name: file stem (e.g. "students001").
        frames: [F] frame numbers of the grid (int64).
        ids: [I] pedestrian ids (int64), sorted.
        position: [F, I, 2] m, NaN where the pedestrian is not observed.
        frame_dt: seconds between consecutive grid frames.
    """

    name: str
    frames: np.ndarray
    ids: np.ndarray
    position: np.ndarray
    frame_dt: float = FRAME_DT

    @property
    def present(self) -> np.ndarray:
        """[F, I] bool: observed on that frame."""
        return ~np.isnan(self.position[..., 0])

    def velocity(self) -> np.ndarray:
        """[F, I, 2] m/s finite-difference velocities (see the module docstring); NaN where
        absent."""
        pos = self.position
        vel = np.full_like(pos, np.nan)
        if pos.shape[0] < 2:
            vel[self.present] = 0.0
            return vel
        diff = (pos[1:] - pos[:-1]) / self.frame_dt  # [F-1, I, 2], NaN unless both present
        vel[1:] = diff
        first = self.present & np.isnan(vel[..., 0])  # run starts
        forward = np.full_like(pos, np.nan)
        forward[:-1] = diff
        vel[first] = forward[first]
        vel[self.present & np.isnan(vel[..., 0])] = 0.0  # single-frame runs
        return vel

    def window_starts(self, length: int) -> tuple[np.ndarray, np.ndarray]:
        """(grid frame index, pedestrian column) of every window of ``length`` consecutive
        observed frames, in frame then id order."""
        if length < 1:
            raise ValueError(f"window length must be >= 1 frame, got {length}")
        n_frames = self.position.shape[0]
        if n_frames < length:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        counts = np.concatenate([np.zeros((1, self.ids.size), np.int64),
                                 np.cumsum(self.present, axis=0, dtype=np.int64)])
        full = (counts[length:] - counts[:-length]) == length  # [F-length+1, I]
        start, column = np.nonzero(full)
        return start.astype(np.int64), column.astype(np.int64)


def read_recording(path: str | Path, frame_dt: float = FRAME_DT) -> Recording:
    """Read one ``frame id x y`` file into a :class:`Recording`.

    Raises:
        FileNotFoundError: no such file.
        ValueError: naming the file and the problem: not 4 numeric columns, non-integer
            frame or id, NaN/inf coordinates, a (frame, id) pair given twice, no rows, or a
            non-positive ``frame_dt``.
    """
    path = Path(path)
    if not (isinstance(frame_dt, int | float) and math.isfinite(frame_dt) and frame_dt > 0):
        raise ValueError(f"frame_dt must be a finite number > 0 (s), got {frame_dt!r}")
    if not path.is_file():
        raise FileNotFoundError(f"trajectory file {str(path)!r} does not exist")
    try:
        with warnings.catch_warnings():  # an empty file is reported below
            warnings.simplefilter("ignore", UserWarning)
            rows = np.loadtxt(path, dtype=np.float64, ndmin=2)
    except ValueError as exc:
        raise ValueError(f"{path}: not a whitespace-separated numeric table: {exc}") from None
    if rows.size == 0:
        raise ValueError(f"{path}: no observations")
    if rows.shape[1] != 4:
        raise ValueError(f"{path}: expected 4 columns (frame id x y), got {rows.shape[1]}")
    if not np.all(np.isfinite(rows)):
        bad = int(np.argwhere(~np.isfinite(rows))[0, 0])
        raise ValueError(f"{path}: row {bad + 1} has a NaN or inf value: {rows[bad].tolist()}")
    for col, what in ((0, "frame"), (1, "pedestrian id")):
        fractional = rows[:, col] != np.round(rows[:, col])
        if np.any(fractional):
            bad = int(np.argmax(fractional))
            raise ValueError(f"{path}: row {bad + 1} has a non-integer {what} "
                             f"{rows[bad, col]!r}")
    frame = rows[:, 0].astype(np.int64)
    ped = rows[:, 1].astype(np.int64)
    unique_frames = np.unique(frame)
    steps = np.diff(unique_frames)
    frame_step = int(reduce(math.gcd, steps.tolist(), 0)) or 1
    grid = np.arange(unique_frames[0], unique_frames[-1] + 1, frame_step, dtype=np.int64)
    ids = np.unique(ped)
    f_index = (frame - grid[0]) // frame_step
    i_index = np.searchsorted(ids, ped)
    flat = f_index * ids.size + i_index
    if np.unique(flat).size != flat.size:
        dup = np.flatnonzero(np.bincount(flat) > 1)[0]
        raise ValueError(f"{path}: pedestrian {ids[dup % ids.size]} is given twice on frame "
                         f"{grid[dup // ids.size]}")
    position = np.full((grid.size, ids.size, 2), np.nan)
    position[f_index, i_index] = rows[:, 2:4]
    return Recording(path.stem, grid, ids, position, float(frame_dt))


def load_scenes(data_dir: str | Path, scenes: tuple[str, ...] | None = None,
                frame_dt: float = FRAME_DT) -> dict[str, list[Recording]]:
    """Read the files of each scene (default: every scene of :data:`SCENE_FILES`) from
    ``data_dir``.

    Raises:
        FileNotFoundError: ``data_dir`` or one of the scene's files is missing (naming it).
        ValueError: an unknown scene name (listing the known ones).
    """
    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise FileNotFoundError(f"data directory {str(data_dir)!r} does not exist")
    chosen = tuple(SCENE_FILES) if scenes is None else tuple(scenes)
    unknown = [s for s in chosen if s not in SCENE_FILES]
    if unknown:
        raise ValueError(f"unknown scenes {unknown}; known: {list(SCENE_FILES)}")
    return {s: [read_recording(data_dir / f, frame_dt) for f in SCENE_FILES[s]] for s in chosen}
