"""Scores of predicted against real pedestrian motion.

Per window and agent: ADE (mean over the 12 predicted frames of the distance to the real
position, m) and FDE (the distance at the last frame, m). Distributional checks, over
all predicted frames of a scene:

* speeds ``|p[k] - p[k-1]| / 0.4 s`` (k = 1..12, p[0] the last observed position):
  mean of the predicted and of the real speeds and their Wasserstein-1 distance (m/s);
* minimum interpersonal distance: per window, the smallest centre distance (m) between
  the agent and any other pedestrian observed on a predicted frame (the real neighbours,
  as recorded), for the prediction and for the real track; the median over windows;
* collision rate: the fraction of windows whose minimum distance is below 2 r
  (r = :data:`~socialzoo.realism.protocol.RADIUS`, the bodies the models simulate), for
  the prediction and for the real track.

A scene's figures average over its windows (ADE, FDE) or pool them (the rest);
"overall" averages the five test scenes' figures, the field's convention.

A model can *diverge* on a window: its prediction leaves the finite numbers (HSFM's
explicit heading controller does when a recorded neighbour stands deep inside the agent's
disc, e.g. 0.17 m apart with r = 0.3 m: the repulsion A exp((2r - d) / B) makes the
rotational dynamics too stiff for the 0.01 s substep). Such windows are counted
(``diverged``) and left out of every figure of their scene, never averaged in as NaN.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numba as nb
import numpy as np

from socialzoo.realism.data import TEST_SCENES
from socialzoo.realism.protocol import OBS_FRAMES, RADIUS, Windows

#: Speed histogram bins (m/s) stored with the scores (for the report's figures).
SPEED_BINS = np.linspace(0.0, 3.0, 31)


def displacement_errors(pred: np.ndarray, future: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ADE, FDE) [M] (m) of the used agent slots of ``pred`` / ``future`` [W, S, 12, 2]."""
    used = ~np.isnan(future[:, :, 0, 0])
    err = np.linalg.norm(pred[used] - future[used], axis=-1)  # [M, 12]
    return err.mean(axis=-1), err[:, -1]


def frame_speeds(last_obs: np.ndarray, track: np.ndarray, frame_dt: float) -> np.ndarray:
    """Speeds [M, 12] (m/s) along ``track`` [M, 12, 2] starting from ``last_obs`` [M, 2]."""
    full = np.concatenate([last_obs[:, None], track], axis=1)
    return np.linalg.norm(np.diff(full, axis=1), axis=-1) / frame_dt


def wasserstein_1d(a: np.ndarray, b: np.ndarray) -> float:
    """Wasserstein-1 distance between two 1-D samples of equal size (mean |sorted diff|)."""
    if a.size != b.size:
        raise ValueError(f"samples must have equal sizes, got {a.size} and {b.size}")
    return float(np.mean(np.abs(np.sort(a) - np.sort(b)))) if a.size else float("nan")


@nb.njit(cache=True)
def _min_distances(table, first_pred, agents, tracks):
    """[W, S] smallest distance from each agent's track [W, S, 12, 2] to any other
    pedestrian observed on the predicted frames (inf when none)."""
    n_batch, n_sim = agents.shape
    out = np.full((n_batch, n_sim), np.inf)
    for b in range(n_batch):
        for s in range(n_sim):
            me = agents[b, s]
            if me < 0:
                continue
            best = np.inf
            for k in range(tracks.shape[2]):
                f = first_pred[b] + k
                for c in range(table.shape[1]):
                    if c == me or np.isnan(table[f, c, 0]):
                        continue
                    dx = tracks[b, s, k, 0] - table[f, c, 0]
                    dy = tracks[b, s, k, 1] - table[f, c, 1]
                    best = min(best, dx * dx + dy * dy)
            out[b, s] = np.sqrt(best)
    return out


