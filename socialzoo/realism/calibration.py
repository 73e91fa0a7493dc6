"""Fit crowd-model parameters to real pedestrians (derivative-free, leave-one-scene-out).

Objective: the mean over the training scenes of each scene's mean ADE (m) under the
replayed-neighbour protocol, on a fixed subsample of each training scene's windows
(``windows_per_scene``, drawn with ``seed``; scenes weigh equally whatever their size).
Optimiser: scipy's bounded Nelder-Mead on the parameters mapped to [0, 1] (log scale for
those spanning decades), started from the model's defaults with a simplex of edge 0.2,
stopped after ``budget`` objective evaluations (or when the simplex has converged).

Leave-one-scene-out: each test scene (eth, hotel, univ, zara1, zara2) is predicted with
the parameters fitted on all the other scenes, zara3 and uni_examples included (they are
never test scenes).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from socialzoo.realism.data import Recording
from socialzoo.realism.protocol import POOL_SLOTS, Windows, make_windows, predict
from socialzoo.realism.scores import displacement_errors
from socialzoo.sim import MODELS, make_model


@dataclass(frozen=True)
class Bound:
    """Search range of one parameter: [low, high], searched on a log scale if ``log``."""

    low: float
    high: float
    log: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"bound needs finite low < high, got [{self.low}, {self.high}]")
        if self.log and self.low <= 0.0:
            raise ValueError(f"a log-scale bound needs low > 0, got {self.low}")

    def to_unit(self, value: float) -> float:
        v = min(max(float(value), self.low), self.high)
        if self.log:
            return math.log(v / self.low) / math.log(self.high / self.low)
        return (v - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return self.low * (self.high / self.low) ** u
        return self.low + u * (self.high - self.low)


#: The parameters fitted per model and their ranges (SI units; see docs/realism.md).
SEARCH_SPACES: dict[str, dict[str, Bound]] = {
    "sfm": {"tau": Bound(0.05, 3.0), "A": Bound(10.0, 5000.0), "B": Bound(0.02, 1.0),
            "C": Bound(1.0, 1000.0)},
    "hsfm": {"tau": Bound(0.05, 3.0), "A": Bound(10.0, 5000.0), "B": Bound(0.02, 1.0),
             "C": Bound(1.0, 1000.0), "k_lambda": Bound(0.01, 1.0)},
    "hsfm_original": {"tau": Bound(0.05, 3.0), "A": Bound(10.0, 5000.0),
                      "B": Bound(0.02, 1.0), "C": Bound(1.0, 1000.0),
                      "k_lambda": Bound(0.01, 1.0)},
    "orca": {"time_horizon": Bound(0.2, 10.0), "neighbor_dist": Bound(0.5, 12.0),
             "radius_inflation": Bound(0.0, 0.3, log=False)},
}


def search_space(model: str, names: tuple[str, ...] | None = None) -> dict[str, Bound]:
    """The fitted parameters of ``model`` (all of :data:`SEARCH_SPACES`, or ``names``).

    Raises:
        ValueError: a model without a search space, or an unknown parameter name.
    """
    if model not in SEARCH_SPACES:
        known = sorted(SEARCH_SPACES)
        raise ValueError(f"no calibration search space for model {model!r}; known: {known}")
    space = SEARCH_SPACES[model]
    if names is None:
        return dict(space)
    unknown = [n for n in names if n not in space]
    if unknown or not names:
        raise ValueError(f"parameters {list(names)} to fit must be a non-empty subset of "
                         f"{list(space)} for model {model!r}")
    return {n: space[n] for n in names}


def training_windows(scenes: Mapping[str, list[Recording | Windows]],
                     windows_per_scene: int | None, seed: int) -> dict[str, list[Windows]]:
    """Per scene, its windows (the replayed mode's of each recording, or the given
    :class:`Windows`), at most ``windows_per_scene`` of them drawn without replacement with
    ``seed`` (None: all)."""
    if windows_per_scene is not None and windows_per_scene < 1:
        raise ValueError(f"windows_per_scene must be >= 1 or None, got {windows_per_scene}")
    rng = np.random.default_rng(seed)
    out: dict[str, list[Windows]] = {}
    for scene in sorted(scenes):
        all_windows = [r if isinstance(r, Windows) else make_windows(r) for r in scenes[scene]]
        sizes = np.array([len(w) for w in all_windows])
        total = int(sizes.sum())
        if total == 0:
            continue
        if windows_per_scene is None or windows_per_scene >= total:
            out[scene] = all_windows
            continue
        chosen = np.sort(rng.choice(total, size=windows_per_scene, replace=False))
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        out[scene] = [w.subset(chosen[(chosen >= lo) & (chosen < hi)] - lo)
                      for w, lo, hi in zip(all_windows, offsets[:-1], offsets[1:], strict=True)
                      if np.any((chosen >= lo) & (chosen < hi))]
    if not out:
        raise ValueError("the training scenes have no windows")
    return out


def objective(model: str, params: Mapping[str, object], windows: Mapping[str, list[Windows]],
              pool_slots: int = POOL_SLOTS) -> float:
    """Mean over scenes of the scene's mean ADE (m) with ``params``; +inf when the model
    diverges on any window (a non-finite prediction), so the search moves away from
    parameters the model cannot integrate rather than comparing NaN."""
    per_scene = []
    for scene_windows in windows.values():
        ade = [displacement_errors(predict(model, w, params, pool_slots), w.truth()[1])[0]
               for w in scene_windows]
        per_scene.append(float(np.concatenate(ade).mean()))
    value = float(np.mean(per_scene))
    return value if math.isfinite(value) else math.inf


def calibrate(model: str, scenes: Mapping[str, list[Recording | Windows]], budget: int = 60,
              windows_per_scene: int | None = 150, seed: int = 0,
              names: tuple[str, ...] | None = None,
              start: Mapping[str, float] | None = None,
              fixed: Mapping[str, object] | None = None,
              pool_slots: int = POOL_SLOTS) -> dict[str, object]:
    """Fit ``model``'s parameters to the windows of ``scenes`` (all of them training).

    Args:
        model: a model of :data:`SEARCH_SPACES`.
        scenes: scene -> recordings (or prepared :class:`Windows`), the training data.
        budget: objective evaluations (>= 2 per fitted parameter + 1).
        windows_per_scene: subsample size per scene (None: every window).
        seed: the subsample's seed.
        names: the parameters to fit (default: the model's whole search space).
        start: starting values (default: the model's defaults).
        fixed: other parameter overrides, held fixed.
        pool_slots: replayed neighbours per interval.

    Returns:
        JSON-ready dict: "model", "params" (the fitted values), "start", "fixed",
        "bounds", "objective_start" and "objective" (m), "evaluations", "budget",
        "windows_per_scene", "seed", "train_scenes", "windows" (per scene), "history"
        (evaluated params and objective, in order), "seconds" and "cpu_seconds" (wall and
        process CPU time).
    """
    from scipy.optimize import minimize

    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; known: {sorted(MODELS)}")
    space = search_space(model, names)
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 2 * len(space) + 1:
        raise ValueError(f"budget must be an integer >= {2 * len(space) + 1} evaluations, "
                         f"got {budget!r}")
    fixed = dict(fixed or {})
    clash = sorted(set(fixed) & set(space))
    if clash:
        raise ValueError(f"parameters {clash} are both fitted and fixed")
    defaults = make_model(model, fixed).params
    start_values = {n: float((start or {}).get(n, defaults[n])) for n in space}
    make_model(model, {**fixed, **start_values})  # validates the names and values
    windows = training_windows(scenes, windows_per_scene, seed)
    history: list[dict[str, float]] = []
    began = time.perf_counter()
    cpu_began = time.process_time()

    def decode(u: np.ndarray) -> dict[str, float]:
        return {n: b.from_unit(x) for (n, b), x in zip(space.items(), u, strict=True)}

    def fun(u: np.ndarray) -> float:
        values = decode(u)
        value = objective(model, {**fixed, **values}, windows, pool_slots)
        history.append({**values, "objective": value})
        return value

    x0 = np.array([b.to_unit(start_values[n]) for n, b in space.items()])
    simplex = [x0]
    for i in range(x0.size):
        vertex = x0.copy()
        vertex[i] += 0.2 if vertex[i] <= 0.8 else -0.2
        simplex.append(vertex)
    result = minimize(fun, x0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * x0.size,
                      options={"maxfev": budget, "initial_simplex": np.array(simplex),
                               "xatol": 1e-4, "fatol": 1e-6})
    best = min(history, key=lambda h: h["objective"])
    return {
        "model": model,
        "params": {n: best[n] for n in space},
        "start": start_values,
        "fixed": fixed,
        "bounds": {n: [b.low, b.high, "log" if b.log else "linear"] for n, b in space.items()},
        "objective_start": history[0]["objective"],
        "objective": best["objective"],
        "evaluations": len(history),
        "converged": bool(result.success),
        "budget": budget,
        "windows_per_scene": windows_per_scene,
        "seed": seed,
        "train_scenes": sorted(windows),
        "windows": {s: int(sum(len(w) for w in ws)) for s, ws in windows.items()},
        "history": history,
        "seconds": time.perf_counter() - began,
        "cpu_seconds": time.process_time() - cpu_began,
    }
