"""Evaluating robot policies: the study's test protocol, resumable and on all cores.

One *setting* (policy, scenario, human model, crowd size, noise, visibility) is run for
``trials`` episodes; trial k uses seed ``seed_offset + k`` (the reference's 1000 + k), so
every policy faces the identical episodes. Results go to ``<run_dir>/episodes.csv`` (one
row per episode: the setting, the seed, the outcome and every metric of
:func:`socialzoo.metrics.episode_metrics`) and ``<run_dir>/summary.json`` (mean and 95 %
CI per metric, :func:`socialzoo.metrics.aggregate`; under ``crowd`` the crowd's own metrics,
:func:`socialzoo.metrics.crowd.aggregate_crowd`: human success, time to goal, human-human
collisions, distances, path irregularity, with the robot present). Both are written atomically;
``episodes.csv`` is rewritten as episodes finish, so a killed run keeps what it finished
and the same call later runs only the missing trials.

A run directory holds one setting: :func:`evaluate` takes its lock, and resumes only when
the directory's identity record (:mod:`socialzoo.utils.run_dirs`: every env field, the
policy and its parameters, the checkpoint's content hash, the seed offset) matches the
requested setting; otherwise it refuses, naming each differing field. ``summary.json``
is written after the rows it summarises and states their count and the setting's hash.
``timing.json`` (:mod:`socialzoo.utils.timing`) records the wall time each process spent on
the trials, kept apart from the results.
"""

from __future__ import annotations

import atexit
import concurrent.futures as futures
import csv
import io
import math
import multiprocessing
import multiprocessing.connection
import os
import threading
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from socialzoo.envs.identity import env_defaults, env_fields
from socialzoo.metrics import METRIC_NAMES, aggregate
from socialzoo.metrics.crowd import CROWD_METRICS, aggregate_crowd, crowd_metrics
from socialzoo.utils.io import atomic_write_text, write_json
from socialzoo.utils.run_dirs import (
    CONFIG_SECTIONS,
    RunIdentity,
    config_diff,
    file_sha256,
    load_config,
    open_run,
    run_lock,
    summary_stamp,
)
from socialzoo.utils.timing import RunTiming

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
        if isinstance(self.seed_offset, bool) or not isinstance(self.seed_offset, int) \
                or self.seed_offset < 0:
            raise ValueError(f"seed_offset must be an integer >= 0, got {self.seed_offset!r}")
        if self.checkpoint is not None and not isinstance(self.checkpoint, str | os.PathLike):
            raise ValueError(f"checkpoint must be a path or None, got {self.checkpoint!r}")
        if self.checkpoint is not None:
            object.__setattr__(self, "checkpoint", os.fspath(self.checkpoint))

    def identity(self) -> RunIdentity:
        """What a run directory of this setting holds (:mod:`socialzoo.utils.run_dirs`):
        every env field, the policy and its parameters, the checkpoint's content hash and
        the seed offset; the trials are its extent."""
        from socialzoo.envs.config import EnvConfig

        fields = {"policy": self.policy, "policy_params": dict(self.policy_params),
                  "checkpoint_sha256": None if self.checkpoint is None
                  else file_sha256(self.checkpoint),
                  "seed_offset": self.seed_offset,
                  **env_fields(EnvConfig.from_kwargs(**self.env))}
        return RunIdentity("evaluate", fields, {"trials": self.trials}, env_defaults())

    def row_prefix(self) -> dict[str, Any]:
        from socialzoo.envs.config import EnvConfig

        cfg = EnvConfig.from_kwargs(**self.env)
        return {"policy": self.policy, "checkpoint": self.checkpoint or "",
                "scenario": cfg.scenario, "human_model": cfg.human_model_name,
                "n_humans": cfg.n_humans, "noise": cfg.noise,
                "robot_visible": cfg.robot_visible}


