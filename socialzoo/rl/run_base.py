"""What every training run shares: its run directory (identity, lock, resume from a checked
``last.pt``, stale files of an earlier attempt), ``best.pt`` and ``summary.json``; and what
the robot trainers share besides (validation, the final evaluation, the summary's fields)."""

from __future__ import annotations

import abc
import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import torch

from socialzoo.networks.checkpoint import load_checkpoint, save_checkpoint
from socialzoo.networks.registry import build_network
from socialzoo.rl.episodes import episode_seed
from socialzoo.rl.run_log import VALIDATION_COLUMNS, RunLog, summarize
from socialzoo.rl.settings import TrainSettings
from socialzoo.utils.devices import cpu_copy
from socialzoo.utils.io import plain, write_json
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
    #: Files of an earlier attempt a fresh run removes (its other files it rewrites).
    STALE_ON_FRESH: tuple[str, ...] = ("checkpoints/best.pt",)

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
        last = self.last_path
        identity = self._load_last(last).get("identity") if last.is_file() else None
        if identity is None:
            return ["config.yaml is missing"]
        return RunIdentity(self.KIND, identity["fields"]).diff(self.s.identity())

    @property
    def last_path(self) -> Path:
        """``checkpoints/last.pt``: the state a resumed run continues from."""
        return self.run_dir / "checkpoints" / "last.pt"

    @property
    def best_path(self) -> Path:
        """``checkpoints/best.pt``: the run's best weights so far."""
        return self.run_dir / "checkpoints" / "best.pt"

    def _start(self, resume: bool) -> dict | None:
        """The checked ``last.pt`` to continue from (``resume`` and one exists: it must be
        this run's, :meth:`_check_resume`); otherwise None, once the files an earlier
        attempt left (``STALE_ON_FRESH``) are removed."""
        if resume and self.last_path.is_file():
            data = self._load_last(self.last_path)
            self._check_resume(data)
            return data
        for name in self.STALE_ON_FRESH:
            (self.run_dir / name).unlink(missing_ok=True)
        return None

    def _check_resume(self, data: dict) -> None:
        """RunMismatch naming each differing field when ``last.pt`` is another setting's:
        by its identity record and by its config (a run given no config is checked by
        its identity alone)."""
        diff = []
        stored = data.get("identity")
        if stored is not None:
            diff += RunIdentity(self.KIND, stored["fields"]).diff(self.s.identity())
        saved = data.get("config")
        if saved and self.config:
            sections, ignore, _ = CONFIG_SECTIONS[self.KIND]
            diff += [d for d in config_diff(saved, self.config, sections, ignore)
                     if d not in diff]
        if diff:
            raise RunMismatch(f"cannot resume {str(self.last_path)!r}: it was trained with "
                              f"other options: " + "; ".join(diff))

    def _write_summary(self, summary: dict, rows: int) -> dict:
        """``summary.json``: ``summary`` stamped with the run's identity and the number of
        logged rows it covers (:func:`socialzoo.utils.run_dirs.summary_stamp`)."""
        summary = {**summary, **summary_stamp(self.s.identity(), rows)}
        write_json(self.run_dir / "summary.json", summary)
        return summary

    @abc.abstractmethod
    def _load_last(self, path: Path) -> dict:
        """A checkpoint of this kind of run, checked."""

    @abc.abstractmethod
    def _run_locked(self, resume: bool) -> dict:
        """The run itself, under the directory's lock; returns the summary."""


