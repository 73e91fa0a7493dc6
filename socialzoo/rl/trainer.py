"""The value-based learner: imitation warm start, then the reference's RL schedule.

:class:`Trainer` runs one training run into a run directory (what ``train.py`` calls):

1. **Imitation learning** (``il``): ``il.episodes`` demonstrator episodes (the robot moved
   by the crowd's own model, :mod:`socialzoo.rl.episodes`) enter memory with discounted
   Monte-Carlo value targets; then ``il.epochs`` passes over the memory, SGD (momentum
   0.9) at ``il.lr``; the result is ``checkpoints/il.pt``. ``il.checkpoint=PATH`` starts
   from such weights instead (with an empty memory, as the reference reusing its
   ``il_model.pth``).
2. **RL**: for every episode k: ε_k (0.5 -> 0.1 linearly over 4,000 episodes), validation
   of the current network every ``val_interval`` episodes (before collecting episode k,
   as the reference), one ε-greedy look-ahead episode (only successes and collisions
   enter memory, with targets per ``targets``), ``batches_per_episode`` batches of
   ``batch_size`` (a fresh SGD at ``train.lr``), the target network refreshed every
   ``target_update_interval`` episodes, ``last.pt`` every ``checkpoint_interval``
   episodes, ``best.pt`` at the best validation return.

With ``collector="process"`` and ``policy_lag=1`` episode k + 1 is collected in a worker
process, with the weights from before the updates of episode k, while those updates run
here (a one-episode policy lag; everything else — the updates per episode, the moment
targets are computed, the target-network and ε schedules — is unchanged). ``policy_lag=0``
is the reference order. Either way the run is a function of its options and seed: every
episode has its own seed, the memory samples from its own generator, and ``resume=true``
continues from ``last.pt`` to the same numbers as an uninterrupted run.
"""

from __future__ import annotations

import abc
import csv
import dataclasses
import functools
import io
import json
import logging
import math
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from socialzoo.envs.config import EnvConfig, options_from_hydra
from socialzoo.envs.identity import env_defaults, env_fields
from socialzoo.networks.checkpoint import build_network, load_checkpoint, save_checkpoint
from socialzoo.networks.numerics import flush_denormals
from socialzoo.rl.actor_critic import ActorCriticSettings
from socialzoo.rl.collector import CollectorSpec, InlineCollector, ProcessCollector, flat_weights
from socialzoo.rl.episodes import EpisodeData, discounted_returns, episode_seed
from socialzoo.rl.loss import ValueLoss
from socialzoo.rl.memory import ValueMemory
from socialzoo.rl.optim import FlatSGD
from socialzoo.utils.devices import cpu_copy, resolve_device
from socialzoo.utils.io import atomic_write_text
from socialzoo.utils.machine import StealMeter
from socialzoo.utils.run_dirs import (
    CONFIG_SECTIONS,
    RunIdentity,
    RunMismatch,
    config_diff,
    file_sha256,
    load_config,
    open_training_run,
    run_lock,
    summary_stamp,
)

TRAINABLE = ("cadrl", "sarl", "lstm_rl_value", "lstm_rl")
#: Trained by the actor-critic learner (:mod:`socialzoo.rl.ac_trainer`), not the look-ahead.
ACTOR_CRITIC = ("lstm_rl",)
EPISODE_COLUMNS = ("episode", "outcome", "success", "collision", "timeout", "return", "steps",
                   "time_to_goal", "epsilon", "loss", "memory", "return_ma", "success_ma",
                   "wall_s")
VALIDATION_COLUMNS = ("episode", "success", "collision", "timeout", "return", "time_to_goal")


@dataclass
class ILSettings:
    episodes: int = 3000
    epochs: int = 50
    lr: float = 0.01
    momentum: float = 0.9
    batch_size: int = 100
    safety_space: float = 0.15
    demonstrator: str = "crowd_model"
    slots: int = 32
    checkpoint: str | None = None  # warm start from this checkpoint's weights instead