def setting_from_config(cfg: Any) -> EvalSetting:
    """The EvalSetting of a resolved ``evaluate.py`` config; ValueError naming a bad option
    (booleans must be true or false, counts integers; ``human_policy=...`` and
    ``+env.human_policy=...`` both given with different values)."""
    from omegaconf import OmegaConf

    from socialzoo.envs.config import options_from_hydra, strict_bool

    env = options_from_hydra(cfg, noise=cfg.noise,
                             robot_visible=strict_bool("robot_visible", cfg.robot_visible))
    return EvalSetting(policy=cfg.policy.name, env=env, trials=cfg.trials,
                       seed_offset=cfg.seed_offset, checkpoint=cfg.checkpoint,
                       policy_params=OmegaConf.to_container(cfg.policy.params, resolve=True))


def check_run_options(workers: Any, save_episodes: Any, progress: Any,
                      device: Any = "cpu", batch_size: Any = 1) -> None:
    """ValueError naming a bad ``workers`` / ``save_episodes`` / ``progress`` / ``device``
    (CUDA asked for where there is none included) / ``batch_size``."""
    from socialzoo.envs.config import strict_bool
    from socialzoo.utils.devices import resolve_device

    resolve_device(device)
    for name, value, low in (("workers", workers, 1), ("save_episodes", save_episodes, 0),
                             ("batch_size", batch_size, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    strict_bool("progress", progress)


def build(setting: EvalSetting, device: str = "cpu"):
    """The env and the robot policy of a setting; fails fast on bad config.

    ``device``: where a learned policy's network runs (:func:`socialzoo.utils.devices.on_device`:
    it takes and gives CPU tensors, so the policy is unchanged); baselines have none. The
    env, the simulator and a learned crowd stay on the CPU."""
    from socialzoo.envs.parallel import SocialNavParallelEnv
    from socialzoo.policies import make_policy
    from socialzoo.utils.devices import on_device

    env = SocialNavParallelEnv(**dict(setting.env))
    options = dict(setting.policy_params)
    if setting.checkpoint is not None:
        options["checkpoint"] = setting.checkpoint
    policy = make_policy(setting.policy, **options)
    from torch import nn

    if isinstance(getattr(policy, "network", None), nn.Module):
        policy.network = on_device(policy.network, device)
    if hasattr(policy, "bind"):  # learned policies may query the crowd's own motion model
        policy.bind(env.core)
    policy.reset(env.config)  # validates the policy against the env (action type, layout)
    return env, policy


def look_ahead(policy: Any) -> str | None:
    """How a value policy's look-ahead predicts the humans' next state ("model": the crowd's
    own motion model, the reference's test protocol; "constant_velocity": from the
    observation), None for a policy without one (baselines, actor-critic LSTM-RL)."""
    return getattr(policy, "predictor_name", None)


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
                save_episodes: int, device: str = "cpu",
                batch_size: int = 1) -> list[dict[str, Any]]:
    """Worker task: run the given trial indices of one setting, ``batch_size`` of them in
    lockstep (:mod:`socialzoo.experiments.lockstep`) where the setting allows it; the saved trials
    (GIF, figure, attention) always one at a time."""
    import torch

    from socialzoo.experiments.lockstep import run_lockstep, supports_lockstep

    torch.set_num_threads(1)  # one core per worker: the workers already use them all
    env, policy = build(setting, device)
    prefix = {**setting.row_prefix(), **policy.training_setting()}
    rows = []
    if batch_size > 1 and not supports_lockstep(env.config, policy):
        saved = episode_dir is not None
        batched = [k for k in trials if not (saved and k < save_episodes)]
        trials = [k for k in trials if saved and k < save_episodes]
        seeds = [setting.seed_offset + k for k in batched]
        for trial, seed, row in zip(batched, seeds,
                                    run_lockstep(env.config, policy, seeds, batch_size),
                                    strict=True):
            rows.append({**prefix, "trial": trial, "seed": seed, **row})
        if trials and hasattr(policy, "bind"):
            policy.bind(env.core)  # the saved trials play on the ParallelEnv again
    for trial in trials:
        seed = setting.seed_offset + trial
        save = episode_dir is not None and trial < save_episodes
        attention: list | None = [] if save else None
        row, record = run_episode(env, policy, seed, attention)
        rows.append({**prefix, "trial": trial, "seed": seed, **row})
        if save:
            _save_episode(record, env, Path(episode_dir), trial, attention)
    return rows


def _timed_trials(*args: Any) -> tuple[list[dict[str, Any]], float]:
    """Worker task: :func:`_run_trials` and the CPU seconds it used in this process."""
    start = time.process_time()
    rows = _run_trials(*args)
    return rows, time.process_time() - start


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
        reader = csv.DictReader(handle)
        missing = [c for c in ("trial", "seed", "outcome") if c not in (reader.fieldnames or ())]
        if missing:
            raise ValueError(f"{path} is not an episodes table: its header lacks {missing}")
        for raw in reader:
            line = reader.line_num
            if None in raw or any(v is None for v in raw.values()):
                raise ValueError(f"{path}, line {line}: the row has "
                                 f"{len([v for v in raw.values() if v is not None])} fields, "
                                 f"the header {len(reader.fieldnames)} (truncated or damaged "
                                 f"file: delete that row and rerun to redo it)")
            try:
                rows.append({k: _parse(k, v) for k, v in raw.items()})
            except ValueError as exc:
                raise ValueError(f"{path}, line {line}: {exc} (damaged file: delete that row "
                                 f"and rerun to redo it)") from None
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
                                            mp_context=multiprocessing.get_context("spawn"),
                                            initializer=_exit_with_parent)
        _POOL_WORKERS = workers
        atexit.register(_shutdown_pool)
    return _POOL