class RunBase(TrainingRun):
    """What the robot trainers share besides: their settings and run state, resuming from
    ``last.pt``, validation and ``best.pt``, the final evaluation and summary.

    Subclasses call ``super().__init__`` first (it checks the settings, seeds torch and
    loads ``il.checkpoint``), then build their network and learner, and implement
    ``_payload(training)``, ``_restore(data)`` and ``_train(resumed) -> final evaluation``.

    The learner steps its crowds serially (``set_sim_threads(1)`` meanwhile) and runs
    torch with ``train.threads``: a numba thread pool beside the optimizer competes for the
    same cores, and starting it resets the OpenMP thread count torch uses.
    """

    s: TrainSettings

    RESULT_FILES = ("checkpoints/last.pt", "checkpoints/best.pt", "episodes.csv",
                    "summary.json")

    #: Episodes of each phase whose crowds are placed before a run starts.
    CROWD_PROBES = 16

    network: torch.nn.Module

    def __init__(self, settings: TrainSettings, run_dir: str | Path,
                 config: Mapping[str, Any] | None, progress: bool, tensorboard: bool,
                 timings: tuple[str, ...]) -> None:
        """``config``: the resolved train config recorded with the run (default: the
        settings'); ``timings``: the phases whose seconds the summary reports."""
        settings.validate()
        self.s = settings
        self.run_dir = Path(run_dir)
        self.ckpt_dir = self.run_dir / "checkpoints"
        self.config = plain(dict(config)) if config is not None else settings.to_dict()
        self.progress = progress
        self.tensorboard = tensorboard
        self.timings: dict[str, float] = dict.fromkeys(timings, 0.0)
        torch.set_num_threads(settings.train.threads)
        torch.manual_seed(settings.seed)
        self.episode = 0
        self.best_return = -math.inf
        self.best_episode: int | None = None
        self.last_validation: dict | None = None
        self.il_weights = None
        if settings.il.checkpoint is not None:  # fail fast: missing file, format, layout
            data = load_checkpoint(settings.il.checkpoint)
            if data["network"] != settings.network_spec():
                raise ValueError(f"il.checkpoint {settings.il.checkpoint!r} holds the network "
                                 f"{data['network']}, this run trains {settings.network_spec()}")
            self.il_weights = data["weights"]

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
            last = self._start(resume)
            if last is not None:
                self._restore(last)
            final = self._train(resumed=last is not None)
            self.timings["total_this_session"] = time.perf_counter() - t_start
            self.timings["cpu_steal_fraction_this_session"] = steal.fraction()
            return self._write_summary(
                {"policy": self.s.policy, "episodes": self.episode,
                 "best_validation_return": None if self.best_episode is None
                 else self.best_return,
                 "best_episode": self.best_episode, "final_evaluation": final,
                 "timings_s": self.timings}, self.episode)
        finally:
            set_sim_threads(sim_threads)

    def _training_state(self, data: dict) -> dict:
        """The resume state of a ``last.pt`` (checked to be this run's by :meth:`_start`)."""
        if data["network"] != self.s.network_spec():
            raise ValueError(f"checkpoint network {data['network']} differs from this run's "
                             f"{self.s.network_spec()}")
        tr = data.get("training")
        if tr is None:
            raise ValueError("checkpoint has no training state (best.pt?): resume from last.pt")
        return tr

    # -- validation, best.pt and the final evaluation ----------------------------------------

    def _record_validation(self, tag: int, rows: list[dict], log: RunLog,
                           best_payload: Callable[[dict], dict]) -> None:
        """Log a validation of the weights of episode ``tag`` (its episode summaries
        ``rows``); a return above the best so far makes them ``best.pt``
        (``best_payload(validation)`` builds its checkpoint)."""
        summary = summarize(rows)
        validation = {"episode": tag, **summary}
        self.last_validation = validation
        log.validation({"episode": tag, **{k: summary[k] for k in VALIDATION_COLUMNS[1:]}})

        if summary["return"] > self.best_return:
            self.best_return, self.best_episode = summary["return"], tag
            save_checkpoint(self.best_path, best_payload(validation))

    def _ensure_best(self) -> None:
        """``best.pt`` of the current weights when no validation wrote one."""
        if not self.best_path.exists():
            save_checkpoint(self.best_path, self._payload(training=False))

    def _best_network(self) -> tuple[torch.nn.Module, int]:
        """(network with ``best.pt``'s weights, the episode they are from)."""
        best = load_checkpoint(self.best_path)
        network = build_network(self.s.network_spec())
        network.load_state_dict(best["weights"])
        return network, int(best["episode"])

    @staticmethod
    def _final_summary(episode: int, rows: list[dict]) -> dict:
        """The final evaluation's summary: ``best.pt`` (from ``episode``) over ``rows``."""
        return {"checkpoint": "best.pt", "checkpoint_episode": episode, **summarize(rows)}

    def _checkpoint_payload(self) -> dict:
        """The checkpoint fields every run writes (``training`` filled in by ``last.pt``)."""
        identity = self.s.identity()
        return {"policy": self.s.policy, "network": self.s.network_spec(),
                "identity": {"hash": identity.hash, "fields": dict(identity.fields)},
                "weights": cpu_copy(dict(self.network.state_dict())),
                "env": plain(dataclasses.asdict(self.s.env)), "config": self.config,
                "episode": self.episode, "validation": self.last_validation,
                "training": None}

    @abc.abstractmethod
    def _payload(self, training: bool) -> dict:
        """A checkpoint of the current weights (with the resume state when ``training``)."""

    @abc.abstractmethod
    def _restore(self, data: dict) -> None:
        """Load the resume state of a checked ``last.pt``."""

    @abc.abstractmethod
    def _train(self, resumed: bool) -> dict:
        """Imitation (unless resumed) and RL; returns the final evaluation summary."""

