"""What every training run shares: its run directory (identity, lock, resume), the
final evaluation and the summary."""

from __future__ import annotations

import abc
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from socialzoo.networks.checkpoint import load_checkpoint
from socialzoo.rl.episodes import episode_seed
from socialzoo.rl.settings import TrainSettings, _plain
from socialzoo.utils.devices import cpu_copy
from socialzoo.utils.io import atomic_write_text
from socialzoo.utils.machine import StealMeter
from socialzoo.utils.run_dirs import (
    CONFIG_SECTIONS,
    RunIdentity,
    RunMismatch,
    config_diff,
    load_config,
    open_training_run,
    run_lock,
    summary_stamp,
)


class TrainingRun(abc.ABC):
    """What every trainer's run shares (the robot trainers and the learned crowd's): the
    run directory's lock, opening it (an empty directory, or a resume of the same
    identity, :func:`socialzoo.utils.run_dirs.open_training_run`), and telling a directory
    written before identity records apart by its config.

    Subclasses set ``s`` (settings with ``identity()``), ``run_dir``, ``config`` and the
    class attributes below, and implement :meth:`_load_last` and :meth:`_run_locked`.
    """

    #: The run-identity kind (``socialzoo.utils.run_dirs.CONFIG_SECTIONS``).
    KIND: str = "train"
    #: What the run is called in refusals ("... holds a training run").
    LABEL: str = "a training run"
    #: Files that mean a run directory holds such a run.
    RESULT_FILES: tuple[str, ...] = ()

    s: Any
    run_dir: Path
    config: dict

    def run(self, resume: bool = False, config_yaml: str | None = None) -> dict:
        """Train (or continue with ``resume``); returns the final summary.

        The run holds the run directory's lock throughout; it starts only in a directory
        that holds no results, and resumes only a run of the same identity
        (:mod:`socialzoo.utils.run_dirs`); ``config_yaml`` (``train.py``'s resolved config)
        is written to ``config.yaml`` once that is checked.
        """
        from socialzoo.envs.config import strict_bool

        resume = strict_bool("resume", resume)
        self._before_run()
        with run_lock(self.run_dir):
            open_training_run(self.run_dir, self.s.identity(), self.RESULT_FILES, self.LABEL,
                              resume, self._legacy_problems, config_yaml)
            return self._run_locked(resume)

    def _before_run(self) -> None:  # noqa: B027  (a hook: nothing to check by default)
        """Checks made before the directory is touched (none by default)."""

    def _legacy_problems(self) -> list[str]:
        """Why a run directory without identity record is not this run: its config.yaml
        (or, without one, its last.pt's identity) differs from this run's, field by field."""
        sections, ignore, _ = CONFIG_SECTIONS[self.KIND]
        stored = load_config(self.run_dir)
        if stored is not None:
            return config_diff(stored, self.config, sections, ignore)
        last = self.run_dir / "checkpoints" / "last.pt"
        identity = self._load_last(last).get("identity") if last.is_file() else None
        if identity is None:
            return ["config.yaml is missing"]
        return RunIdentity(self.KIND, identity["fields"]).diff(self.s.identity())

    @abc.abstractmethod
    def _load_last(self, path: Path) -> dict:
        """A checkpoint of this kind of run, checked."""

    @abc.abstractmethod
    def _run_locked(self, resume: bool) -> dict:
        """The run itself, under the directory's lock; returns the summary."""