@dataclass
class RLSettings:
    episodes: int = 10000
    lr: float = 0.001
    momentum: float = 0.9
    batch_size: int = 100
    batches_per_episode: int = 100
    capacity: int = 100_000
    target_update_interval: int = 50
    epsilon_start: float = 0.5
    epsilon_end: float = 0.1
    epsilon_decay: int = 4000
    val_interval: int = 1000
    val_episodes: int = 100
    checkpoint_interval: int = 200
    targets: str = "at_insert"
    predictor: str = "model"
    collector: str = "process"
    policy_lag: int = 1
    threads: int = 1


@dataclass
class TrainSettings:
    """Everything a run depends on (``train.py`` builds it from the Hydra config)."""

    policy: str = "sarl"
    network: dict = field(default_factory=dict)
    env: EnvConfig = field(default_factory=EnvConfig)
    seed: int = 0
    il: ILSettings = field(default_factory=ILSettings)
    train: RLSettings = field(default_factory=RLSettings)
    ac: ActorCriticSettings = field(default_factory=ActorCriticSettings)
    final_eval_episodes: int = 100
    max_training_humans: int | None = None
    #: Where the network, its optimizer, the replay memory and the loss live: "cpu",
    #: "cuda" or "cuda:N" (the simulator and the collectors stay on the CPU). Not part of
    #: the run's identity.
    device: str = "cpu"

    def validate(self) -> None:
        """ValueError naming the first bad option (types first: a string where a number or
        a boolean belongs, a float seed, NaN rates)."""
        for section, obj in (("", self), ("il.", self.il), ("train.", self.train),
                             ("ac.", self.ac)):
            check_field_types(obj, section)
        resolve_device(self.device)
        if self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.final_eval_episodes < 0:
            raise ValueError(f"final_eval_episodes must be >= 0, got {self.final_eval_episodes!r}")
        for name, value in (("il.lr", self.il.lr), ("train.lr", self.train.lr)):
            if not value > 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name, value in (("il.momentum", self.il.momentum),
                            ("train.momentum", self.train.momentum)):
            if not 0 <= value < 1:
                raise ValueError(f"{name} must be in [0, 1), got {value!r}")
        if self.il.safety_space < 0:
            raise ValueError(f"il.safety_space must be >= 0 (m), got {self.il.safety_space!r}")
        if self.train.epsilon_decay < 1:
            raise ValueError(f"train.epsilon_decay must be >= 1 (episodes), got "
                             f"{self.train.epsilon_decay!r}")
        if self.train.val_episodes < 0:
            raise ValueError(f"train.val_episodes must be >= 0, got {self.train.val_episodes!r}")
        if self.policy not in TRAINABLE:
            raise ValueError(f"policy {self.policy!r} is not trainable by train.py; "
                             f"trainable policies: {list(TRAINABLE)}")
        if self.max_training_humans is not None and self.env.n_humans > self.max_training_humans:
            raise ValueError(f"policy {self.policy!r} is trained with at most "
                             f"{self.max_training_humans} human(s) (the reference trains CADRL "
                             f"with one); got n_humans={self.env.n_humans}")
        if self.env.n_humans < 1:
            raise ValueError("training needs n_humans >= 1 (the value networks score "
                             "robot-human pairs)")
        env = self.env
        if env.reward_mode != "lookahead" or env.action_type != "discrete" \
                or env.robot_kinematics != "holonomic":
            raise ValueError("the training env is the reference's: reward_mode='lookahead', "
                             "action_type='discrete', robot_kinematics='holonomic'; got "
                             f"{env.reward_mode!r}, {env.action_type!r}, {env.robot_kinematics!r}")
        t = self.train
        checks = {
            "train.targets": (t.targets, ("at_insert", "at_sample")),
            "train.predictor": (t.predictor, ("model", "constant_velocity")),
            "train.collector": (t.collector, ("process", "inline")),
            "train.policy_lag": (t.policy_lag, (0, 1)),
            "il.demonstrator": (self.il.demonstrator, ("crowd_model", "orca")),
        }
        for name, (value, options) in checks.items():
            if value not in options:
                raise ValueError(f"{name} must be one of {options}, got {value!r}")
        if t.collector == "inline" and t.policy_lag:
            raise ValueError("train.policy_lag=1 needs train.collector=process")
        for name in ("episodes", "batch_size", "batches_per_episode", "capacity",
                     "target_update_interval", "val_interval", "checkpoint_interval",
                     "threads"):
            if getattr(t, name) < (0 if name == "episodes" else 1):
                raise ValueError(f"train.{name} must be >= 1, got {getattr(t, name)!r}")
        if self.il.episodes < 0 or self.il.epochs < 0 or self.il.batch_size < 1:
            raise ValueError("il.episodes and il.epochs must be >= 0, il.batch_size >= 1")
        if not 0 <= t.epsilon_end <= 1 or not 0 <= t.epsilon_start <= 1:
            raise ValueError("epsilon_start and epsilon_end must be in [0, 1]")
        if self.policy in ACTOR_CRITIC:
            self.ac.validate()
        build_network(self.network_spec())

    def network_spec(self) -> dict:
        return {"kind": self.policy, "dims": dict(self.network)}

    def identity(self) -> RunIdentity:
        """What a run directory of these settings holds (:mod:`socialzoo.utils.run_dirs`):
        policy, network, seed, every env field and the schedule (the imitation warm
        start by its content hash); not the lockstep batch sizes, threads or device. The RL
        episodes and the final evaluation's size are its extent (a longer schedule
        continues the same run; the final evaluation is redone by every session)."""
        il = dataclasses.asdict(self.il)
        del il["slots"]
        if il["checkpoint"] is not None:
            il["checkpoint"] = "sha256:" + file_sha256(il["checkpoint"])
        train = dataclasses.asdict(self.train)
        del train["episodes"], train["threads"]
        fields = {"policy": self.policy, "network": self.network_spec(), "seed": self.seed,
                  "max_training_humans": self.max_training_humans,
                  **{f"il.{k}": v for k, v in il.items()},
                  **{f"train.{k}": v for k, v in train.items()},
                  **env_fields(self.env)}
        if self.policy in ACTOR_CRITIC:
            ac = dataclasses.asdict(self.ac)
            del ac["slots"]
            fields.update({f"ac.{k}": v for k, v in ac.items()})
        return RunIdentity("train", fields, {"episodes": self.train.episodes,
                                             "final_eval_episodes": self.final_eval_episodes},
                           env_defaults())

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["env"] = _plain(dataclasses.asdict(self.env))
        return _plain(d)


