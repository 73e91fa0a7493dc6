"""Evaluating robot policies: the study's test protocol, resumable and on all cores.

One *setting* (policy, scenario, human model, crowd size, noise, visibility) is run for
``trials`` episodes; trial k uses seed ``seed_offset + k`` (the reference's 1000 + k), so
every policy faces the identical episodes. Results go to ``<run_dir>/episodes.csv`` (one
row per episode: the setting, the seed, the outcome and every metric of
:func:`socialzoo.metrics.episode_metrics`) and ``<run_dir>/summary.json`` (mean and 95 %
CI per metric, :func:`socialzoo.metrics.aggregate`; under ``crowd`` the crowd's own metrics,
:func:`socialzoo.crowd_metrics.aggregate_crowd`: human success, time to goal, human-human
collisions, distances, path irregularity, with the robot present). Both are written atomically;
``episodes.csv`` is rewritten as episodes finish, so a killed run keeps what it finished
and the same call later runs only the missing trials.
"""

from __future__ import annotations

import atexit
import concurrent.futures as futures
import csv
import io
import json
import math
import multiprocessing
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from socialzoo.crowd_metrics import CROWD_METRICS, aggregate_crowd, crowd_metrics
from socialzoo.io import atomic_write_text
from socialzoo.metrics import METRIC_NAMES, aggregate

SETTING_COLUMNS = ("policy", "checkpoint", "train_scenario", "train_human_model", "scenario",
                   "human_model", "n_humans", "noise", "robot_visible")
EPISODE_COLUMNS = (*SETTING_COLUMNS, "trial", "seed", "outcome", "steps", *METRIC_NAMES,
                   *CROWD_METRICS)


@dataclass(frozen=True)
class EvalSetting:
    """One test setting of the study's matrix.

    Attributes:
        policy: registered robot policy name; ``policy_params`` its keyword options.
        checkpoint: path of a trained policy (None for the baselines).
        env: :class:`~socialzoo.envs.EnvConfig` options (scenario, human_model, n_humans,
            noise, robot_visible, ...).
        trials: number of episodes; trial k is seeded ``seed_offset + k``.
    """

    policy: str
    env: Mapping[str, Any]
    trials: int = 100
    seed_offset: int = 1000
    checkpoint: str | None = None
    policy_params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 0:
            raise ValueError(f"trials must be an integer >= 0, got {self.trials!r}")

    def row_prefix(self) -> dict[str, Any]:
        from socialzoo.envs.config import EnvConfig

        cfg = EnvConfig.from_kwargs(**self.env)
        return {"policy": self.policy, "checkpoint": self.checkpoint or "",
                "scenario": cfg.scenario, "human_model": cfg.human_model_name,
                "n_humans": cfg.n_humans, "noise": cfg.noise,
                "robot_visible": cfg.robot_visible}


def build(setting: EvalSetting):
    """The env and the robot policy of a setting; fails fast on bad config."""
    from socialzoo.envs.parallel import SocialNavParallelEnv
    from socialzoo.policies import make_policy

    env = SocialNavParallelEnv(**dict(setting.env))
    options = dict(setting.policy_params)
    if setting.checkpoint is not None:
        options["checkpoint"] = setting.checkpoint
    policy = make_policy(setting.policy, **options)
    if hasattr(policy, "bind"):  # learned policies may query the crowd's own motion model
        policy.bind(env.core)
    policy.reset(env.config)  # validates the policy against the env (action type, layout)
    return env, policy


def run_episode(env, policy, seed: int,
                attention: list | None = None) -> tuple[dict[str, Any], Any]:
    """Run one episode with ``env.reset(seed=seed)``; returns (metrics row, EpisodeRecord).

    ``attention``: a list that receives the policy's attention weights over the humans at
    every decision and at the end ([N] each), for policies that have them (SARL).
    """
    obs, _ = env.reset(seed=seed)
    policy.reset(env.config, seed=seed)
    weights = getattr(policy, "attention_weights", None) if attention is not None else None
    steps = 0
    info: dict[str, Any] = {}
    while env.agents:
        if weights is not None:
            attention.append(weights(obs["robot"]))
        action = policy.act(obs["robot"])
        obs, _, _, _, infos = env.step({"robot": action})
        info = infos["robot"]
        steps += 1
    if weights is not None:
        attention.append(weights(obs["robot"]))
    record = env.episode_record
    row = {"outcome": info["outcome"], "steps": steps,  # infos hold None where the CSV has NaN
           **{k: math.nan if v is None else v for k, v in info["socialzoo"].items()}}
    if record.human_goal is not None and record.human_position.shape[1] > 0:
        row.update(crowd_metrics(record, robot=True))
    return row, record


def _run_trials(setting: EvalSetting, trials: list[int], episode_dir: str | None,
                save_episodes: int) -> list[dict[str, Any]]:
    """Worker task: run the given trial indices of one setting."""
    import torch

    torch.set_num_threads(1)  # one core per worker: the workers already use them all
    env, policy = build(setting)
    prefix = {**setting.row_prefix(), **policy.training_setting()}
    rows = []
    for trial in trials:
        seed = setting.seed_offset + trial
        save = episode_dir is not None and trial < save_episodes
        attention: list | None = [] if save else None
        row, record = run_episode(env, policy, seed, attention)
        rows.append({**prefix, "trial": trial, "seed": seed, **row})
        if save:
            _save_episode(record, env, Path(episode_dir), trial, attention)
    return rows


