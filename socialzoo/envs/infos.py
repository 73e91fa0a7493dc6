"""What the views put in ``info``: the study's end-of-episode metrics under a key of our
own, with undefined metrics as None.

``info["episode"]`` belongs to the ecosystem's episode-statistics wrappers (Gymnasium's
``RecordEpisodeStatistics``, SB3's ``Monitor``/``VecMonitor``, which write ``{r, l, t}``
there and SB3's learners read it), so the study's metrics live under
``info["socialzoo"]`` (:data:`INFO_KEY`). The CSVs of ``evaluate.py`` keep NaN.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

#: The key of the study's end-of-episode metrics in ``info``.
INFO_KEY = "socialzoo"


def info_metrics(metrics: Mapping[str, float]) -> dict[str, float | None]:
    """Metrics as an info entry: NaN (a metric undefined for this episode, e.g. the time to
    goal of a failed one) becomes None, so the infos of seeded reruns compare equal."""
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in metrics.items()}


def metrics_row(entry: Mapping[str, float | None]) -> dict[str, float]:
    """The inverse of :func:`info_metrics`: None back to NaN (for tables and averages)."""
    return {k: math.nan if v is None else v for k, v in entry.items()}