def settings_from_config(cfg: Any) -> TrainSettings:
    """TrainSettings of a resolved ``train.py`` config; ValueError naming a bad option."""
    from omegaconf import OmegaConf

    policy = cfg.policy.name
    if policy not in TRAINABLE:
        raise ValueError(f"policy {policy!r} is not trainable by train.py; trainable "
                         f"policies: {list(TRAINABLE)}")
    env = EnvConfig.from_kwargs(**options_from_hydra(cfg))  # env.* options win
    sections = {}
    for name, cls in (("il", ILSettings), ("train", RLSettings), ("ac", ActorCriticSettings)):
        options = OmegaConf.to_container(cfg.get(name, {}), resolve=True) or {}
        known = {f for f in cls.__dataclass_fields__}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown {name} option(s) {unknown}; valid: {sorted(known)}")
        sections[name] = cls(**options)
    return TrainSettings(policy=policy,
                         network=OmegaConf.to_container(cfg.policy.network, resolve=True),
                         env=env, seed=cfg.seed, il=sections["il"],
                         train=sections["train"], ac=sections["ac"],
                         final_eval_episodes=cfg.final_eval_episodes,
                         max_training_humans=cfg.policy.get("max_training_humans"),
                         device=cfg.get("device", "cpu"))


def adoption_identity(run_dir: Path, config: Mapping[str, Any]) -> tuple[RunIdentity, list]:
    """(identity, problems) of a train directory written before identity records, from
    its ``config.yaml`` (``python -m socialzoo.run_identity adopt``): its ``last.pt`` must
    hold the same config."""
    from omegaconf import OmegaConf

    settings = settings_from_config(OmegaConf.create(dict(config)))
    settings.validate()
    problems = []
    last = Path(run_dir) / "checkpoints" / "last.pt"
    if last.exists():
        saved = load_checkpoint(last).get("config")
        sections, ignore, _ = CONFIG_SECTIONS["train"]
        if saved is not None:
            problems += [f"last.pt {d}" for d in config_diff(saved, config, sections, ignore)]
    return settings.identity(), problems