def min_distances(windows: Windows, tracks: np.ndarray) -> np.ndarray:
    """[M] smallest centre distance (m) from each used agent's track [W, S, 12, 2] to the
    recorded other pedestrians on the predicted frames (inf when none)."""
    dist = _min_distances(windows.recording.position, windows.start + OBS_FRAMES,
                          windows.agents, np.ascontiguousarray(tracks))
    return dist[windows.agents >= 0]


def window_samples(windows: Windows, pred: np.ndarray) -> dict[str, np.ndarray]:
    """Per-agent samples of one recording: "ade", "fde" [M] (m), "speed", "speed_real"
    [M*12] (m/s), "min_dist", "min_dist_real" [M] (m) of the agents whose prediction stays
    finite, and "diverged" [1], the count of those that do not."""
    obs, fut = windows.truth()
    if pred.shape != fut.shape:
        raise ValueError(f"prediction has shape {pred.shape}, expected {fut.shape}")
    used = windows.agents >= 0
    finite = np.isfinite(pred).all(axis=(-2, -1))  # [W, S]
    keep = finite[used]
    ade, fde = displacement_errors(pred, fut)
    dt = windows.recording.frame_dt
    last = obs[:, :, -1][used][keep]
    return {
        "ade": ade[keep], "fde": fde[keep],
        "speed": frame_speeds(last, pred[used][keep], dt).ravel(),
        "speed_real": frame_speeds(last, fut[used][keep], dt).ravel(),
        "min_dist": min_distances(windows, pred)[keep],
        "min_dist_real": min_distances(windows, fut)[keep],
        "diverged": np.array([int((~keep).sum())]),
    }


def summarize(samples: Sequence[Mapping[str, np.ndarray]]) -> dict[str, float | int | list]:
    """A scene's figures from the samples of its recordings (see the module docstring)."""
    pooled = {k: np.concatenate([s[k] for s in samples]) for k in samples[0]}
    diverged = int(pooled.pop("diverged", np.zeros(1)).sum())
    n = int(pooled["ade"].size)
    if n == 0:
        raise ValueError(f"a scene without windows has no scores ({diverged} diverged)")
    finite = np.isfinite(pooled["min_dist"])
    finite_real = np.isfinite(pooled["min_dist_real"])
    hist = np.histogram(np.clip(pooled["speed"], 0.0, SPEED_BINS[-1]), SPEED_BINS)[0]
    hist_real = np.histogram(np.clip(pooled["speed_real"], 0.0, SPEED_BINS[-1]), SPEED_BINS)[0]
    return {
        "windows": n + diverged,  # every window of the scene, the diverged ones included
        "diverged": diverged,
        "ade": float(pooled["ade"].mean()),
        "fde": float(pooled["fde"].mean()),
        "speed_mean": float(pooled["speed"].mean()),
        "speed_real_mean": float(pooled["speed_real"].mean()),
        "speed_w1": wasserstein_1d(pooled["speed"], pooled["speed_real"]),
        "min_dist_median": float(np.median(pooled["min_dist"][finite])) if finite.any()
        else float("nan"),
        "min_dist_real_median": float(np.median(pooled["min_dist_real"][finite_real]))
        if finite_real.any() else float("nan"),
        "collision_rate": float(np.mean(pooled["min_dist"] < 2.0 * RADIUS)),
        "collision_rate_real": float(np.mean(pooled["min_dist_real"] < 2.0 * RADIUS)),
        "speed_hist": hist.tolist(),
        "speed_hist_real": hist_real.tolist(),
    }


def overall(scenes: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    """Mean over the test scenes present of every scalar figure (histograms summed)."""
    chosen = [s for s in TEST_SCENES if s in scenes]
    if not chosen:
        raise ValueError(f"no test scene among {sorted(scenes)}; test scenes: {TEST_SCENES}")
    out: dict[str, float] = {}
    for key, value in scenes[chosen[0]].items():
        if isinstance(value, list):
            out[key] = np.sum([scenes[s][key] for s in chosen], axis=0).tolist()
        elif key in ("windows", "diverged"):
            out[key] = int(sum(scenes[s][key] for s in chosen))
        else:
            out[key] = float(np.mean([scenes[s][key] for s in chosen]))
    return out
