"""Running episodes for learning: training (ε-greedy look-ahead), validation, demonstrations.

Every episode is seeded by (run seed, phase, episode index) alone
(:func:`episode_seed`), and so is its exploration stream, so an episode is reproduced
wherever and whenever it runs: in this process or a collector process, in an
uninterrupted run or after ``resume``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.reward import NONE, OUTCOME_NAMES
from socialzoo.networks.joint_state import joint_state
from socialzoo.rl.lookahead import LookaheadActor
from socialzoo.sim import CrowdState, advance_episodes, make_model

PHASES = {"il": 1, "train": 2, "val": 3, "test": 4}


def episode_seed(seed: int, phase: str, index: int) -> int:
    """The env seed of episode ``index`` of ``phase`` in a run seeded ``seed``."""
    return int(np.random.SeedSequence([int(seed), PHASES[phase], int(index)])
               .generate_state(1, np.uint64)[0] >> np.uint64(1))


def exploration_rng(seed: int, index: int) -> np.random.Generator:
    """The ε-greedy stream of training episode ``index``."""
    return np.random.default_rng([int(seed), 100 + PHASES["train"], int(index)])


@dataclass
class EpisodeData:
    """One finished episode, as the learner needs it.

    Attributes:
        states: [T, N, 13] float32 joint states s_0 .. s_{T-1} (before each action).
        rewards: [T] float64 look-ahead rewards r_0 .. r_{T-1}.
        outcome: "success", "collision" or "timeout".
        discounted_return: Σ γ̄^t r_t.
        time: episode duration (s); time to goal when successful.
    """

    index: int
    seed: int
    states: torch.Tensor
    rewards: np.ndarray
    outcome: str
    discounted_return: float
    time: float

    @property
    def steps(self) -> int:
        return int(self.rewards.shape[0])

    @property
    def enters_memory(self) -> bool:
        """The reference keeps only successes and collisions in memory (not timeouts)."""
        return self.outcome in ("success", "collision")

    def summary(self) -> dict:
        return {"outcome": self.outcome, "return": self.discounted_return,
                "steps": self.steps, "time": self.time,
                "time_to_goal": self.time if self.outcome == "success" else math.nan}


def _observation(core: SocialNavCore) -> tuple[np.ndarray, np.ndarray]:
    """The float32 observation the torchrl env hands out, as float64 arrays."""
    robot, humans = core.robot_observation()
    return (robot.astype(np.float32).astype(np.float64),
            humans.astype(np.float32).astype(np.float64))


def run_episode(core: SocialNavCore, actor: LookaheadActor, index: int, seed: int,
                epsilon: float, rng: np.random.Generator) -> EpisodeData:
    """One episode in slot 0 of ``core`` (batch 1) with the ε-greedy look-ahead actor."""
    actor.set_episode(epsilon, rng)
    core.reset(0, seed=seed)
    robots, crowds, rewards = [], [], []
    outcome = NONE
    while outcome == NONE:
        robot, humans = _observation(core)
        robots.append(robot[0])
        crowds.append(humans[0])
        action = actor.select(robot, humans)
        result = core.step(action)
        rewards.append(float(result.reward[0]))
        outcome = int(result.outcome[0])
    states = joint_state(torch.as_tensor(np.stack(robots), dtype=torch.float32),
                         torch.as_tensor(np.stack(crowds), dtype=torch.float32))
    return EpisodeData(index=index, seed=seed, states=states,
                       rewards=np.asarray(rewards), outcome=OUTCOME_NAMES[outcome],
                       discounted_return=float(core.discounted_return[0]),
                       time=float(core.time[0]))


def run_greedy_episodes(core: SocialNavCore, actor: LookaheadActor, seeds: list[int]) -> list[dict]:
    """Greedy episodes (validation / test summaries) one after another."""
    rows = []
    for k, seed in enumerate(seeds):
        data = run_episode(core, actor, k, seed, 0.0, np.random.default_rng(0))
        rows.append({"seed": seed, **data.summary()})
    return rows


def discounted_returns(rewards: np.ndarray, discount: float) -> np.ndarray:
    """Monte-Carlo targets v_i = Σ_{t >= i} γ̄^(t - i) r_t (the reference's IL values)."""
    out = np.empty(len(rewards))
    acc = 0.0
    for i in range(len(rewards) - 1, -1, -1):
        acc = rewards[i] + discount * acc
        out[i] = acc
    return out


class ModelDemonstrator:
    """The imitation-learning demonstrator: the robot moved by the crowd's own model.

    Each robot step, the robot is added as one more agent of the crowd's motion model
    (its goal the robot's goal, its speed limit v_max, and the humans' radii enlarged by
    ``safety_space`` so that the pair distances it keeps are r + r_h + safety_space), the
    crowd with it is advanced one robot step on a copy, and the robot's displacement over
    it divided by Δt is its velocity for the step — the author's later code does the same
    (robot action = displacement / Δt of the model-driven robot). The robot's own model
    state (velocity, heading, body velocity, angular velocity) is carried from step to
    step. Only the robot's motion is used: the real crowd is stepped by the env, where the
    robot stays invisible to the humans. Works for every registered model.
    """

    def __init__(self, config: EnvConfig, safety_space: float = 0.15) -> None:
        if not safety_space >= 0:
            raise ValueError(f"safety_space must be >= 0 (m), got {safety_space!r}")
        if not isinstance(config.human_model, str):
            raise ValueError(
                "the crowd-model demonstrator moves the robot by the crowd's motion model, but "
                f"this crowd mixes {sorted(set(config.human_models))}: use "
                "il.demonstrator=orca, or one model for the training crowd")
        self.config = config
        self.safety_space = float(safety_space)
        self.model = make_model(config.human_model, config.human_model_params)
        self._agent: CrowdState | None = None

    def reset(self, core: SocialNavCore, index: int) -> None:
        """A robot at rest facing its goal in slot ``index``."""
        b = core.batch_size
        if self._agent is None or self._agent.batch_size != b:
            self._agent = CrowdState(
                position=np.zeros((b, 1, 2)), velocity=np.zeros((b, 1, 2)),
                heading=np.zeros((b, 1)), angular_velocity=np.zeros((b, 1)),
                body_velocity=np.zeros((b, 1, 2)), goal=np.zeros((b, 1, 2)),
                radius=np.zeros((b, 1)), v_max=np.zeros((b, 1)))
        a = self._agent
        a.velocity[index] = 0.0
        a.body_velocity[index] = 0.0
        a.angular_velocity[index] = 0.0
        a.heading[index] = core.robot_heading[index]

    def act(self, core: SocialNavCore) -> np.ndarray:
        """Robot velocities [B, 2] (m/s) for this step of every slot of ``core``."""
        cfg = self.config
        s, a = core.state, self._agent
        a.position[:, 0] = core.robot.position
        a.goal[:, 0] = core.robot_goal
        a.radius[:, 0] = core.robot.radius
        a.v_max[:, 0] = cfg.robot_v_max
        joint = CrowdState(**{k: np.concatenate([getattr(s, k), getattr(a, k)], axis=1)
                              for k in s.__dict__})
        joint.radius[:, :-1] += self.safety_space
        start = joint.position[:, -1].copy()
        advance_episodes(self.model, joint, cfg.substeps, cfg.human_dt, core.obstacles)
        for k in ("velocity", "heading", "angular_velocity", "body_velocity"):
            getattr(a, k)[:, 0] = getattr(joint, k)[:, -1]
        velocity = (joint.position[:, -1] - start) / cfg.robot_step
        speed = np.linalg.norm(velocity, axis=1, keepdims=True)
        return velocity * np.minimum(1.0, cfg.robot_v_max / np.maximum(speed, 1e-12))


class OrcaDemonstrator:
    """CrowdNav's demonstrator: the robot's own ORCA velocity (time step Δt) with the
    humans as neighbours, everybody's radius enlarged by ``safety_space``; the preferred
    velocity is the unit vector to the goal (the raw offset within 1 m)."""

    def __init__(self, config: EnvConfig, safety_space: float = 0.15) -> None:
        if not safety_space >= 0:
            raise ValueError(f"safety_space must be >= 0 (m), got {safety_space!r}")
        self.config = config
        self.safety_space = float(safety_space)

    def reset(self, core: SocialNavCore, index: int) -> None:
        """Stateless: the robot's current velocity is read from the env."""

    def act(self, core: SocialNavCore) -> np.ndarray:
        from socialzoo.sim.orca import orca_velocity

        cfg = self.config
        offset = core.robot_goal - core.robot.position
        dist = np.linalg.norm(offset, axis=1, keepdims=True)
        pref = np.where(dist > 1.0, offset / np.maximum(dist, 1e-12), offset)
        s = core.state
        out = np.empty((core.batch_size, 2))
        for b in range(core.batch_size):
            out[b] = orca_velocity(core.robot.position[b], core.robot.velocity[b], pref[b],
                                   core.robot.radius[b], cfg.robot_v_max, s.position[b],
                                   s.velocity[b], s.radius[b], obstacles=core.obstacles[b],
                                   dt=cfg.robot_step, safety_space=self.safety_space)
        return out


DEMONSTRATORS = {"crowd_model": ModelDemonstrator, "orca": OrcaDemonstrator}


def demonstration_config(config: EnvConfig) -> EnvConfig:
    """The training env with a continuous robot action (the demonstrator's velocity)."""
    return config.replace(action_type="continuous", robot_kinematics="holonomic",
                          render_mode=None)


def run_demonstrations(config: EnvConfig, indices: list[int], seed: int,
                       safety_space: float = 0.15, slots: int = 32,
                       demonstrator: str = "crowd_model") -> list[EpisodeData]:
    """Demonstration episodes ``indices`` (phase "il"), ``slots`` of them stepped together.

    ``demonstrator``: "crowd_model" (:class:`ModelDemonstrator`, the reference's) or
    "orca" (:class:`OrcaDemonstrator`, CrowdNav's). Returns the episodes in the order of
    ``indices``; each depends only on its own seed.
    """
    if demonstrator not in DEMONSTRATORS:
        raise ValueError(f"demonstrator must be one of {sorted(DEMONSTRATORS)}, "
                         f"got {demonstrator!r}")
    if not indices:
        return []
    cfg = demonstration_config(config)
    b = max(1, min(int(slots), len(indices)))
    core = SocialNavCore(cfg, batch_size=b)
    demo = DEMONSTRATORS[demonstrator](cfg, safety_space)
    todo = list(indices)[::-1]
    slot_episode: list[int | None] = [None] * b
    slot_states: list[list] = [[] for _ in range(b)]
    slot_rewards: list[list] = [[] for _ in range(b)]
    done: dict[int, EpisodeData] = {}
    for i in range(b):
        _start_demo(core, demo, i, todo, slot_episode, seed)
    while any(e is not None for e in slot_episode):
        robot, humans = _observation(core)
        states = joint_state(torch.as_tensor(robot, dtype=torch.float32),
                             torch.as_tensor(humans, dtype=torch.float32))
        velocity = demo.act(core)
        result = core.step(velocity)
        for i in range(b):
            index = slot_episode[i]
            if index is not None:
                slot_states[i].append(states[i])
                slot_rewards[i].append(float(result.reward[i]))
            if result.outcome[i] == NONE:
                continue
            if index is not None:
                done[index] = EpisodeData(
                    index=index, seed=episode_seed(seed, "il", index),
                    states=torch.stack(slot_states[i]), rewards=np.asarray(slot_rewards[i]),
                    outcome=OUTCOME_NAMES[int(result.outcome[i])],
                    discounted_return=float(core.discounted_return[i]),
                    time=float(core.time[i]))
                slot_states[i], slot_rewards[i] = [], []
            _start_demo(core, demo, i, todo, slot_episode, seed)
    return [done[i] for i in indices]


def _start_demo(core, demo, slot, todo, slot_episode, seed) -> None:
    if todo:
        index = todo.pop()
        slot_episode[slot] = index
        core.reset(slot, seed=episode_seed(seed, "il", index))
    else:  # nothing left: keep the slot stepping a dummy episode, ignored
        slot_episode[slot] = None
        core.reset(slot, seed=0)
    demo.reset(core, slot)