def check_field_types(obj: Any, section: str = "") -> None:
    """ValueError naming a dataclass field whose value is not of its annotated type: int
    (not bool, not 1.5), float (a finite real number), bool (true / false only), str, or
    those ``| None``."""
    from socialzoo.envs.config import strict_bool

    for f in dataclasses.fields(obj):
        kinds = str(f.type).replace(" ", "").split("|")
        value = getattr(obj, f.name)
        name = f"{section}{f.name}"
        if value is None and "None" in kinds:
            continue
        if kinds[0] == "bool":
            setattr(obj, f.name, strict_bool(name, value))
        elif kinds[0] == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{name} must be an integer, got {value!r}")
        elif kinds[0] == "float":
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        elif kinds[0] == "str":
            if not isinstance(value, str):
                raise ValueError(f"{name} must be a string, got {value!r}")


def epsilon_at(episode: int, start: float = 0.5, end: float = 0.1, decay: int = 4000) -> float:
    """The reference's ε: linear from ``start`` to ``end`` over ``decay`` episodes."""
    if decay <= 0 or episode >= decay:
        return float(end)
    return float(start + (end - start) / decay * episode)


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


# ------------------------------------------------------------------------------------------


class RunLog:
    """CSV (episodes.csv, validation.csv, il.csv) and optional TensorBoard logging."""

    def __init__(self, run_dir: Path, start_episode: int, tensorboard: bool) -> None:
        self.run_dir = run_dir
        self.rows: list[dict] = [r for r in _read_csv(run_dir / "episodes.csv")
                                 if int(r["episode"]) < start_episode]
        self.val_rows: list[dict] = [r for r in _read_csv(run_dir / "validation.csv")
                                     if int(r["episode"]) < start_episode]
        self.writer = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError:  # the optional tensorboard package is not installed
                logging.getLogger(__name__).warning(
                    "tensorboard is not installed (pip install tensorboard): logging to CSV "
                    "only")
            else:
                self.writer = SummaryWriter(str(run_dir / "tensorboard"),
                                            purge_step=start_episode)
        self._dirty = 0

    def scalar(self, tag: str, value: float, step: int) -> None:
        if self.writer is not None and value is not None and math.isfinite(value):
            self.writer.add_scalar(tag, value, step)

    def episode(self, row: dict) -> None:
        self.rows.append(row)
        k = int(row["episode"])
        for key in ("return", "success", "collision", "timeout", "epsilon", "loss",
                    "return_ma", "success_ma", "time_to_goal"):
            self.scalar(f"train/{key}", float(row[key]), k)
        self._dirty += 1

    def validation(self, row: dict) -> None:
        self.val_rows.append(row)
        self.val_rows.sort(key=lambda r: int(r["episode"]))
        for key in VALIDATION_COLUMNS[1:]:
            self.scalar(f"val/{key}", float(row[key]), int(row["episode"]))
        self.flush()

    def flush(self) -> None:
        _write_csv(self.run_dir / "episodes.csv", EPISODE_COLUMNS, self.rows)
        _write_csv(self.run_dir / "validation.csv", VALIDATION_COLUMNS, self.val_rows)
        if self.writer is not None:
            self.writer.flush()
        self._dirty = 0

    def close(self) -> None:
        self.flush()
        if self.writer is not None:
            self.writer.close()


def _read_csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _write_csv(path: Path, columns: tuple[str, ...], rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _fmt(v) for k, v in row.items()})
    atomic_write_text(path, buffer.getvalue())


def _fmt(value: Any) -> Any:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return value


def summarize(rows: list[dict]) -> dict:
    """Success/collision/timeout rates, mean return and time to goal of episode summaries."""
    n = len(rows)
    if n == 0:
        return {"episodes": 0}
    outcomes = [r["outcome"] for r in rows]
    ttg = [r["time_to_goal"] for r in rows if r["outcome"] == "success"]
    return {"episodes": n,
            "success": outcomes.count("success") / n,
            "collision": outcomes.count("collision") / n,
            "timeout": outcomes.count("timeout") / n,
            "return": float(np.mean([r["return"] for r in rows])),
            "time_to_goal": float(np.mean(ttg)) if ttg else math.nan}


# ------------------------------------------------------------------------------------------


