"""The scripted human policy as an explicit callable (and as a torch module for torchrl).

Driving humans from outside with :class:`ScriptedHuman` gives exactly the default crowd:
its action is the motion model's scripted intent, which the environment recognises and
keeps re-computing every substep as the reference software does.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from socialzoo.envs.observations import HUMAN_SELF_FEATURES, human_self
from socialzoo.sim import MixedModel, MotionModel, make_crowd_model

_PX, _PY = HUMAN_SELF_FEATURES.index("px"), HUMAN_SELF_FEATURES.index("py")
_GX, _GY = HUMAN_SELF_FEATURES.index("gx"), HUMAN_SELF_FEATURES.index("gy")
_R, _V = HUMAN_SELF_FEATURES.index("radius"), HUMAN_SELF_FEATURES.index("v_max")


class ScriptedHuman:
    """Callable human observation -> scripted intent (preferred velocity, m/s).

    Args:
        human_model: the crowd's motion model name ("orca", "sfm", "hsfm", ...), or one
            name per human (a crowd of mixed models: the env's resolved
            ``config.human_model``).
        params: the parameter overrides (those that change the intent, e.g. ORCA's
            ``pref_speed``), flat or per model name as ``EnvConfig.human_model_params``.
    """

    def __init__(self, human_model: str | Sequence[str] = "hsfm",
                 params: Mapping[str, Any] | None = None):
        self.model = make_crowd_model(human_model, params)

    def intent(self, own: np.ndarray) -> np.ndarray:
        """Intents [..., 2] from human self-features [..., 10] (HUMAN_SELF_FEATURES; whole
        flat observations work too, only their first 10 entries are read); for mixed
        models ``own`` holds every human, [..., N, 10] in index order."""
        return _intent(self.model, own)

    def __call__(self, observation: np.ndarray | Mapping[str, np.ndarray],
                 agent: str | None = None) -> np.ndarray:
        """The action for one human's observation (its flat vector or its structured view;
        only its own features are read); with mixed models ``agent`` ("human_i") names the
        human, whose model is used."""
        own = human_self(observation)
        model = self.model
        if isinstance(model, MixedModel) and np.ndim(own) == 1:
            model = model.models[model.owner[_agent_index(agent, model)]]
        return _intent(model, own).astype(np.float32)


def _intent(model: MotionModel, own: np.ndarray) -> np.ndarray:
    own = np.asarray(own, dtype=np.float64)
    return model.scripted_intent(own[..., [_PX, _PY]], own[..., [_GX, _GY]], own[..., _R],
                                 own[..., _V])


def _agent_index(agent: str | None, model: MixedModel) -> int:
    """Index of ``agent`` ("human_i") in a mixed crowd."""
    n = model.owner.shape[0]
    if agent is None:
        raise ValueError("this crowd mixes motion models: name the human, "
                         "policy(observation, 'human_i')")
    head, _, tail = str(agent).partition("_")
    if head != "human" or not tail.isdigit() or int(tail) >= n:
        raise ValueError(f"agent must be one of human_0 .. human_{n - 1}, got {agent!r}")
    return int(tail)


class ScriptedHumanModule(nn.Module):
    """:class:`ScriptedHuman` as a torch module: human observations [..., 16 + 7(N-1)] (or
    their self-features [..., 10]) -> actions [..., 2].

    With mixed models the input holds the whole group, [..., N, L]. Wrap it for torchrl's
    ``human`` group, e.g. ``TensorDictModule(ScriptedHumanModule("hsfm"),
    in_keys=[("human", "observation")], out_keys=[("human", "action")])``.
    """

    def __init__(self, human_model: str | Sequence[str] = "hsfm",
                 params: Mapping[str, Any] | None = None):
        super().__init__()
        self.policy = ScriptedHuman(human_model, params)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        intent = self.policy.intent(observation.detach().cpu().numpy())
        return torch.as_tensor(intent, dtype=observation.dtype, device=observation.device)
