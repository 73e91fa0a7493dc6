"""The look-ahead policy as a torchrl module, with the reference's epsilon-greedy
exploration: what the value-based trainers collect episodes with.

The planner and the humans' predictor themselves (test-time pieces) are in
:mod:`socialzoo.policies.lookahead`; they are re-exported here for code written against
the earlier layout.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from socialzoo.envs.core import SocialNavCore
from socialzoo.networks.joint_state import joint_state
from socialzoo.policies.lookahead import (  # noqa: F401  (re-exported: the earlier layout)
    PREDICTORS,
    HumanPredictor,
    LookaheadPlanner,
    LookaheadResult,
    check_predictor,
)


def epsilon_greedy(greedy: int, epsilon: float, n_actions: int, rng: np.random.Generator) -> int:
    """The reference's rule: with probability ε a uniformly random action, else greedy.

    Exactly one uniform draw decides, and a random action draws one more integer.
    """
    if rng.random() < epsilon:
        return int(rng.integers(n_actions))
    return int(greedy)


class LookaheadActor(TensorDictModuleBase):
    """The look-ahead policy as a torchrl module: ``robot``/``humans`` -> ``action``.

    For :class:`~socialzoo.envs.torchrl_env.SocialNavBatchEnv` (discrete actions). With
    ``predictor="model"`` it reads the env's simulator state (``core``). ε-greedy with
    its own generator (``set_episode``); ``epsilon=0`` is greedy.
    """

    in_keys = ["robot", "humans"]
    out_keys = ["action", "joint_state"]

    def __init__(self, planner: LookaheadPlanner, predictor: HumanPredictor,
                 core: SocialNavCore | None = None, epsilon: float = 0.0,
                 rng: np.random.Generator | None = None) -> None:
        super().__init__()
        if predictor.predictor == "model" and core is None:
            raise ValueError("predictor='model' needs the env's core")
        self.planner = planner
        self.predictor = predictor
        self.core = core
        self.epsilon = float(epsilon)
        self.rng = rng if rng is not None else np.random.default_rng(0)

    def set_episode(self, epsilon: float, rng: np.random.Generator) -> None:
        self.epsilon = float(epsilon)
        self.rng = rng

    def select(self, robot: np.ndarray, humans: np.ndarray) -> np.ndarray:
        """Action indices [B] for observations robot [B, 9], neighbours [B, N + K, 7]."""
        b = robot.shape[0]
        explore = [self.rng.random() < self.epsilon for _ in range(b)]
        actions = np.zeros(b, dtype=np.int64)
        if not all(explore):
            if self.predictor.predictor == "model":
                nxt = self.predictor.from_core(self.core)
            else:
                nxt = self.predictor.from_observation(humans)
            actions[:] = self.planner.evaluate(robot, humans, *nxt).actions
        for i in range(b):
            if explore[i]:
                actions[i] = self.rng.integers(self.planner.n_actions)
        return actions

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        robot = tensordict.get("robot")
        humans = tensordict.get("humans")
        actions = self.select(robot.double().numpy(), humans.double().numpy())
        tensordict.set("action", torch.as_tensor(actions, dtype=torch.int64))
        tensordict.set("joint_state", joint_state(robot, humans))
        return tensordict
