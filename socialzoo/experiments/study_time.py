"""Predicted wall time of a study's remaining jobs, from the host's measured rates.

``python -m socialzoo.study plan EXPERIMENT`` ends with this prediction, so a user knows
before launching whether what is left takes hours or days on their machine. The rates are
the host's own, measured by the repository's benchmarks:

* test episodes: ``benchmarks/eval_speed.py`` (``episode_ms`` per policy at 5 / 15 / 25
  humans, CC, HSFM humans, one thread), linear in the crowd size between the measured
  sizes and flat beyond them;
* training runs: ``benchmarks/train_speed.py`` (its extrapolated full reference run per
  policy: the value-based learners' process-collector figure, the actor-critic's
  imitation + RL parts), scaled by the run's share of the reference schedule's RL
  episodes (the ``scale`` knob scales every episode count alike).

A job already under way counts for the part it has left. Jobs of one kind that run K at
once (``study.jobs``: one test and one training per core by default) take their summed
time divided by the speed-up of K at once: ``benchmarks/concurrency.py`` measures it on
the host (K concurrent jobs' summed throughput over one job's; two SARL trainings on two
cores measured 1.35-1.6x, not 2x, since a training run is a learner and a collector
process);
where it was not measured for K jobs, K is assumed (every job has the cores it is given).
A job is never split, so the wall time is at least the longest job's own time: one
training left takes its whole run, whatever ``study.jobs`` says.
Scenario, success and timeouts change
an episode's length (a timeout runs 50 s where a success takes ~20 s): the prediction is
an estimate for planning, stated with the rates it used, never a measured figure.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

#: Where the benchmarks write their results (relative to the working directory).
EVAL_RATES = Path("benchmarks/results/eval_speed.json")
TRAIN_RATES = Path("benchmarks/results/train_speed.json")
CONCURRENCY = Path("benchmarks/results/concurrency.json")
#: RL episodes of the reference schedule, which train_speed extrapolates.
REFERENCE_RL_EPISODES = 10_000


@dataclass(frozen=True)
class JobCost:
    """What one job has left: ``kind`` "train" or "test", its ``policy``, ``n_humans``
    (test crowd size), ``remaining`` episodes (train) or trials (test), and ``parallel``,
    the jobs of its kind run at once."""

    kind: str
    policy: str
    n_humans: int
    remaining: int
    parallel: int = 1

    def __post_init__(self) -> None:
        if self.kind not in ("train", "test"):
            raise ValueError(f"job kind must be 'train' or 'test', got {self.kind!r}")
        if isinstance(self.parallel, bool) or not isinstance(self.parallel, int) \
                or self.parallel < 1:
            raise ValueError(f"parallel must be an integer >= 1, got {self.parallel!r}")


@dataclass
class Prediction:
    """Seconds of work left: one job at a time per kind (``train_s``, ``test_s``), and
    wall seconds with each block's jobs at once (``wall_s``); the jobs whose rate is
    unknown."""

    train_s: float = 0.0
    test_s: float = 0.0
    wall_s: float = 0.0
    train_jobs: int = 0
    test_episodes: int = 0
    unknown: list[str] = field(default_factory=list)

    @property
    def serial_s(self) -> float:
        return self.train_s + self.test_s


def _read(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, json.JSONDecodeError) as error:
        raise ValueError(f"rates file {path} is unreadable: {error}") from error


def episode_rates(eval_speed: Mapping) -> dict[str, list[tuple[int, float]]]:
    """policy -> [(n_humans, seconds per test episode)], sorted by crowd size, from an
    ``eval_speed.json`` payload."""
    rates: dict[str, list[tuple[int, float]]] = {}
    for row in eval_speed.get("rows", []):
        if row.get("batch_size", 1) != 1:  # lockstep rows: the serial rates calibrate this
            continue
        ms = row.get("episode_ms")
        if ms is None or not ms > 0:
            raise ValueError(f"eval_speed row {row.get('policy')!r} at N = "
                             f"{row.get('n_humans')} has no positive episode_ms: {ms!r}")
        rates.setdefault(row["policy"], []).append((int(row["n_humans"]), ms / 1e3))
    return {p: sorted(v) for p, v in rates.items()}


def training_rates(train_speed: Mapping) -> dict[str, float]:
    """policy -> seconds of one full reference training run, from a ``train_speed.json``
    payload (value-based: the overlapped process-collector figure; actor-critic: the sum
    of its parts)."""
    rates = {}
    for policy, result in train_speed.get("results", {}).items():
        minutes = result.get("extrapolated_full_run_min", {})
        total = minutes["process_lag1"] if "process_lag1" in minutes else sum(minutes.values())
        rates[policy] = 60.0 * float(total)
    return rates


def concurrency_speedups(concurrency: Mapping) -> dict[str, dict[int, float]]:
    """kind ("train" / "test") -> {jobs at once: throughput over one job's}, from a
    ``concurrency.json`` payload (training layouts ``Kx1``: K single-threaded runs)."""
    out: dict[str, dict[int, float]] = {"train": {}, "test": {}}
    for kind, section, rate in (("train", "training", "rl_episodes_per_hour"),
                                ("test", "testing", "test_episodes_per_hour")):
        rows = [r for r in concurrency.get(section, {}).values() if r.get("threads", 1) == 1]
        alone = [float(r[rate]) for r in rows if int(r["jobs"]) == 1]
        if not alone:
            continue
        for row in rows:
            if not float(row[rate]) > 0:
                raise ValueError(f"concurrency {section} row for {row['jobs']} jobs has no "
                                 f"positive {rate}: {row[rate]!r}")
            out[kind][int(row["jobs"])] = float(row[rate]) / alone[0]
    return out


def interpolate(points: Sequence[tuple[int, float]], n: int) -> float:
    """Linear in ``n`` between measured crowd sizes, flat beyond them."""
    if not points:
        raise ValueError("no measured points")
    if n <= points[0][0]:
        return points[0][1]
    for (n0, s0), (n1, s1) in zip(points, points[1:], strict=False):
        if n <= n1:
            return s0 + (s1 - s0) * (n - n0) / (n1 - n0)
    return points[-1][1]


def predict(costs: Iterable[JobCost], eval_speed: Mapping | None,
            train_speed: Mapping | None, concurrency: Mapping | None = None) -> Prediction:
    """The serial seconds the ``costs`` take at the measured rates, and the wall seconds
    with each kind's jobs K at once: their summed time over the speed-up of K at once
    (measured where ``concurrency`` has it for K jobs, K otherwise), but no less than the
    longest job's own time."""
    episodes = episode_rates(eval_speed) if eval_speed else {}
    trainings = training_rates(train_speed) if train_speed else {}
    speedups = concurrency_speedups(concurrency) if concurrency else {"train": {}, "test": {}}

    groups: dict[tuple[str, int], list[float]] = {}  # (kind, jobs at once) -> job seconds
    out = Prediction()
    for cost in costs:
        if cost.remaining <= 0:
            continue
        seconds = None
        if cost.kind == "test":
            out.test_episodes += cost.remaining
            if cost.policy in episodes:
                seconds = cost.remaining * interpolate(episodes[cost.policy], cost.n_humans)
                out.test_s += seconds
            else:
                out.unknown.append(f"test episodes of {cost.policy}")
        else:
            out.train_jobs += 1
            if cost.policy in trainings:
                seconds = trainings[cost.policy] * cost.remaining / REFERENCE_RL_EPISODES
                out.train_s += seconds
            else:
                out.unknown.append(f"training of {cost.policy}")
        if seconds is not None:
            groups.setdefault((cost.kind, cost.parallel), []).append(seconds)
    for (kind, parallel), seconds_of in groups.items():
        speedup = speedups[kind].get(parallel, float(parallel))
        out.wall_s += max(sum(seconds_of) / speedup, max(seconds_of))
    out.unknown = sorted(set(out.unknown))
    return out


def load_rates(eval_path: str | os.PathLike = EVAL_RATES,
               train_path: str | os.PathLike = TRAIN_RATES,
               concurrency_path: str | os.PathLike = CONCURRENCY,
               ) -> tuple[dict | None, dict | None, dict | None, list[str]]:
    """(eval_speed, train_speed, concurrency, the files read); a missing file gives None."""
    loaded = [(path, _read(Path(path))) for path in (eval_path, train_path, concurrency_path)]
    read = [str(path) for path, data in loaded if data]
    return loaded[0][1], loaded[1][1], loaded[2][1], read


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.1f} h" if seconds >= 3600 else f"{seconds / 60:.0f} min"


