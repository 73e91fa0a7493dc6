"""Averages over episodes the way the study reports them: mean, sample std, 95 % Student-t
confidence half-width and count, success-only metrics over the successful episodes."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from socialzoo.metrics.episode import SUCCESS_ONLY_METRICS

# Two-sided 95 % Student-t quantiles t_{0.975, df} for df = 1 .. 30.
_T975 = (
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004,
    2.262157, 2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905,
    2.109816, 2.100922, 2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899,
    2.059539, 2.055529, 2.051831, 2.048407, 2.045230, 2.042272,
)
_Z975 = 1.959963984540054


def t_quantile_975(df: int) -> float:
    """Two-sided 95 % Student-t quantile ``t_{0.975, df}`` (``df >= 1``).

    A table for ``df <= 30``; above, the Cornish-Fisher expansion around the normal
    quantile (error < 1e-7 for ``df > 30``).
    """
    if df < 1:
        raise ValueError(f"df must be >= 1, got {df}")
    if df <= len(_T975):
        return _T975[df - 1]
    z, v = _Z975, float(df)
    return (
        z
        + (z**3 + z) / (4 * v)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * v**3)
        + (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / (92160 * v**4)
    )


def summarize(values: Sequence[float] | np.ndarray) -> dict[str, float]:
    """Mean, sample std (ddof=1), 95 % CI half-width and count of the finite values.

    The half-width is ``t_{0.975, n-1} * std / sqrt(n)`` (Student t; for 0/1 rates this is
    the Wald interval, zero wide at 0 % or 100 %). NaN and inf values are dropped
    (``count`` is what remains); ``n == 0`` gives NaN mean, ``n == 1`` a NaN half-width.
    """
    arr = np.asarray(values, dtype=np.float64).ravel()
    arr = arr[np.isfinite(arr)]
    n = int(arr.shape[0])
    if n == 0:
        return {"mean": math.nan, "std": math.nan, "ci95": math.nan, "count": 0}
    mean = float(np.mean(arr))
    if n == 1:
        return {"mean": mean, "std": math.nan, "ci95": math.nan, "count": 1}
    std = float(np.std(arr, ddof=1))
    return {"mean": mean, "std": std, "ci95": t_quantile_975(n - 1) * std / math.sqrt(n),
            "count": n}


def aggregate(rows: Sequence[Mapping[str, float]]) -> dict[str, dict[str, float]]:
    """Average per-episode metrics over trials with the study's rule.

    Metrics of :data:`SUCCESS_ONLY_METRICS` are averaged over the rows with
    ``success == 1``; every other numeric key (:data:`ALL_TRIAL_METRICS` and any extra key
    the caller added) over all rows. Non-finite values are dropped (see
    :func:`summarize`).

    Args:
        rows: dicts as returned by :func:`episode_metrics` (same keys in every row).

    Returns:
        ``{metric: {"mean", "std", "ci95", "count"}}`` where ``ci95`` is the 95 %
        Student-t confidence half-width and ``count`` the number of values averaged.

    Raises:
        ValueError: no rows, rows with different keys, a success-only metric without a
            ``success`` key, or a non-numeric value.
    """
    if len(rows) == 0:
        raise ValueError("rows must hold at least one episode")
    keys = list(rows[0].keys())
    for i, row in enumerate(rows):
        if set(row.keys()) != set(keys):
            raise ValueError(f"row {i} has keys {sorted(row)}, row 0 has {sorted(keys)}")
    table: dict[str, np.ndarray] = {}
    for key in keys:
        try:
            table[key] = np.array([float(row[key]) for row in rows], dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"metric {key!r} must be numeric in every row") from exc
    needs_success = any(key in SUCCESS_ONLY_METRICS for key in keys)
    if needs_success and "success" not in table:
        raise ValueError("rows need a 'success' key to average the success-only metrics")
    successful = table["success"] == 1.0 if "success" in table else None
    out: dict[str, dict[str, float]] = {}
    for key in keys:
        values = table[key]
        if key in SUCCESS_ONLY_METRICS:
            values = values[successful]
        out[key] = summarize(values)
    return out
