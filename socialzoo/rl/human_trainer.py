"""Training a learned crowd: multi-agent PPO for the ``human`` group (MAPPO / IPPO).

:class:`HumanTrainer` runs ``python train.py +experiment=learned_humans``: a torchrl
``Collector`` steps ``n_envs`` crowds together (:class:`~socialzoo.envs.torchrl_humans.
HumanGroupEnv`, every human an agent, the robot absent or driven by a robot policy), each
iteration collects ``steps_per_batch`` steps of every env, computes GAE advantages and
runs ``epochs`` epochs of ``ClipPPOLoss`` (Adam, minibatches of ``minibatch_size`` env
steps, every human of them) on the shared actor and the critic (:mod:`socialzoo.rl.mappo`).

Run directory: ``iterations.csv`` (per iteration: frames, mean human reward per step,
episodes finished, their human success rate and return, losses, frames/s),
``checkpoints/last.pt`` (with the optimizer, the critic, the iteration and the RNG state:
``resume=true`` continues from it; the crowds restart their episodes), ``checkpoints/best.pt``
(best moving success rate, then return) and ``summary.json`` (a final greedy evaluation of
``best.pt``: human success, arrival, time to goal, collisions over ``eval_episodes``
episodes). Both checkpoints load as ``EnvConfig(human_policy="learned",
human_checkpoint=PATH)``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchrl.collectors import Collector

from socialzoo.envs.config import EnvConfig, options_from_hydra
from socialzoo.envs.goal_frame_features import goal_frame_features, intent_from_action
from socialzoo.envs.torchrl_humans import HumanGroupEnv
from socialzoo.networks.crowd_actor import (
    actor_from_checkpoint,
    load_human_checkpoint,
    save_human_checkpoint,
)
from socialzoo.rl.mappo import advantages, build_actor, build_critic, build_loss
from socialzoo.rl.run_base import TrainingRun
from socialzoo.rl.run_log import CsvTable
from socialzoo.rl.settings import HumanTrainSettings  # noqa: F401  (re-exported: its earlier home)
from socialzoo.utils.devices import cpu_copy, resolve_device
from socialzoo.utils.io import plain
from socialzoo.utils.run_dirs import CONFIG_SECTIONS, RunIdentity, config_diff

CSV_FIELDS = ("iteration", "frames", "reward_per_step", "episodes", "success", "arrival",
              "episode_return", "loss_objective", "loss_critic", "entropy", "fps")


def _robot_policy(s: HumanTrainSettings):
    if not s.env.robot:
        return None
    from socialzoo.policies import make_policy

    policy = make_policy(s.robot_policy, **dict(s.robot_policy_params))
    policy.reset(s.env)
    return policy


class HumanTrainer(TrainingRun):
    """One learned-crowd training run (see the module docstring)."""

    def __init__(self, settings: HumanTrainSettings, run_dir: str | Path,
                 config: Mapping[str, Any] | None = None, progress: bool = False) -> None:
        settings.validate()
        self.s = settings
        self.run_dir = Path(run_dir)
        self.config = dict(config or {})
        self.progress = progress
        s = settings
        self.n_agents = s.env.n_humans
        torch.manual_seed(s.seed)
        self.device = resolve_device(s.device)
        self.actor = build_actor(self.n_agents, s.n_neighbors, s.hidden)
        self.critic = build_critic(self.n_agents, s.n_neighbors, s.hidden, s.critic)
        if self.device.type != "cpu":  # initialised on the CPU: the same weights anywhere
            self.actor.to(self.device)
            self.critic.to(self.device)
        self.loss = build_loss(self.actor, self.critic, gamma=s.gamma, lmbda=s.gae_lambda,
                               clip_epsilon=s.clip_epsilon, entropy_coeff=s.entropy_coeff,
                               critic_coeff=s.critic_coeff)
        self.optim = torch.optim.Adam(self.loss.parameters(), lr=s.lr)
        self.iteration = 0
        self.frames = 0
        self.best = (-math.inf, -math.inf)
        self.history: list[dict[str, float]] = []
        self.wall_time = 0.0  # s of training, summed over resumed segments
        self._segment_start = time.perf_counter()

    # -- checkpoints ------------------------------------------------------------------------

    def _actor_mlp(self):
        return self.actor.module[0].module[0]  # ProbabilisticActor -> TDModule -> Sequential

    def _save(self, path: Path, training: bool) -> Path:
        path.parent.mkdir(parents=True, exist_ok=True)
        payload: dict[str, Any] = {
            "env": plain(dataclasses.asdict(self.s.env)), "config": plain(self.config),
            "episode": self.iteration, "validation": self.history[-1] if self.history else None,
            "critic": self.s.critic, "training": None,
            "identity": {"hash": self.s.identity().hash,
                         "fields": dict(self.s.identity().fields)},
        }
        if training:
            payload["training"] = {
                "actor": cpu_copy(dict(self.actor.state_dict())),
                "critic": cpu_copy(dict(self.critic.state_dict())),
                "optimizer": cpu_copy(self.optim.state_dict()), "iteration": self.iteration,
                "frames": self.frames, "best": list(self.best), "history": self.history,
                "torch_rng": torch.get_rng_state(),
                "wall_time_s": self.wall_time + time.perf_counter() - self._segment_start,
            }
            if self.device.type == "cuda":  # the actor samples its actions there
                payload["training"]["cuda_rng"] = torch.cuda.get_rng_state(self.device)
        save_human_checkpoint(path, self._actor_mlp().state_dict(),
                              n_neighbors=self.s.n_neighbors, hidden=self.s.hidden,
                              n_agents=self.n_agents, payload=payload)
        return path

    def _restore(self, data: dict) -> None:
        """Continue from a ``last.pt`` :meth:`_start` checked to be this run's."""
        path = self.last_path
        state = data.get("training")
        if not state:
            raise ValueError(f"{str(path)!r} holds no training state to resume from")
        dims = data["network"]["dims"]
        mine = {"n_neighbors": self.s.n_neighbors, "hidden": list(self.s.hidden),
                "n_agents": self.n_agents}
        if dims != mine or data.get("critic") != self.s.critic:
            raise ValueError(f"cannot resume {str(path)!r}: it was trained with {dims} and "
                             f"critic {data.get('critic')!r}, this run has {mine} and "
                             f"{self.s.critic!r}")
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.optim.load_state_dict(state["optimizer"])
        self.iteration, self.frames = int(state["iteration"]), int(state["frames"])
        self.best = tuple(state["best"])
        self.history = list(state["history"])
        self.wall_time = float(state.get("wall_time_s", 0.0))
        torch.set_rng_state(state["torch_rng"])
        if self.device.type == "cuda" and state.get("cuda_rng") is not None:
            torch.cuda.set_rng_state(state["cuda_rng"], self.device)

    # -- training ---------------------------------------------------------------------------

    #: Files that mean a run directory holds a learned-crowd run.
    KIND = "learned_humans"
    LABEL = "a learned-crowd run"
    RESULT_FILES = ("checkpoints/last.pt", "checkpoints/best.pt", "iterations.csv",
                    "summary.json")
    STALE_ON_FRESH = ("checkpoints/best.pt", "iterations.csv")

    def _load_last(self, path: Path) -> dict:
        return load_human_checkpoint(path)

    def _run_locked(self, resume: bool) -> dict[str, Any]:
        s = self.s
        torch.set_num_threads(s.threads)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self._segment_start = time.perf_counter()
        last = self._start(resume)
        table = CsvTable(self.run_dir / "iterations.csv", CSV_FIELDS, self.history)
        if last is not None:
            self._restore(last)
            table.rows = self.history
            table.flush()  # the checkpoint's rows: those logged after it are redone
        env = HumanGroupEnv(s.env, batch_size=s.n_envs, seed=s.seed + 1000 * self.iteration,
                            n_neighbors=s.n_neighbors, robot_policy=_robot_policy(s))
        frames = s.n_envs * s.steps_per_batch
        remaining = s.iterations - self.iteration
        if remaining > 0:
            devices = {} if self.device.type == "cpu" else {
                "env_device": "cpu", "policy_device": self.device,
                "storing_device": self.device}  # the crowds step on the CPU
            collector = Collector(env, self.actor, frames_per_batch=frames,
                                  total_frames=frames * remaining,
                                  auto_register_policy_transforms=False, **devices)
            returns = torch.zeros(s.n_envs, self.n_agents)
            recent: deque = deque(maxlen=max(50, s.n_envs))
            last = time.perf_counter()
            for batch in collector:
                row = self._statistics(batch, returns, recent)
                losses = self._update(batch)
                collector.update_policy_weights_()
                self.iteration += 1
                self.frames += frames
                now = time.perf_counter()
                row.update(losses, iteration=self.iteration, frames=self.frames,
                           fps=frames / max(now - last, 1e-9))
                last = now
                table.append(row)  # self.history: the table's rows
                table.flush()
                score = (row["success"], row["episode_return"])
                if row["episodes"] and not any(map(math.isnan, score)) and score > self.best:
                    self.best = score
                    self._save(self.best_path, training=False)
                if self.iteration % s.checkpoint_interval == 0 or self.iteration == s.iterations:
                    self._save(self.last_path, training=True)
                if self.progress:
                    print(f"iter {self.iteration}/{s.iterations} reward/step "
                          f"{row['reward_per_step']:.3f} success {row['success']:.2f} "
                          f"({row['episodes']:.0f} eps) {row['fps']:.0f} fps", flush=True)
            collector.shutdown()
        if not self.best_path.is_file():
            self._save(self.best_path, training=False)
        self._save(self.last_path, training=True)
        wall = self.wall_time + time.perf_counter() - self._segment_start
        evaluation = evaluate_crowd(self.best_path, s.env, s.eval_episodes, s.seed + 1_000_000,
                                    s.n_envs, robot_policy=_robot_policy(s)) \
            if s.eval_episodes else {}
        return self._write_summary({"iterations": self.iteration, "frames": self.frames,
                                    "wall_time_s": wall, "best": list(self.best),
                                    "final_evaluation": evaluation}, len(self.history))

    def _statistics(self, batch, returns: torch.Tensor, recent: deque) -> dict[str, float]:
        """Per-iteration numbers; ``returns`` [B, N] carries the running episode returns
        across batches and ``recent`` the last finished episodes (success, arrival, return)."""
        reward = batch.get(("next", "human", "reward"))[..., 0].cpu()  # [B, T, N]
        done = batch.get(("next", "done"))[..., 0].cpu()  # [B, T]
        success = batch.get(("next", "human", "success"))[..., 0].cpu()
        arrived = batch.get(("next", "human", "arrived"))[..., 0].cpu()
        for t in range(reward.shape[1]):  # over time only: vectorised over envs and humans
            returns += reward[:, t]
            ended = done[:, t]
            if ended.any():
                for b in torch.nonzero(ended).flatten().tolist():
                    recent.append((float(success[b, t].mean()), float(arrived[b, t].mean()),
                                   float(returns[b].mean())))
                returns[ended] = 0.0
        finished = int(done.sum())
        stats = np.array(recent) if recent else np.full((1, 3), np.nan)
        return {"reward_per_step": float(reward.mean()), "episodes": float(finished),
                "success": float(stats[:, 0].mean()), "arrival": float(stats[:, 1].mean()),
                "episode_return": float(stats[:, 2].mean())}

    def _update(self, batch) -> dict[str, float]:
        s = self.s
        advantages(self.loss, batch)
        flat = batch.reshape(-1)
        n = flat.shape[0]
        size = min(s.minibatch_size, n)
        totals = {"loss_objective": 0.0, "loss_critic": 0.0, "entropy": 0.0}
        count = 0
        for _ in range(s.epochs):
            order = torch.randperm(n)  # on the CPU's generator, whatever the device
            if self.device.type != "cpu":
                order = order.to(self.device)
            for i in range(0, n - size + 1, size):
                out = self.loss(flat[order[i:i + size]])
                total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
                self.optim.zero_grad()
                total.backward()
                torch.nn.utils.clip_grad_norm_(self.loss.parameters(), s.max_grad_norm)
                self.optim.step()
                for key in totals:
                    totals[key] += float(out[key].detach())
                count += 1
        return {k: v / max(count, 1) for k, v in totals.items()}


