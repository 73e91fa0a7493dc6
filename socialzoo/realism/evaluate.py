"""Score one crowd model or baseline on every window of every scene."""

from __future__ import annotations

import time
from collections.abc import Mapping

from socialzoo.realism.data import Recording
from socialzoo.realism.protocol import (
    BASELINES,
    OBS_FRAMES,
    POOL_SLOTS,
    PRED_FRAMES,
    RADIUS,
    SUBSTEP,
    make_windows,
    predict,
)
from socialzoo.realism.scores import SPEED_BINS, overall, summarize, window_samples
from socialzoo.sim import make_model


def resolved_params(name: str, params: Mapping[str, object] | None) -> dict[str, object]:
    """The full parameter set a crowd model runs with ({} for a baseline)."""
    if name in BASELINES:
        return {}
    return dict(make_model(name, params).params)


def evaluate(name: str, scenes: Mapping[str, list[Recording]],
             params: Mapping[str, object] | None = None, mode: str = "replayed",
             pool_slots: int = POOL_SLOTS) -> dict[str, object]:
    """Scores of ``name`` (a crowd model or baseline) on ``scenes`` (scene -> recordings).

    Returns a JSON-ready dict: "model", "params" (all of them), "mode", "protocol",
    "scenes" (scene -> :func:`~socialzoo.realism.scores.summarize` figures), "overall"
    (the mean over the test scenes present, absent without one), "seconds" and
    "cpu_seconds" (wall and process CPU time of the predictions and scores).
    """
    began = time.perf_counter()
    cpu_began = time.process_time()
    figures: dict[str, dict] = {}
    for scene, recordings in scenes.items():
        samples = []
        for rec in recordings:
            windows = make_windows(rec, mode)
            if len(windows):
                pred = predict(name, windows, params, pool_slots)
                samples.append(window_samples(windows, pred))
        if samples:
            figures[scene] = summarize(samples)
    result: dict[str, object] = {
        "model": name,
        "params": resolved_params(name, params),
        "mode": mode,
        "protocol": {"obs_frames": OBS_FRAMES, "pred_frames": PRED_FRAMES, "substep_s": SUBSTEP,
                     "radius_m": RADIUS, "pool_slots": pool_slots,
                     "speed_bins": SPEED_BINS.tolist()},
        "scenes": figures,
    }
    try:
        result["overall"] = overall(figures)
    except ValueError:
        pass  # no test scene among them
    result["seconds"] = time.perf_counter() - began
    result["cpu_seconds"] = time.process_time() - cpu_began
    return result
