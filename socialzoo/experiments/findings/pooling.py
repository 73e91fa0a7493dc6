"""Pooling a study's test results over episodes: the populations the findings read, the
metrics' statistics (Wilson intervals for rates, Student-t for the others) and the decision
rules' constants (see :mod:`socialzoo.experiments.findings`)."""

from __future__ import annotations

import math
import re
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from socialzoo.metrics import SUCCESS_ONLY_METRICS, t_quantile_975
from socialzoo.utils.run_dirs import run_name

TRAINED = ("cadrl", "lstm_rl", "lstm_rl_value", "sarl")
BASELINES = ("bp", "ssp", "orca")
MODELS = ("orca", "sfm", "hsfm")
TRAIN_SCENARIOS = ("cc", "pt", "hs")
UNSEEN = ("pet", "rc", "cn")
VERDICTS = ("reproduced", "partly", "not", "no data")

#: Rates: Wilson intervals.
RATES = ("success", "collision", "timeout")
#: Metrics on [0, 1]: absolute tolerance.
UNIT_METRICS = ("success", "collision", "timeout", "spl", "space_compliance")
#: Metrics where larger is better (the others: smaller is better).
HIGHER_IS_BETTER = ("success", "average_speed", "min_distance", "mean_distance",
                    "space_compliance", "spl", "discounted_return")
TOL_UNIT = 0.02
TOL_REL = 0.02
ROBUST = 0.05
SLIGHT = 0.20
NEAR_ALL = 0.98
VERY_HIGH = 0.9
COLLISION_SHARE = 0.10

LABELS = {"cadrl": "CADRL", "lstm_rl": "LSTM-RL", "lstm_rl_value": "LSTM-RL (value)",
          "sarl": "SARL", "bp": "BP", "ssp": "SSP", "orca": "ORCA", "sfm": "SFM",
          "hsfm": "HSFM", "cc": "CC", "pt": "PT", "hs": "HS", "pet": "PeT", "rc": "RC",
          "cn": "CN", "ccso": "CCSO"}
NAMES = {"success": "success", "collision": "collision", "timeout": "timeout",
         "time_to_goal": "time to goal (s)", "path_length": "path length (m)",
         "average_speed": "speed (m/s)", "average_acceleration": "acceleration (m/s²)",
         "average_jerk": "jerk (m/s³)", "min_distance": "minimum distance (m)",
         "space_compliance": "space compliance", "spl": "SPL",
         "discounted_return": "return"}
DIGITS = {"time_to_goal": 2, "path_length": 2}

Row = Mapping[str, Any]

@dataclass(frozen=True)
class Stat:
    """A metric pooled over episodes: mean, 95 % interval and the episodes it rests on."""

    mean: float
    low: float
    high: float
    n: int
    rate: bool = False

    def text(self, digits: int = 3) -> str:
        if self.n == 0:
            return "– (n 0)"
        if self.rate:
            k = round(self.mean * self.n)
            return (f"{self.mean:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"
                    f" ({k}/{self.n})")
        half = (self.high - self.low) / 2
        return f"{self.mean:.{digits}f} ± {half:.{digits}f} (n {self.n})"

    def as_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "low": self.low, "high": self.high, "n": self.n}


def _float(value: Any) -> float:
    """A cell as a number: NaN for empty / None / unparsable (``read_table`` gives strings)."""
    if value is None or value == "":
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _is_episode(row: Row) -> bool:
    return "trial" in row


def _moments(rows: Iterable[Row], metric: str) -> tuple[int, float, float]:
    """(n, sum, sum of squares) of ``metric`` over the episodes of ``rows``."""
    n, total, squares = 0, 0.0, 0.0
    for row in rows:
        if _is_episode(row):
            value = _float(row.get(metric))
            if not math.isfinite(value):
                continue
            if metric in SUCCESS_ONLY_METRICS and _float(row.get("success")) != 1.0:
                continue
            n, total, squares = n + 1, total + value, squares + value * value
            continue
        count = _float(row.get(f"{metric}_count"))
        mean = _float(row.get(metric))
        if not (count >= 1 and math.isfinite(mean)):
            continue
        count = int(round(count))
        half = _float(row.get(f"{metric}_ci95"))
        std = half * math.sqrt(count) / t_quantile_975(count - 1) \
            if count >= 2 and math.isfinite(half) else 0.0
        n += count
        total += mean * count
        squares += (count - 1) * std * std + count * mean * mean
    return n, total, squares


def pooled(rows: Iterable[Row], metric: str) -> Stat:
    """``metric`` pooled over every episode of ``rows`` (per-setting or per-episode rows),
    with a Wilson (rates) or Student-t (other metrics) 95 % interval."""
    n, total, squares = _moments(rows, metric)
    rate = metric in RATES
    if n == 0:
        return Stat(math.nan, math.nan, math.nan, 0, rate)
    mean = total / n
    if rate:
        from scipy.stats import binomtest

        k = min(n, max(0, round(total)))
        ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
        return Stat(mean, float(ci.low), float(ci.high), n, True)
    if n == 1:
        return Stat(mean, math.nan, math.nan, 1)
    variance = max(0.0, (squares - total * total / n) / (n - 1))
    half = t_quantile_975(n - 1) * math.sqrt(variance / n)
    return Stat(mean, mean - half, mean + half, n)


def _key(row: Row, key: str) -> str:
    value = row.get(key)
    return "" if value is None else str(value)


