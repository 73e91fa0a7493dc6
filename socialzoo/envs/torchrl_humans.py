"""Batched torchrl environment for the ``human`` group: B crowds of learned humans.

``HumanGroupEnv(EnvConfig(robot=False, ...), batch_size=16)`` is a torchrl ``EnvBase``
with ``batch_size=[B]`` over one :class:`~socialzoo.envs.core.SocialNavCore`, every human
an agent of the group ``"human"``; slot b starts with ``seed + b`` and auto-resets from
its own stream. Keys:

* ``("human", "observation")`` [B, N, D] float32: each human's policy features
  (:func:`socialzoo.envs.goal_frame_features.goal_frame_features`, ``n_neighbors``
  slots);
* ``("human", "action")`` [B, N, 2] in [-1, 1]: the intent in the human's goal frame in
  units of its v0 (:func:`~socialzoo.envs.goal_frame_features.intent_from_action`);
* ``("human", "reward")`` [B, N, 1]: the humans' reward (``EnvConfig.human_reward``);
* ``("human", "success")`` / ``("human", "arrived")`` [B, N, 1] float32: per-human
  bookkeeping (first goal reached without / with an earlier collision);
* ``"done"`` / ``"terminated"`` / ``"truncated"`` [B, 1]: the episode's (shared by all).

The robot is absent (``config.robot`` False: every human has reached its first goal ends
an episode) or driven by ``robot_policy`` (a :class:`socialzoo.policies.RobotPolicy`, e.g.
``make_policy("orca")`` or a trained ``make_policy("sarl", checkpoint=...)``), through
:meth:`~socialzoo.policies.RobotPolicy.act_batch` once per step for all B slots (the
value-based look-ahead scores B x 81 candidates in one pass; with ``predictor="model"`` it
reads this env's core, slot by slot).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.goal_frame_features import (
    ACTION_DIM,
    goal_frame_features,
    intent_from_action,
    observation_dim,
)
from socialzoo.envs.torchrl_slots import CoreSlotsEnv


class HumanGroupEnv(CoreSlotsEnv):
    """B independent crowds whose humans are the agents of the ``human`` group."""

    def __init__(
        self,
        config: EnvConfig,
        batch_size: int = 16,
        seed: int = 0,
        n_neighbors: int = 4,
        robot_policy=None,
    ) -> None:
        if config.n_humans < 1:
            raise ValueError(f"the human group needs n_humans >= 1, got {config.n_humans}")
        if config.robot and robot_policy is None:
            raise ValueError(
                "config.robot is True: pass robot_policy (a RobotPolicy) or use robot=False"
            )
        if robot_policy is not None and not config.robot:
            raise ValueError("robot_policy given but config.robot is False (no robot)")
        if isinstance(n_neighbors, bool) or not isinstance(n_neighbors, int) or n_neighbors < 1:
            raise ValueError(f"n_neighbors must be an integer >= 1, got {n_neighbors!r}")
        super().__init__(batch_size=torch.Size([batch_size]))
        self.config = config
        self.n_neighbors = n_neighbors
        self.robot_policy = robot_policy
        self.core = SocialNavCore(config, batch_size=batch_size)
        b, n, d = batch_size, config.n_humans, observation_dim(n_neighbors)
        self.n_agents = n
        self.observation_spec = Composite(
            human=Composite(
                observation=Unbounded(shape=(b, n, d), dtype=torch.float32),
                success=Unbounded(shape=(b, n, 1), dtype=torch.float32),
                arrived=Unbounded(shape=(b, n, 1), dtype=torch.float32),
                shape=(b, n),
            ),
            shape=(b,),
        )
        self.action_spec = Composite(
            human=Composite(
                action=Bounded(low=-1.0, high=1.0, shape=(b, n, ACTION_DIM), dtype=torch.float32),
                shape=(b, n),
            ),
            shape=(b,),
        )
        self.reward_spec = Composite(
            human=Composite(reward=Unbounded(shape=(b, n, 1), dtype=torch.float32), shape=(b, n)),
            shape=(b,),
        )
        self.done_spec = Composite(
            **{
                key: Categorical(2, shape=(b, 1), dtype=torch.bool)
                for key in ("done", "terminated", "truncated")
            },
            shape=(b,),
        )
        self._given = np.ones((b, n), dtype=bool)
        self._pending_seeds: list[int | None] = [None] * b
        self._set_seed(seed)

    def _human_obs(self) -> tuple[torch.Tensor, torch.Tensor]:
        own, seen_robot, others = self.core.human_observation(dtype=np.float32)
        own_t = torch.from_numpy(own)
        feats = goal_frame_features(
            own_t, torch.from_numpy(seen_robot), torch.from_numpy(others), self.n_neighbors
        )
        return own_t, feats

    def _group(self, feats: torch.Tensor) -> dict:
        core = self.core
        arrived = torch.from_numpy(core.arrived).float().unsqueeze(-1)
        success = torch.from_numpy(core.arrived & ~core.human_collided).float().unsqueeze(-1)
        return {"observation": feats, "success": success, "arrived": arrived}

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        b = self.batch_size[0]
        self._reset_slots(tensordict)
        if self.robot_policy is not None:
            self.robot_policy.reset(self.config)
        _, feats = self._human_obs()
        self._own = None
        done = torch.zeros(b, 1, dtype=torch.bool)
        return TensorDict(
            {
                "human": TensorDict(self._group(feats), batch_size=(b, self.n_agents)),
                "done": done,
                "terminated": done.clone(),
                "truncated": done.clone(),
            },
            batch_size=self.batch_size,
        )

    def _robot_actions(self) -> np.ndarray | None:
        if self.robot_policy is None:
            return None
        robot, humans = self.core.robot_observation(dtype=np.float32)
        return np.asarray(
            self.robot_policy.act_batch(robot, humans, core=self.core), dtype=np.float64
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get(("human", "action")).detach().float()
        if not torch.isfinite(action).all():
            raise ValueError("human actions contain NaN or inf")
        own, _ = self._human_obs()  # the frame the actions were chosen in
        intent = intent_from_action(action, own).double().numpy()
        result = self.core.step(self._robot_actions(), intent, self._given)
        _, feats = self._human_obs()
        b = self.batch_size[0]
        terminated = torch.as_tensor(result.terminated).reshape(b, 1)
        truncated = torch.as_tensor(result.truncated).reshape(b, 1)
        group = self._group(feats)
        group["reward"] = torch.as_tensor(result.human_reward, dtype=torch.float32).unsqueeze(-1)
        return TensorDict(
            {
                "human": TensorDict(group, batch_size=(b, self.n_agents)),
                "done": terminated | truncated,
                "terminated": terminated,
                "truncated": truncated,
            },
            batch_size=self.batch_size,
        )