def _exit_with_parent() -> None:
    """Worker initializer: end this worker as soon as its parent process is gone (killed
    parents would otherwise leave their workers running as orphans)."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _shutdown_pool() -> None:
    """Stop the kept pool before the interpreter tears its modules down (otherwise the
    executor's cleanup callback fails noisily at exit)."""
    global _POOL
    if _POOL is not None:
        _POOL.shutdown()
        _POOL = None


def evaluate(setting: EvalSetting, run_dir: str | os.PathLike, workers: int = 1,
             save_episodes: int = 0, progress: bool = True, chunk: int = 5,
             config: Mapping[str, Any] | None = None, device: str = "cpu",
             batch_size: int = 1) -> dict[str, Any]:
    """Run (or finish) the trials of ``setting``; write and return the summary.

    Args:
        run_dir: where ``episodes.csv``, ``summary.json``, ``identity.json`` and
            ``episodes/`` go; it must hold no other setting (:class:`~socialzoo.utils.run_dirs.
            RunMismatch` names the differing fields) and no other writer
            (:class:`~socialzoo.utils.run_dirs.RunLocked` names its PID).
        workers: worker processes (1: in this process).
        save_episodes: save the first N trials as GIF + trajectory figure.
        progress: show a progress bar (tqdm) with ETA.
        chunk: trials per worker task.
        config: the resolved ``evaluate.py`` config: written to ``config.yaml`` once the
            directory checks out, and what a directory written before identity records
            is checked against.
        device: where a learned policy's network runs ("cpu", "cuda", "cuda:N"; checked
            before anything runs). Not part of the setting: the same trials on any device
            (to float round-off).
        batch_size: trials stepped together through the batched core, one policy call for
            all of them per step (:mod:`socialzoo.experiments.lockstep`; 1: one episode at a
            time). Not part of the setting: the same episodes, bit-identical for the baselines, for
            learned policies to the float32 summation order of a batched forward. A task
            holds at least ``batch_size`` trials.
    """
    check_run_options(workers, save_episodes, progress, device, batch_size)
    run_dir = Path(run_dir)
    with run_lock(run_dir):
        return _evaluate_locked(setting, run_dir, workers, save_episodes, progress,
                                max(chunk, batch_size), config, str(device), batch_size)


def _legacy_problems(setting: EvalSetting, run_dir: Path,
                     config: Mapping[str, Any] | None) -> list[str]:
    """Why the results of a directory without identity record are not this setting's."""
    problems = []
    path = run_dir / "episodes.csv"
    prefix = setting.row_prefix()
    for row in read_episodes(path):
        wrong = [f"{k}: stored {row.get(k)!r}, requested {v!r}" for k, v in prefix.items()
                 if row.get(k) != v]
        if row["seed"] != setting.seed_offset + row["trial"]:
            wrong.append(f"seed_offset: stored {row['seed'] - row['trial']}, requested "
                         f"{setting.seed_offset}")
        if wrong:
            problems.append(f"episodes.csv trial {row['trial']}: " + ", ".join(wrong))
            break
    if setting.checkpoint is not None and path.exists() and Path(setting.checkpoint).exists() \
            and Path(setting.checkpoint).stat().st_mtime > path.stat().st_mtime:
        problems.append(f"checkpoint {setting.checkpoint} is newer than episodes.csv (retrained "
                        f"since)")
    if config is not None:
        stored = load_config(run_dir)
        if stored is None:
            problems.append("config.yaml is missing")
        else:
            sections, ignore, _ = CONFIG_SECTIONS["evaluate"]
            problems += config_diff(stored, config, sections, ignore)
    return problems


def adoption_identity(run_dir: Path, config: Mapping[str, Any]) -> tuple[RunIdentity, list]:
    """(identity, problems) of an evaluate directory written before identity records, from
    its ``config.yaml`` (``python -m socialzoo.run_identity adopt``)."""
    from omegaconf import OmegaConf

    setting = setting_from_config(OmegaConf.create(dict(config)))
    return setting.identity(), _legacy_problems(setting, Path(run_dir), None)


def _evaluate_locked(setting: EvalSetting, run_dir: Path, workers: int, save_episodes: int,
                     progress: bool, chunk: int, config: Mapping[str, Any] | None,
                     device: str = "cpu", batch_size: int = 1) -> dict[str, Any]:
    env, policy = build(setting, device)  # fail fast, before any episode runs
    from socialzoo.envs.core import check_layouts

    check_layouts(env.config, (setting.seed_offset + k for k in range(setting.trials)),
                  "trial")
    identity = setting.identity()
    open_run(run_dir, identity, ("episodes.csv", "summary.json"),
             legacy=lambda: _legacy_problems(setting, run_dir, config),
             fresh_hint=f"Evaluate into another directory (hydra.run.dir=...) or delete "
                        f"{run_dir} to start fresh")
    path = run_dir / "episodes.csv"
    rows = [r for r in read_episodes(path) if r["trial"] < setting.trials]
    done = {r["trial"] for r in rows}
    todo = [k for k in range(setting.trials) if k not in done]
    if config is not None and (todo or not (run_dir / "config.yaml").exists()):
        # the config of the process that runs trials: a finished setting checked again
        # (a sweep restarted from another commit) keeps the record of what ran it
        from omegaconf import OmegaConf

        atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(OmegaConf.create(
            dict(config))))
    if todo and (run_dir / "summary.json").exists():  # it would describe fewer trials
        (run_dir / "summary.json").unlink()
    timing = RunTiming(run_dir, fresh=not done) if todo else None
    episode_dir = str(run_dir / "episodes") if save_episodes > 0 else None
    tasks = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=setting.trials, initial=len(done), unit="ep",
                   desc=f"{setting.policy} {dict(setting.env).get('scenario', 'cc')}")
    try:
        if workers <= 1:
            results: Iterable[tuple[list[dict], float]] = (
                _timed_trials(setting, t, episode_dir, save_episodes, device, batch_size)
                for t in tasks)
        else:
            pool = _pool(workers)
            pending = [pool.submit(_timed_trials, setting, t, episode_dir, save_episodes,
                                   device, batch_size) for t in tasks]
            results = (f.result() for f in futures.as_completed(pending))
        for new_rows, cpu_s in results:
            rows.extend(new_rows)
            write_episodes(path, rows)
            if timing is not None:
                timing.advance(len(new_rows), cpu_s)
            if bar is not None:
                bar.update(len(new_rows))
    finally:
        if bar is not None:
            bar.close()
    rows.sort(key=lambda r: r["trial"])  # aggregates in trial order, whatever finished first
    summary = {"setting": {**setting.row_prefix(), "trials": setting.trials,
                           "seed_offset": setting.seed_offset,
                           "look_ahead": look_ahead(policy)},
               **summary_stamp(identity, len(rows)),
               **summarize_rows(rows)}
    write_json(run_dir / "summary.json", summary)
    return summary