def describe(prediction: Prediction, sources: Sequence[str]) -> str:
    """The plan's closing lines."""
    if prediction.train_jobs == 0 and prediction.test_episodes == 0:
        return "predicted wall time: nothing left to run"
    measure = ("run `python benchmarks/eval_speed.py` and `python benchmarks/train_speed.py` "
               f"(they write {EVAL_RATES} and {TRAIN_RATES})")
    if not sources:
        return f"predicted wall time: no measured rates on this host; {measure}"
    if prediction.unknown and prediction.serial_s == 0:
        return ("predicted wall time: no measured rate on this host for any job left ("
                + ", ".join(prediction.unknown) + f"); {measure}")
    what = "what is left" + (" (less what has no measured rate)" if prediction.unknown else "")
    lines = [f"predicted wall time of {what}: {_hours(prediction.wall_s)} with the "
             f"study's jobs at once ({_hours(prediction.serial_s)} one job at a time: "
             f"{prediction.train_jobs} training run(s) {_hours(prediction.train_s)}, "
             f"{prediction.test_episodes:,} test episodes {_hours(prediction.test_s)}); "
             f"rates from {', '.join(sources)}"]
    if prediction.unknown:
        lines.append("  not counted (no measured rate): " + ", ".join(prediction.unknown)
                     + f"; to count them, {measure}")
    return "\n".join(lines)