@torch.no_grad()
def evaluate_crowd(checkpoint: str | Path, env_config: EnvConfig, episodes: int, seed: int,
                   slots: int = 16, robot_policy=None) -> dict[str, float]:
    """Greedy evaluation of a learned crowd: ``episodes`` episodes (seeds seed + k) in the
    training env, ``slots`` at a time. Returns the mean human success, arrival, time to
    goal (s, over arrived humans), the fraction of humans that collided and the number of
    episodes."""
    actor, k_neighbors = actor_from_checkpoint(load_human_checkpoint(checkpoint))
    rows: list[tuple[float, float, float, float]] = []
    for first in range(0, episodes, slots):
        count = min(slots, episodes - first)
        env = HumanGroupEnv(env_config, batch_size=count, seed=seed + first,
                            n_neighbors=k_neighbors, robot_policy=robot_policy)
        env.reset()
        core = env.core
        finished = np.zeros(count, dtype=bool)
        given = np.ones((count, env_config.n_humans), dtype=bool)
        while not finished.all():
            own, seen, others = core.human_observation(dtype=np.float32)
            own_t = torch.from_numpy(own)
            feats = goal_frame_features(own_t, torch.from_numpy(seen), torch.from_numpy(others),
                                        k_neighbors)
            intent = intent_from_action(actor(feats), own_t).double().numpy()
            result = core.step(env._robot_actions(), intent, given)
            for b in np.flatnonzero((result.terminated | result.truncated) & ~finished):
                arrived, hit = core.arrived[b], core.human_collided[b]
                times = core.arrival_time[b][arrived]
                rows.append((float(np.mean(arrived & ~hit)), float(np.mean(arrived)),
                             float(times.mean()) if times.size else math.nan,
                             float(np.mean(hit))))
                finished[b] = True
            for b in np.flatnonzero(core.needs_reset):
                core.reset(int(b))  # finished slots idle on a fresh episode
    table = np.array(rows) if rows else np.full((1, 4), np.nan)
    ttg = table[:, 2][np.isfinite(table[:, 2])]
    return {"episodes": float(len(rows)), "human_success": float(np.nanmean(table[:, 0])),
            "human_arrival": float(np.nanmean(table[:, 1])),
            "human_time_to_goal": float(ttg.mean()) if ttg.size else math.nan,
            "humans_collided": float(np.nanmean(table[:, 3]))}


