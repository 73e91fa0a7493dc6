"""The learned crowd: one trained actor driving the env's learned humans.

One shared-parameter policy drives every learned human (the ``human`` group), reading each
human's goal-frame features (:mod:`socialzoo.envs.goal_frame_features`) and giving its
intent (goal frame, units of v0). :class:`LearnedCrowd` is the env's crowd controller for
``EnvConfig(human_policy="learned", human_checkpoint=PATH)`` (registered by the
``socialzoo`` package, :mod:`socialzoo.envs.crowd_control`); it acts with the actor's
deterministic action tanh(loc).
"""

from __future__ import annotations

import os

import numpy as np
import torch
from torch import nn

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.goal_frame_features import (  # noqa: F401  (re-exported: the earlier layout)
    ACTION_DIM,
    FEATURE_VERSION,
    NEIGHBOR_DIM,
    OWN_DIM,
    goal_frame,
    goal_frame_features,
    intent_from_action,
    observation_dim,
    observation_layout,
)
from socialzoo.networks.crowd_actor import (
    POLICY,  # noqa: F401  (re-exported: the earlier layout)
    actor_from_checkpoint,
    load_human_checkpoint,
)

#: The earlier name of :func:`~socialzoo.envs.goal_frame_features.goal_frame_features`.
human_features = goal_frame_features


class LearnedCrowd:
    """Drives the env's learned humans with a trained actor (deterministic: tanh(loc)).

    Built from ``EnvConfig.human_checkpoint`` (:meth:`from_config`); :meth:`intent` maps the
    env's human observation [B, N, ...] to preferred velocities [B, N, 2] (m/s) for every
    human at once.
    """

    def __init__(self, actor: nn.Module, n_neighbors: int, source: str = "") -> None:
        self.actor = actor.eval()
        self.n_neighbors = int(n_neighbors)
        self.source = source

    @classmethod
    def from_checkpoint(cls, path: str | os.PathLike) -> LearnedCrowd:
        """Load a learned-human checkpoint; ValueError when it is not one, or was trained
        for another feature layout."""
        data = load_human_checkpoint(path)
        actor, n_neighbors = actor_from_checkpoint(data)
        return cls(actor, n_neighbors, source=str(path))

    @classmethod
    def from_config(cls, config: EnvConfig) -> LearnedCrowd:
        """The crowd of ``config.human_checkpoint`` (the env's crowd-controller factory)."""
        return cls.from_checkpoint(config.human_checkpoint)

    @torch.no_grad()
    def intent(self, own: np.ndarray, seen_robot: np.ndarray, others: np.ndarray
               ) -> np.ndarray:
        """[B, N, 2] preferred velocities (m/s) for every human (float64)."""
        own_t = torch.as_tensor(own, dtype=torch.float32)
        feats = goal_frame_features(own_t, torch.as_tensor(seen_robot, dtype=torch.float32),
                                    torch.as_tensor(others, dtype=torch.float32),
                                    self.n_neighbors)
        action = self.actor(feats)
        return intent_from_action(action, own_t).double().numpy()