def by(rows: Iterable[Row], key: str | Callable[[Row], str], metric: str) -> dict[str, Stat]:
    """``metric`` pooled per value of ``key`` (a column or a function of the row)."""
    groups: dict[str, list[Row]] = defaultdict(list)
    for row in rows:
        groups[key(row) if callable(key) else _key(row, key)].append(row)
    return {k: pooled(v, metric) for k, v in sorted(groups.items())}


def _n(row: Row) -> int:
    return int(_float(row.get("n_humans")))


def _noise(row: Row) -> float:
    return _float(row.get("noise"))


def _visible(row: Row) -> bool:
    value = row.get("robot_visible", True)
    return value is True or str(value).lower() in ("true", "1", "1.0")


def _select(rows: Sequence[Row], **where: Callable[[Any], bool]) -> list[Row]:
    return [r for r in rows if all(test(r.get(key)) for key, test in where.items())]


def _in(*values: str) -> Callable[[Any], bool]:
    return lambda v: str(v) in values


def _noiseless(rows: Sequence[Row]) -> list[Row]:
    return [r for r in rows if _noise(r) == 0.0 and _visible(r)]


#: A study training run is named ``<policy>_<scenario>_<model>_n<N>_s<seed>``
#: (``conf/experiment/study_train.yaml``): its seed is the name's last field.
_RUN_SEED = re.compile(r"_n\d+_s(\d+)$")


def train_run(row: Row) -> str:
    """The training run a row's policy comes from: its ``train_run`` column (per-setting
    rows) or the run of its ``checkpoint`` (``<run>/checkpoints/best.pt`` or
    ``<run>/best.pt``); ``""`` for a baseline."""
    return _key(row, "train_run") or run_name(_key(row, "checkpoint"))


def train_seed(row: Row) -> int | None:
    """The training seed of a row's policy (its training run's ``_s<seed>`` suffix); None
    for a baseline or a run not named so."""
    match = _RUN_SEED.search(train_run(row))
    return int(match.group(1)) if match else None


def _training_setting(row: Row) -> tuple[str, str, str]:
    return _key(row, "policy"), _key(row, "train_scenario"), _key(row, "train_human_model")


def first_seeds(rows: Sequence[Row]) -> list[Row]:
    """The rows of each training setting's first run (its lowest training seed) and the
    rows without a seed (baselines). The paper trains every setting once, so the findings
    compare settings one run each; further seeds are read apart, as a seed spread."""
    lowest: dict[tuple[str, str, str], int] = {}
    for row in rows:
        seed = train_seed(row)
        if seed is not None:
            key = _training_setting(row)
            lowest[key] = min(seed, lowest.get(key, seed))
    return [r for r in rows
            if (seed := train_seed(r)) is None or seed == lowest[_training_setting(r)]]


def main_matrix(rows: Sequence[Row]) -> list[Row]:
    """Trained policies of the 9 training settings in the 6 test settings (CC, PT × ORCA,
    SFM, HSFM), robot visible, no noise."""
    return _select(_noiseless(rows), policy=_in(*TRAINED), scenario=_in("cc", "pt"),
                   human_model=_in(*MODELS), train_scenario=_in(*TRAIN_SCENARIOS),
                   train_human_model=_in(*MODELS))


def sarl_hs(rows: Sequence[Row]) -> list[Row]:
    """SARL trained in HS (any training model) on the main matrix."""
    return _select(main_matrix(rows), policy=_in("sarl"), train_scenario=_in("hs"))


#: A main-matrix cell: the training setting and the test setting.
CELL = ("train_scenario", "train_human_model", "scenario", "human_model", "n_humans")


def matched(rows: Sequence[Row], group: str | Callable[[Row], str],
            within: Sequence[str]) -> list[Row]:
    """The rows of the cells (the values of the ``within`` columns) that every group present
    has, so that groups are compared on the same settings: a training run only some groups
    have yet (a study in progress) cannot tip the comparison. A complete design is kept
    whole."""
    label = group if callable(group) else (lambda r: _key(r, group))
    groups: dict[tuple[str, ...], set[str]] = defaultdict(set)
    for row in rows:
        groups[tuple(_key(row, k) for k in within)].add(label(row))
    present = set().union(*groups.values()) if groups else set()
    keep = {cell for cell, have in groups.items() if have == present}
    return [r for r in rows if tuple(_key(r, k) for k in within) in keep]


def training_settings(rows: Iterable[Row]) -> str:
    """The training settings of ``rows`` as labels ("HS-HSFM, HS-ORCA")."""
    settings = {(_key(r, "train_scenario"), _key(r, "train_human_model")) for r in rows}
    return ", ".join(f"{LABELS.get(s, s.upper())}-{LABELS.get(m, m.upper())}"
                     for s, m in sorted(settings) if s)


def density_change(rows: Sequence[Row], key: str | Callable[[Row], str],
                   metric: str = "success") -> dict[str, float]:
    """Pooled ``metric`` at the smallest crowd minus at the largest, per group."""
    sizes = sorted({_n(r) for r in rows})
    if len(sizes) < 2:
        return {}
    low = by([r for r in rows if _n(r) == sizes[0]], key, metric)
    high = by([r for r in rows if _n(r) == sizes[-1]], key, metric)
    return {k: low[k].mean - high[k].mean for k in low
            if k in high and low[k].n and high[k].n}