class RunBase(abc.ABC):
    """What every training run shares: the run directory, resuming, the final summary.

    Subclasses set ``s`` (:class:`TrainSettings`), ``run_dir``, ``ckpt_dir``, ``config``,
    ``timings``, ``episode``, ``best_return`` and ``best_episode``, and implement
    ``_restore(data)`` and ``_train(resumed) -> final evaluation``.
    """

    s: TrainSettings

    #: Files that mean a run directory holds a training run.
    RESULT_FILES = ("checkpoints/last.pt", "checkpoints/best.pt", "episodes.csv",
                    "summary.json")

    def run(self, resume: bool = False, config_yaml: str | None = None) -> dict:
        """Train (or continue with ``resume``); returns the final summary.

        The run holds the run directory's lock throughout; it starts only in a directory
        that holds no results, and resumes only a run of the same identity
        (:mod:`socialzoo.utils.run_dirs`); ``config_yaml`` (``train.py``'s resolved config)
        is written to ``config.yaml`` once that is checked.

        The learner steps its crowds serially (``set_sim_threads(1)`` meanwhile) and runs
        torch with ``train.threads``: a numba thread pool beside the optimizer competes
        for the same cores, and starting it resets the OpenMP thread count torch uses.
        """
        from socialzoo.envs.config import strict_bool

        resume = strict_bool("resume", resume)
        self._check_crowds()
        with run_lock(self.run_dir):
            self._open(resume, config_yaml)
            return self._run_locked(resume)

    #: Episodes of each phase whose crowds are placed before a run starts.
    CROWD_PROBES = 16

    def _check_crowds(self) -> None:
        """ValueError before any work when the training crowd does not fit (the first
        episodes of each phase are placed as their resets would)."""
        from socialzoo.envs.core import check_layouts

        s, n = self.s, self.CROWD_PROBES
        for phase, count in (("il", s.il.episodes), ("train", s.train.episodes),
                             ("val", s.train.val_episodes), ("test", s.final_eval_episodes)):
            check_layouts(s.env, (episode_seed(s.seed, phase, k) for k in range(min(n, count))),
                          f"{phase} episode")

    def _open(self, resume: bool, config_yaml: str | None) -> None:
        open_training_run(self.run_dir, self.s.identity(), self.RESULT_FILES,
                          "a training run", resume, self._legacy_problems, config_yaml)

    def _legacy_problems(self) -> list[str]:
        """Why a run directory without identity record is not this run: its config.yaml
        (and its last.pt's config) differ from this run's config, field by field."""
        sections, ignore, _ = CONFIG_SECTIONS["train"]
        stored = load_config(self.run_dir)
        if stored is not None:
            return config_diff(stored, self.config, sections, ignore)
        last = self.ckpt_dir / "last.pt"
        identity = load_checkpoint(last).get("identity") if last.is_file() else None
        if identity is None:
            return ["config.yaml is missing"]
        return RunIdentity("train", identity["fields"]).diff(self.s.identity())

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