def _save_episode(record, env, directory: Path, trial: int,
                  attention: list | None = None) -> None:
    from socialzoo.render import save_animation, save_trajectory_figure

    directory.mkdir(parents=True, exist_ok=True)
    obstacles = env.core.layouts[0].obstacles
    weights = np.stack(attention) if attention else None
    save_trajectory_figure(record, directory / f"trial_{trial:03d}.png", obstacles=obstacles,
                           attention=weights)
    save_animation(record, directory / f"trial_{trial:03d}.gif", obstacles=obstacles)


def read_episodes(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Rows of an ``episodes.csv`` with numbers parsed (empty list if it does not exist)."""
    path = Path(path)
    if not path.exists():
        return []
    rows = []
    with path.open(newline="") as handle:
        for raw in csv.DictReader(handle):
            rows.append({k: _parse(k, v) for k, v in raw.items()})
    return rows


def _parse(key: str, value: str) -> Any:
    if key in ("policy", "checkpoint", "train_scenario", "train_human_model", "scenario",
               "human_model", "outcome"):
        return value
    if key == "robot_visible":
        return value == "True"
    if key in ("n_humans", "trial", "seed", "steps"):
        return int(value)
    return float(value) if value != "" else math.nan


def write_episodes(path: Path, rows: Iterable[Mapping[str, Any]]) -> None:
    """Write rows (sorted by trial) as CSV, atomically."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=EPISODE_COLUMNS, extrasaction="ignore")
    writer.writeheader()
    for row in sorted(rows, key=lambda r: r["trial"]):
        writer.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v)
                         for k, v in row.items()})
    atomic_write_text(path, buffer.getvalue())


def summarize_rows(rows: list[Mapping[str, Any]]) -> dict[str, Any]:
    """Aggregate episode rows into the summary written to ``summary.json``."""
    metrics = [{k: row[k] for k in METRIC_NAMES} for row in rows]
    summary = {"episodes": len(rows), "metrics": aggregate(metrics) if metrics else {}}
    crowd = [row for row in rows if math.isfinite(row.get("human_arrival", math.nan))]
    if crowd:
        summary["crowd"] = aggregate_crowd(crowd)
    return summary


_POOL: futures.ProcessPoolExecutor | None = None
_POOL_WORKERS = 0


def _pool(workers: int) -> futures.ProcessPoolExecutor:
    """A process pool kept across calls (a Hydra multirun evaluates many settings)."""
    global _POOL, _POOL_WORKERS
    if _POOL is None or _POOL_WORKERS != workers:
        if _POOL is not None:
            _POOL.shutdown()
        _POOL = futures.ProcessPoolExecutor(workers,
                                            mp_context=multiprocessing.get_context("spawn"))
        _POOL_WORKERS = workers
        atexit.register(_shutdown_pool)
    return _POOL


def _shutdown_pool() -> None:
    """Stop the kept pool before the interpreter tears its modules down (otherwise the
    executor's cleanup callback fails noisily at exit)."""
    global _POOL
    if _POOL is not None:
        _POOL.shutdown()
        _POOL = None


def evaluate(setting: EvalSetting, run_dir: str | os.PathLike, workers: int = 1,
             save_episodes: int = 0, progress: bool = True, chunk: int = 5) -> dict[str, Any]:
    """Run (or finish) the trials of ``setting``; write and return the summary.

    Args:
        run_dir: where ``episodes.csv``, ``summary.json`` and ``episodes/`` go.
        workers: worker processes (1: in this process).
        save_episodes: save the first N trials as GIF + trajectory figure.
        progress: show a progress bar (tqdm) with ETA.
        chunk: trials per worker task.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    build(setting)  # fail fast, before any episode runs
    path = run_dir / "episodes.csv"
    rows = [r for r in read_episodes(path) if r["trial"] < setting.trials]
    done = {r["trial"] for r in rows}
    todo = [k for k in range(setting.trials) if k not in done]
    episode_dir = str(run_dir / "episodes") if save_episodes > 0 else None
    tasks = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=setting.trials, initial=len(done), unit="ep",
                   desc=f"{setting.policy} {dict(setting.env).get('scenario', 'cc')}")
    try:
        if workers <= 1:
            results: Iterable[list[dict]] = (
                _run_trials(setting, t, episode_dir, save_episodes) for t in tasks)
        else:
            pool = _pool(workers)
            pending = [pool.submit(_run_trials, setting, t, episode_dir, save_episodes)
                       for t in tasks]
            results = (f.result() for f in futures.as_completed(pending))
        for new_rows in results:
            rows.extend(new_rows)
            write_episodes(path, rows)
            if bar is not None:
                bar.update(len(new_rows))
    finally:
        if bar is not None:
            bar.close()
    summary = {"setting": {**setting.row_prefix(), "trials": setting.trials,
                           "seed_offset": setting.seed_offset},
               **summarize_rows(rows)}
    atomic_write_text(run_dir / "summary.json", json.dumps(_jsonable(summary), indent=2))
    return summary


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float | np.floating):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value
