"""The study's metrics, from recorded episodes (nothing here depends on the simulator).

* :mod:`~socialzoo.metrics.episode` — :class:`EpisodeRecord` and the robot's per-episode
  metrics (:func:`episode_metrics`);
* :mod:`~socialzoo.metrics.crowd` — the humans' own metrics (:func:`crowd_metrics`);
* :mod:`~socialzoo.metrics.statistics` — averages over episodes with 95 % intervals
  (:func:`aggregate`, :func:`summarize`).
"""

from socialzoo.metrics.crowd import CROWD_METRICS, aggregate_crowd, crowd_disturbance, crowd_metrics
from socialzoo.metrics.episode import (
    ALL_TRIAL_METRICS,
    COLLISION_KINDS,
    METRIC_NAMES,
    OUTCOMES,
    SUCCESS_ONLY_METRICS,
    EpisodeRecord,
    episode_metrics,
)
from socialzoo.metrics.statistics import aggregate, summarize, t_quantile_975

__all__ = [
    "ALL_TRIAL_METRICS",
    "COLLISION_KINDS",
    "CROWD_METRICS",
    "METRIC_NAMES",
    "OUTCOMES",
    "SUCCESS_ONLY_METRICS",
    "EpisodeRecord",
    "aggregate",
    "aggregate_crowd",
    "crowd_disturbance",
    "crowd_metrics",
    "episode_metrics",
    "summarize",
    "t_quantile_975",
]