def settings_from_config(cfg) -> HumanTrainSettings:
    """HumanTrainSettings of a resolved ``train.py +experiment=learned_humans`` config
    (its ``mappo`` section, the scenario / human_model groups, ``n_humans``, ``seed`` and
    ``env``); ValueError naming an unknown option."""
    from omegaconf import OmegaConf

    env = EnvConfig.from_kwargs(**options_from_hydra(cfg))
    options = OmegaConf.to_container(cfg.mappo, resolve=True)
    known = {f.name for f in dataclasses.fields(HumanTrainSettings)} - {"env", "seed", "device"}
    unknown = sorted(set(options) - known)
    if unknown:
        hint = " (the device is the top-level device=...)" if "device" in unknown else ""
        raise ValueError(f"unknown mappo option(s) {unknown}; valid: {sorted(known)}{hint}")
    if isinstance(options.get("hidden"), list):
        options["hidden"] = tuple(options["hidden"])
    settings = HumanTrainSettings(env=env, seed=cfg.seed, device=cfg.get("device", "cpu"),
                                  **options)
    settings.validate()
    return settings


def train_from_config(cfg, run_dir: str | Path) -> dict[str, Any]:
    """``train.py``'s learned-humans branch: build, train (``cfg.resume``), summarise."""
    from omegaconf import OmegaConf

    from socialzoo.envs.config import strict_bool

    settings = settings_from_config(cfg)
    trainer = HumanTrainer(settings, run_dir, config=OmegaConf.to_container(cfg, resolve=True),
                           progress=strict_bool("progress", cfg.progress))
    return trainer.run(resume=strict_bool("resume", cfg.resume),
                       config_yaml=OmegaConf.to_yaml(cfg, resolve=True))


def adoption_identity(run_dir: Path, config: Mapping[str, Any]) -> tuple[RunIdentity, list]:
    """(identity, problems) of a learned-crowd directory written before identity records,
    from its ``config.yaml`` (``python -m socialzoo.run_identity adopt``)."""
    from omegaconf import OmegaConf

    settings = settings_from_config(OmegaConf.create(dict(config)))
    problems = []
    last = Path(run_dir) / "checkpoints" / "last.pt"
    if last.exists():
        sections, ignore, _ = CONFIG_SECTIONS["learned_humans"]
        saved = load_human_checkpoint(last).get("config") or {}
        problems += [f"last.pt {d}" for d in config_diff(saved, config, sections, ignore)]
    return settings.identity(), problems


__all__ = ["HumanTrainSettings", "HumanTrainer", "evaluate_crowd", "settings_from_config",
           "train_from_config"]