class RunBase(TrainingRun):
    """What the robot trainers share besides: resuming from ``last.pt``, the final summary.

    Subclasses set ``s`` (:class:`TrainSettings`), ``run_dir``, ``ckpt_dir``, ``config``,
    ``timings``, ``episode``, ``best_return`` and ``best_episode``, and implement
    ``_restore(data)`` and ``_train(resumed) -> final evaluation``.

    The learner steps its crowds serially (``set_sim_threads(1)`` meanwhile) and runs
    torch with ``train.threads``: a numba thread pool beside the optimizer competes for the
    same cores, and starting it resets the OpenMP thread count torch uses.
    """

    s: TrainSettings

    RESULT_FILES = ("checkpoints/last.pt", "checkpoints/best.pt", "episodes.csv",
                    "summary.json")

    #: Episodes of each phase whose crowds are placed before a run starts.
    CROWD_PROBES = 16

    def _before_run(self) -> None:
        """ValueError before any work when the training crowd does not fit (the first
        episodes of each phase are placed as their resets would)."""
        from socialzoo.envs.core import check_layouts

        s, n = self.s, self.CROWD_PROBES
        for phase, count in (("il", s.il.episodes), ("train", s.train.episodes),
                             ("val", s.train.val_episodes), ("test", s.final_eval_episodes)):
            check_layouts(s.env, (episode_seed(s.seed, phase, k) for k in range(min(n, count))),
                          f"{phase} episode")

    def _load_last(self, path: Path) -> dict:
        return load_checkpoint(path)

    def _run_locked(self, resume: bool) -> dict:
        from socialzoo.sim import set_sim_threads, substep

        sim_threads = substep._SIM_THREADS
        set_sim_threads(1)
        torch.set_num_threads(self.s.train.threads)
        try:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            t_start = time.perf_counter()
            steal = StealMeter()
            last = self.ckpt_dir / "last.pt"
            resumed = False
            if resume and last.exists():
                self._restore(load_checkpoint(last))
                resumed = True
            elif (self.ckpt_dir / "best.pt").exists():  # a fresh run: no stale best.pt
                (self.ckpt_dir / "best.pt").unlink()
            final = self._train(resumed)
            self.timings["total_this_session"] = time.perf_counter() - t_start
            self.timings["cpu_steal_fraction_this_session"] = steal.fraction()
            summary = {"policy": self.s.policy, "episodes": self.episode,
                       **summary_stamp(self.s.identity(), self.episode),
                       "best_validation_return": None if self.best_episode is None
                       else self.best_return,
                       "best_episode": self.best_episode, "final_evaluation": final,
                       "timings_s": self.timings}
            atomic_write_text(self.run_dir / "summary.json",
                              json.dumps(_jsonable(summary), indent=2))
            return summary
        finally:
            set_sim_threads(sim_threads)

    def _training_state(self, data: dict) -> dict:
        """The resume state of a ``last.pt`` after checking it belongs to this run."""
        stored = data.get("identity")
        if stored is not None:
            diff = RunIdentity("train", stored["fields"]).diff(self.s.identity())
            if diff:
                raise RunMismatch("resume=true with options that differ from the "
                                  "checkpoint's: " + "; ".join(diff))
        saved = data.get("config")
        if saved is not None:
            sections, ignore, _ = CONFIG_SECTIONS["train"]
            diff = config_diff(saved, self.config, sections, ignore)
            if diff:
                raise RunMismatch("resume=true with options that differ from the checkpoint's: "
                                  + "; ".join(diff))
        if data["network"] != self.s.network_spec():
            raise ValueError(f"checkpoint network {data['network']} differs from this run's "
                             f"{self.s.network_spec()}")
        tr = data.get("training")
        if tr is None:
            raise ValueError("checkpoint has no training state (best.pt?): resume from last.pt")
        return tr

    def _checkpoint_payload(self) -> dict:
        """The checkpoint fields every run writes (``training`` filled in by ``last.pt``)."""
        identity = self.s.identity()
        return {"policy": self.s.policy, "network": self.s.network_spec(),
                "identity": {"hash": identity.hash, "fields": dict(identity.fields)},
                "weights": cpu_copy(dict(self.network.state_dict())),
                "env": _plain(dataclasses.asdict(self.s.env)), "config": self.config,
                "episode": self.episode, "validation": self.last_validation,
                "training": None}

    @abc.abstractmethod
    def _restore(self, data: dict) -> None:
        """Load the resume state of a checked ``last.pt``."""

    @abc.abstractmethod
    def _train(self, resumed: bool) -> dict:
        """Imitation (unless resumed) and RL; returns the final evaluation summary."""


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float):
        return None if math.isnan(value) or math.isinf(value) else value
    if isinstance(value, np.floating | np.integer):
        return _jsonable(value.item())
    return value
