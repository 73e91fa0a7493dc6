"""Batched torchrl environment: B robot episodes with scripted crowds in one call.

``SocialNavBatchEnv(EnvConfig(...), batch_size=64)`` is a torchrl ``EnvBase`` with
``batch_size=[B]`` over one :class:`~socialzoo.envs.core.SocialNavCore`: every step
advances all B crowds together on the batched simulator. Slot ``b`` is exactly the
ParallelEnv reset with ``seed + b`` (its first episode) and then auto-reset from its own
random stream, so the transitions equal those of B separate envs.

Keys (float32 observations, as laid out in :mod:`socialzoo.envs.core`):
``"robot"`` [B, 9], ``"humans"`` [B, N + K, 7] (the humans, then the K =
``n_obstacle_rows`` static obstacles the robot sees, :mod:`socialzoo.envs.observations`),
``"action"`` [B, 2] (or [B] int64 for the
discrete action set), ``"reward"`` [B, 1], ``"done"``/``"terminated"``/``"truncated"``
[B, 1], plus ``"min_distance"`` [B, 1] (closest surface distance over the step's substeps,
m) and ``"outcome"`` [B, 1] (0 running, 1 success, 2 collision, 3 timeout).

``device`` ("cpu" by default, "cuda" / "cuda:N" when asked for) is where the env hands out
its tensors and reads its actions from; the simulator itself stays on the CPU (numba).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import AGENT_FEATURES, ROBOT_FEATURES, SocialNavCore
from socialzoo.envs.spaces import N_DISCRETE_ACTIONS
from socialzoo.envs.torchrl_slots import CoreSlotsEnv


class SocialNavBatchEnv(CoreSlotsEnv):
    """B independent social-navigation episodes for the robot, crowd scripted."""

    def __init__(
        self,
        config: EnvConfig | None = None,
        batch_size: int = 8,
        seed: int = 0,
        device: str | torch.device = "cpu",
        **options,
    ) -> None:
        """``config`` or keyword env options (:class:`EnvConfig`'s), ``batch_size`` B
        episodes, slot b first seeded ``seed + b``; ``device``: where the tensors go
        (ValueError naming a malformed value, or CUDA where there is none)."""
        from socialzoo.utils.devices import resolve_device

        device = resolve_device(device)
        if config is not None and options:
            raise ValueError(
                f"pass either an EnvConfig or keyword env options, not both "
                f"(got an EnvConfig and {sorted(options)})"
            )
        config = config if config is not None else EnvConfig.from_kwargs(**options)
        super().__init__(batch_size=torch.Size([batch_size]), device=device)
        self.config = config
        self.core = SocialNavCore(config, batch_size=batch_size)
        b, n = batch_size, config.n_humans
        self.observation_spec = Composite(
            robot=Unbounded(shape=(b, len(ROBOT_FEATURES)), dtype=torch.float32),
            humans=Unbounded(
                shape=(b, n + self.core.n_obstacle_rows, len(AGENT_FEATURES)), dtype=torch.float32
            ),
            min_distance=Unbounded(shape=(b, 1), dtype=torch.float32),
            outcome=Unbounded(shape=(b, 1), dtype=torch.int64),
            shape=(b,),
        )
        if config.action_type == "discrete":
            self.action_spec = Categorical(N_DISCRETE_ACTIONS, shape=(b,), dtype=torch.int64)
        else:
            v = config.robot_v_max
            high = [v, config.robot_omega_max] if config.robot_kinematics == "unicycle" else [v, v]
            high_t = torch.tensor(high, dtype=torch.float32).expand(b, 2)
            self.action_spec = Bounded(low=-high_t, high=high_t, shape=(b, 2), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(b, 1), dtype=torch.float32)
        self.done_spec = Composite(
            **{
                key: Categorical(2, shape=(b, 1), dtype=torch.bool)
                for key in ("done", "terminated", "truncated")
            },
            shape=(b,),
        )
        self._pending_seeds: list[int | None] = [None] * b
        self._set_seed(seed)

    @property
    def n_obstacle_rows(self) -> int:
        """K, the static obstacle rows after the humans: rows N .. N + K - 1 of
        ``"humans"``."""
        return self.core.n_obstacle_rows

    def _observation(self, outcome: np.ndarray, min_distance: np.ndarray) -> dict:
        robot, humans = self.core.robot_observation(dtype=np.float32)
        return {
            "robot": torch.as_tensor(robot, dtype=torch.float32),
            "humans": torch.as_tensor(humans, dtype=torch.float32),
            "min_distance": torch.as_tensor(min_distance, dtype=torch.float32).unsqueeze(-1),
            "outcome": torch.as_tensor(outcome, dtype=torch.int64).unsqueeze(-1),
        }

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        b = self.batch_size[0]
        self._reset_slots(tensordict)
        done = torch.zeros(b, 1, dtype=torch.bool)
        obs = self._observation(np.zeros(b, np.int64), np.full(b, np.inf))
        return TensorDict(
            {**obs, "done": done, "terminated": done.clone(), "truncated": done.clone()},
            batch_size=self.batch_size,
            device=self.device,
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action").detach().cpu().numpy()
        if self.config.action_type != "discrete" and not np.all(np.isfinite(action)):
            raise ValueError("robot actions contain NaN or inf")
        result = self.core.step(action)
        terminated = torch.as_tensor(result.terminated).unsqueeze(-1)
        truncated = torch.as_tensor(result.truncated).unsqueeze(-1)
        return TensorDict(
            {
                **self._observation(result.outcome, result.min_distance),
                "reward": torch.as_tensor(result.reward, dtype=torch.float32).unsqueeze(-1),
                "done": terminated | truncated,
                "terminated": terminated,
                "truncated": truncated,
            },
            batch_size=self.batch_size,
            device=self.device,
        )
