"""What a training run is, for every trainer: the robot trainers' settings (``il``,
``train``, ``ac`` sections, the env, the policy and network) read from a ``train.py``
config, the learned crowd's (``mappo``), their checks, the identity of their run
directories, and the exploration schedule."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from socialzoo.envs.config import EnvConfig, options_from_hydra
from socialzoo.envs.identity import env_defaults, env_fields
from socialzoo.networks.checkpoint import build_network, load_checkpoint
from socialzoo.networks.precision import check_precision
from socialzoo.rl.mappo import CRITICS
from socialzoo.utils.devices import resolve_device
from socialzoo.utils.io import plain
from socialzoo.utils.run_dirs import (
    CONFIG_SECTIONS,
    RunIdentity,
    config_diff,
    file_sha256,
)

TRAINABLE = ("cadrl", "sarl", "lstm_rl_value", "lstm_rl")
#: Trained by the actor-critic learner (:mod:`socialzoo.rl.ac_trainer`), not the look-ahead.
ACTOR_CRITIC = ("lstm_rl",)


@dataclass
class PPOSettings:
    """PPO / GAE hyperparameters, shared by the robot's actor-critic (``ac``) and the
    learned crowd (``mappo``): passes over each batch, minibatch size, Adam learning rate,
    GAE λ, the clip range, the entropy and critic coefficients, the gradient-norm clip."""

    #: The config section named in errors ("ac.", "mappo.").
    SECTION: ClassVar[str] = ""

    epochs: int = 4
    minibatch_size: int = 256
    lr: float = 3e-4
    gae_lambda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coeff: float = 0.01
    critic_coeff: float = 0.5
    max_grad_norm: float = 0.5

    def validate_ppo(self) -> None:
        """ValueError naming the first bad PPO option."""
        section = self.SECTION
        for name in ("epochs", "minibatch_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{section}{name} must be an integer >= 1, got {value!r}")
        for name in ("lr", "max_grad_norm"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{section}{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.gae_lambda <= 1.0:
            raise ValueError(f"{section}gae_lambda must be in [0, 1], got {self.gae_lambda!r}")
        if not 0.0 < self.clip_epsilon < 1.0:
            raise ValueError(f"{section}clip_epsilon must be in (0, 1), got "
                             f"{self.clip_epsilon!r}")
        for name in ("entropy_coeff", "critic_coeff"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{section}{name} must be >= 0, got {getattr(self, name)!r}")


@dataclass
class ActorCriticSettings(PPOSettings):
    """The robot's actor-critic LSTM-RL (``ac``): PPO's settings, the episodes per batch,
    how many of them are stepped together, advantage normalisation."""

    SECTION: ClassVar[str] = "ac."

    episodes_per_batch: int = 16
    slots: int = 16               # episodes stepped together while collecting
    normalize_advantage: bool = True

    def validate(self) -> None:
        for name in ("episodes_per_batch", "slots"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"ac.{name} must be an integer >= 1, got {value!r}")
        self.validate_ppo()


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
    #: Of the learner's optimizer batches (imitation and RL): "float32" (the reference) or
    #: "bfloat16" (their forward's products under CPU autocast; weights, gradients and the
    #: optimizer stay float32; only on hosts with native bfloat16). The collectors' action
    #: selection is float32 either way.
    precision: str = "float32"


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
        check_precision(t.precision, resolve_device(self.device))
        if t.precision != "float32" and self.policy in ACTOR_CRITIC:
            raise ValueError(f"train.precision={t.precision!r} applies to the value learners "
                             f"({[p for p in TRAINABLE if p not in ACTOR_CRITIC]}); "
                             f"{self.policy!r} trains in float32")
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
        if train["precision"] == "float32":  # the runs from before the option: same hash
            del train["precision"]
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
        d["env"] = plain(dataclasses.asdict(self.env))
        return plain(d)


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


@dataclass(kw_only=True)
class HumanTrainSettings(PPOSettings):
    """A learned-crowd training run (the ``mappo`` section of the train config).

    Attributes:
        env: the training env (``robot=False`` for a crowd alone); its ``human_reward``
            is what the humans learn.
        seed: slot b of the training envs starts with seed + b; evaluation uses
            seed + 1_000_000 + k.
        n_envs: crowds stepped together.  steps_per_batch: steps of each per iteration.
        iterations: PPO iterations.  epochs: passes over each batch.
        minibatch_size: env steps per minibatch (each with all its humans).
        lr: Adam learning rate.  gamma: discount per step (0.25 s).  gae_lambda: GAE λ.
        clip_epsilon, entropy_coeff, critic_coeff, max_grad_norm: PPO's.
        critic: "mappo" (centralised) or "ippo" (decentralised).
        hidden: MLP widths of actor and critic.  n_neighbors: neighbour slots per human.
        robot_policy: robot policy name (``socialzoo.policies.make_policy``) when
            ``env.robot``; robot_policy_params: its options.
        checkpoint_interval: iterations between ``last.pt`` writes.
        eval_episodes: greedy episodes of ``best.pt`` in the final evaluation.
        threads: torch threads.
        device: where actor, critic, Adam, the loss and the collected batches live ("cpu",
            "cuda", "cuda:N"); the crowds step on the CPU, and the final evaluation (the
            deterministic actor beside the simulator) runs there too.
    """

    SECTION: ClassVar[str] = "mappo."

    env: EnvConfig
    seed: int = 0
    n_envs: int = 16
    steps_per_batch: int = 64
    iterations: int = 300
    gamma: float = 0.99
    entropy_coeff: float = 1e-3
    critic_coeff: float = 1.0
    max_grad_norm: float = 1.0
    critic: str = "mappo"
    hidden: Sequence[int] = (128, 128)
    n_neighbors: int = 4
    robot_policy: str | None = None
    robot_policy_params: Mapping[str, Any] = field(default_factory=dict)
    checkpoint_interval: int = 10
    eval_episodes: int = 100
    threads: int = 1
    device: str = "cpu"

    def identity(self) -> RunIdentity:
        """What a run directory of these settings holds (:mod:`socialzoo.utils.run_dirs`):
        every env field and every option but the torch threads and the device; the
        iterations and the final evaluation's size are its extent."""
        fields = {k: v for k, v in dataclasses.asdict(self).items()
                  if k not in ("env", "iterations", "eval_episodes", "threads", "device")}
        fields = {f"mappo.{k}" if k != "seed" else k: v for k, v in fields.items()}
        return RunIdentity("learned_humans", {**fields, **env_fields(self.env)},
                           {"iterations": self.iterations,
                            "eval_episodes": self.eval_episodes}, env_defaults())

    def validate(self) -> None:
        """ValueError naming the first bad option."""
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        check_field_types(self, "mappo.")
        resolve_device(self.device)
        if isinstance(self.hidden, str) or not isinstance(self.hidden, Sequence) \
                or not self.hidden or any(isinstance(h, bool) or not isinstance(h, int)
                                          or h < 1 for h in self.hidden):
            raise ValueError(f"mappo.hidden must be a list of layer widths (integers >= 1), "
                             f"got {self.hidden!r}")
        for name in ("n_envs", "steps_per_batch", "iterations", "n_neighbors",
                     "checkpoint_interval", "threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"mappo.{name} must be an integer >= 1, got {value!r}")
        if isinstance(self.eval_episodes, bool) or not isinstance(self.eval_episodes, int) \
                or self.eval_episodes < 0:
            raise ValueError(f"mappo.eval_episodes must be an integer >= 0, got "
                             f"{self.eval_episodes!r}")
        self.validate_ppo()
        if not 0 < self.gamma <= 1:
            raise ValueError(f"mappo.gamma must be in (0, 1], got {self.gamma!r}")
        if self.critic not in CRITICS:
            raise ValueError(f"mappo.critic must be one of {CRITICS}, got {self.critic!r}")
        if self.env.n_humans < 1:
            raise ValueError(f"learned humans need n_humans >= 1, got {self.env.n_humans}")
        if self.env.robot and not self.robot_policy:
            raise ValueError("env.robot is true: set mappo.robot_policy (e.g. orca, ssp) or "
                             "env.robot=false")
        if not self.env.robot and self.robot_policy:
            raise ValueError(f"mappo.robot_policy={self.robot_policy!r} but env.robot is false")