class Trainer(RunBase):
    """One training run (see the module docstring)."""

    def __init__(self, settings: TrainSettings, run_dir: str | Path,
                 config: Mapping[str, Any] | None = None, progress: bool = True,
                 tensorboard: bool = True) -> None:
        settings.validate()
        self.s = settings
        self.run_dir = Path(run_dir)
        self.ckpt_dir = self.run_dir / "checkpoints"
        self.config = _plain(dict(config)) if config is not None else settings.to_dict()
        self.progress = progress
        self.tensorboard = tensorboard
        self.timings: dict[str, float] = {"il_collect": 0.0, "il_train": 0.0, "rl_wait": 0.0,
                                          "rl_update": 0.0, "rl_other": 0.0}
        torch.set_num_threads(settings.train.threads)
        torch.manual_seed(settings.seed)
        self.device = resolve_device(settings.device)
        self.network = build_network(settings.network_spec()).to(self.device)
        self.loss = ValueLoss(self.network, settings.env.discount, settings.train.targets)
        self.memory = ValueMemory(settings.train.capacity, settings.train.targets,
                                  torch.Generator().manual_seed(settings.seed), self.device)
        self.optimizer: FlatSGD | None = None
        self.episode = 0
        self.best_return = -math.inf
        self.best_episode: int | None = None
        self.inflight: dict | None = None
        self.pending_val: dict[int, torch.Tensor] = {}
        t = settings.train
        self.val_seeds = [episode_seed(settings.seed, "val", k) for k in range(t.val_episodes)]
        self.test_seeds = [episode_seed(settings.seed, "test", k)
                           for k in range(settings.final_eval_episodes)]
        self.last_validation: dict | None = None
        self.il_weights = None
        if settings.il.checkpoint is not None:  # fail fast: missing file, format, layout
            data = load_checkpoint(settings.il.checkpoint)
            if data["network"] != settings.network_spec():
                raise ValueError(f"il.checkpoint {settings.il.checkpoint!r} holds the network "
                                 f"{data['network']}, this run trains {settings.network_spec()}")
            self.il_weights = data["weights"]

    # -- helpers ---------------------------------------------------------------------------

    def epsilon(self, episode: int) -> float:
        t = self.s.train
        return epsilon_at(episode, t.epsilon_start, t.epsilon_end, t.epsilon_decay)

    def _spec(self) -> CollectorSpec:
        return CollectorSpec(config=self.s.env,
                             network_factory=functools.partial(build_network,
                                                               self.s.network_spec()),
                             seed=self.s.seed, predictor=self.s.train.predictor,
                             demo_slots=self.s.il.slots, safety_space=self.s.il.safety_space,
                             demonstrator=self.s.il.demonstrator, threads=1)

    def _entries(self, ep: EpisodeData, values: torch.Tensor) -> TensorDict:
        t = ep.steps
        data = {"state": ep.states, "value": values}
        if self.s.train.targets == "at_sample":
            nxt = torch.cat([ep.states[1:], ep.states[-1:]])
            terminal = torch.zeros(t, 1, dtype=torch.bool)
            terminal[-1] = True
            data.update(reward=torch.as_tensor(ep.rewards, dtype=torch.float32).unsqueeze(-1),
                        next_state=nxt, terminal=terminal)
        return TensorDict(data, batch_size=[t])

    def _payload(self, training: bool) -> dict:
        payload = self._checkpoint_payload()
        if training:
            payload["training"] = {
                "optimizer": self.optimizer.state_dict() if self.optimizer else None,
                "target_weights": cpu_copy(dict(self.loss.target_network.state_dict())),
                "memory": self.memory.state_dict(),
                "inflight": self.inflight,
                "pending_validations": {int(k): v for k, v in self.pending_val.items()},
                "best_return": self.best_return, "best_episode": self.best_episode,
                "torch_rng": torch.get_rng_state(),
                "timings": dict(self.timings),
            }
        return payload

    def save_last(self) -> None:
        save_checkpoint(self.ckpt_dir / "last.pt", self._payload(training=True))

    def _restore(self, data: dict) -> None:
        tr = self._training_state(data)
        self.network.load_state_dict(data["weights"])
        self.loss.target_network.load_state_dict(tr["target_weights"])
        self.memory.load_state_dict(tr["memory"])
        self.optimizer = FlatSGD(self.network, self.s.train.lr, self.s.train.momentum)
        if tr["optimizer"] is not None:
            self.optimizer.load_state_dict(tr["optimizer"])
        self.episode = int(data["episode"])
        self.inflight = tr["inflight"]
        self.pending_val = dict(tr["pending_validations"])
        self.best_return = float(tr["best_return"])
        self.best_episode = tr["best_episode"]
        self.last_validation = data.get("validation")
        self.timings.update(tr.get("timings", {}))
        torch.set_rng_state(tr["torch_rng"])

    # -- phases ----------------------------------------------------------------------------

    def _push(self, ep: EpisodeData, values: torch.Tensor) -> None:
        if ep.enters_memory:
            self.memory.extend(self._entries(ep, values))

    def imitation(self, collector) -> None:
        il = self.s.il
        t0 = time.perf_counter()
        indices = list(range(il.episodes))
        split = isinstance(collector, ProcessCollector)
        remote = indices[1::2] if split else []
        local = indices[0::2] if split else indices
        if remote:
            collector.request_demonstrations(remote)
        spec = self._spec()
        from socialzoo.rl.episodes import run_demonstrations

        demos = run_demonstrations(spec.config, local, spec.seed, spec.safety_space,
                                   spec.demo_slots, spec.demonstrator)
        if remote:
            demos += collector.demonstrations()
        demos.sort(key=lambda d: d.index)
        discount = self.s.env.discount
        for ep in demos:
            values = torch.as_tensor(discounted_returns(ep.rewards, discount),
                                     dtype=torch.float32).unsqueeze(-1)
            self._push(ep, values)
        self.timings["il_collect"] += time.perf_counter() - t0
        outcomes = [d.outcome for d in demos]
        il_summary = {"episodes": len(demos),
                      **{o: outcomes.count(o) for o in ("success", "collision", "timeout")},
                      "memory": len(self.memory)}
        t0 = time.perf_counter()
        rows = []
        if len(self.memory) and il.epochs:
            opt = FlatSGD(self.network, il.lr, il.momentum)
            bar = self._bar(il.epochs, "IL epochs", 0)
            for epoch in range(il.epochs):
                losses = []
                with flush_denormals():
                    for batch in self.memory.epoch(il.batch_size):
                        opt.zero_grad()
                        losses.append(self.loss.loss_and_grad(batch["state"], batch["value"]))
                        opt.step()
                mean = float(torch.stack(losses).mean())
                rows.append({"epoch": epoch, "loss": mean})
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(loss=f"{mean:.4g}")
            if bar is not None:
                bar.close()
        self.timings["il_train"] += time.perf_counter() - t0
        _write_csv(self.run_dir / "il.csv", ("epoch", "loss"), rows)
        atomic_write_text(self.run_dir / "il_summary.json",
                          json.dumps({**il_summary, "epochs": rows[-1:] and rows[-1]}, indent=2))
        self.loss.update_target()

    def _updates(self) -> float:
        t = self.s.train
        if len(self.memory) == 0:
            return math.nan
        data = self.memory.sample(t.batches_per_episode, t.batch_size)
        states = data["state"]
        total = torch.zeros((), dtype=torch.float64, device=self.device)
        opt, loss_fn = self.optimizer, self.loss
        if t.targets == "at_insert":
            values = data["value"]
            for i in range(t.batches_per_episode):
                opt.zero_grad()
                total += loss_fn.loss_and_grad(states[i], values[i])
                opt.step()
        else:
            reward, nxt, terminal = data["reward"], data["next_state"], data["terminal"]
            for i in range(t.batches_per_episode):
                target = loss_fn.batch_targets(reward[i], nxt[i], terminal[i])
                opt.zero_grad()
                total += loss_fn.loss_and_grad(states[i], target)
                opt.step()
        return float(total) / t.batches_per_episode

    def _bar(self, total: int, desc: str, initial: int):
        if not self.progress:
            return None
        from tqdm import tqdm

        return tqdm(total=total, initial=initial, desc=desc, unit="ep", dynamic_ncols=True)

    def _handle_validations(self, collector, log: RunLog, wait: bool = False) -> None:
        if not self.pending_val:
            return
        for tag, rows in collector.finished_validations(wait=wait):
            weights = self.pending_val.pop(tag)
            summary = summarize(rows)
            self.last_validation = {"episode": tag, **summary}
            log.validation({"episode": tag, **{k: summary[k] for k in VALIDATION_COLUMNS[1:]}})
            if summary["return"] > self.best_return:
                self.best_return = summary["return"]
                self.best_episode = tag
                net = build_network(self.s.network_spec())
                torch.nn.utils.vector_to_parameters(weights, net.parameters())
                payload = self._payload(training=False)
                payload["weights"] = net.state_dict()
                payload["episode"] = tag
                payload["validation"] = {"episode": tag, **summary}
                save_checkpoint(self.ckpt_dir / "best.pt", payload)

    def _train(self, resumed: bool) -> dict:
        spec = self._spec()
        collector = ProcessCollector(spec) if self.s.train.collector == "process" \
            else InlineCollector(spec)
        log = RunLog(self.run_dir, self.episode, self.tensorboard)
        try:
            if not resumed:
                if self.il_weights is not None:  # the reference reuses il_model.pth this way
                    self.network.load_state_dict(self.il_weights)
                    self.loss.update_target()
                else:
                    self.imitation(collector)
                save_checkpoint(self.ckpt_dir / "il.pt", self._payload(training=False))
                self.optimizer = FlatSGD(self.network, self.s.train.lr, self.s.train.momentum)
                self.save_last()
            self._rl(collector, log)
            while self.pending_val:
                self._handle_validations(collector, log, wait=True)
            self.save_last()
            if not (self.ckpt_dir / "best.pt").exists():
                save_checkpoint(self.ckpt_dir / "best.pt", self._payload(training=False))
            return self._final_eval(collector)
        finally:
            log.close()
            collector.close()

    def _final_eval(self, collector) -> dict:
        if not self.test_seeds:
            return {"episodes": 0}
        best = load_checkpoint(self.ckpt_dir / "best.pt")
        net = build_network(self.s.network_spec())
        net.load_state_dict(best["weights"])
        collector.request_validation(-1, flat_weights(net), self.test_seeds)
        rows = []
        while not rows:
            for tag, r in collector.finished_validations(wait=True):
                if tag == -1:
                    rows = r
        return {"checkpoint": "best.pt", "checkpoint_episode": best["episode"],
                **summarize(rows)}

    def _rl(self, collector, log: RunLog) -> None:
        t = self.s.train
        end = t.episodes
        lag = t.policy_lag
        returns: deque = deque(maxlen=100)
        successes: deque = deque(maxlen=100)
        for row in log.rows[-100:]:
            returns.append(float(row["return"]))
            successes.append(float(row["success"]))
        for tag, weights in sorted(self.pending_val.items()):
            collector.request_validation(tag, weights, self.val_seeds)
        if self.episode < end and lag:
            if self.inflight is not None and self.inflight["index"] == self.episode:
                weights = self.inflight["weights"]
            else:
                weights = flat_weights(self.network)
            collector.request_episode(self.episode, self.epsilon(self.episode), weights)
        bar = self._bar(end, f"{self.s.policy} RL", self.episode)
        wall0 = time.perf_counter()
        while self.episode < end:
            k = self.episode
            t0 = time.perf_counter()
            if t.val_episodes and k % t.val_interval == 0:
                weights = flat_weights(self.network)
                self.pending_val[k] = weights
                collector.request_validation(k, weights, self.val_seeds)
            if not lag:
                collector.request_episode(k, self.epsilon(k), flat_weights(self.network))
            ep = collector.episode(k)
            t1 = time.perf_counter()
            with flush_denormals():
                values = self.loss.episode_targets(ep.states, ep.rewards) \
                    if ep.enters_memory else None
            self._push(ep, values)
            self.inflight = None
            if lag:  # episode k + 1 is collected with the weights from before these updates
                weights = flat_weights(self.network)
                self.inflight = {"index": k + 1, "weights": weights}
                if k + 1 < end:
                    collector.request_episode(k + 1, self.epsilon(k + 1), weights)
            t2 = time.perf_counter()
            with flush_denormals():
                loss = self._updates()
            t3 = time.perf_counter()
            self.episode = k + 1
            if self.episode % t.target_update_interval == 0:
                self.loss.update_target()
            summary = ep.summary()
            returns.append(summary["return"])
            successes.append(float(summary["outcome"] == "success"))
            row = {"episode": k, "outcome": summary["outcome"],
                   "success": int(summary["outcome"] == "success"),
                   "collision": int(summary["outcome"] == "collision"),
                   "timeout": int(summary["outcome"] == "timeout"),
                   "return": summary["return"], "steps": summary["steps"],
                   "time_to_goal": summary["time_to_goal"], "epsilon": self.epsilon(k),
                   "loss": loss, "memory": len(self.memory),
                   "return_ma": float(np.mean(returns)), "success_ma": float(np.mean(successes)),
                   "wall_s": round(time.perf_counter() - wall0, 3)}
            log.episode(row)
            self._handle_validations(collector, log)
            if self.episode % t.checkpoint_interval == 0 or self.episode == end:
                log.flush()
                self.save_last()
            t4 = time.perf_counter()
            self.timings["rl_wait"] += t1 - t0
            self.timings["rl_update"] += t3 - t2
            self.timings["rl_other"] += (t2 - t1) + (t4 - t3)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(ret=f"{row['return_ma']:.3f}", succ=f"{row['success_ma']:.2f}",
                                eps=f"{row['epsilon']:.3f}", loss=f"{loss:.2e}", refresh=False)
        if bar is not None:
            bar.close()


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
