"""The scripted human policy as an explicit callable (and as a torch module for torchrl).

Driving humans from outside with :class:`ScriptedHuman` gives exactly the default crowd:
its action is the motion model's scripted intent, which the environment recognises and
keeps re-computing every substep as the reference software does.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import nn

from socialzoo.envs.core import HUMAN_SELF_FEATURES
from socialzoo.sim import make_model

_PX, _PY = HUMAN_SELF_FEATURES.index("px"), HUMAN_SELF_FEATURES.index("py")
_GX, _GY = HUMAN_SELF_FEATURES.index("gx"), HUMAN_SELF_FEATURES.index("gy")
_R, _V = HUMAN_SELF_FEATURES.index("radius"), HUMAN_SELF_FEATURES.index("v_max")


class ScriptedHuman:
    """Callable human observation -> scripted intent (preferred velocity, m/s).

    Args:
        human_model: the crowd's motion model name ("orca", "sfm", "hsfm", ...).
        params: its parameter overrides (those that change the intent, e.g. ORCA's
            ``pref_speed``).
    """

    def __init__(self, human_model: str = "hsfm", params: Mapping[str, Any] | None = None):
        self.model = make_model(human_model, params)

    def intent(self, own: np.ndarray) -> np.ndarray:
        """Intents [..., 2] from human self-features [..., 10] (HUMAN_SELF_FEATURES)."""
        own = np.asarray(own, dtype=np.float64)
        return self.model.scripted_intent(own[..., [_PX, _PY]], own[..., [_GX, _GY]],
                                          own[..., _R], own[..., _V])

    def __call__(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """The action for one human's observation dict (its ``"self"`` entry is read)."""
        return self.intent(observation["self"]).astype(np.float32)


class ScriptedHumanModule(nn.Module):
    """:class:`ScriptedHuman` as a torch module: self-features [..., 10] -> actions [..., 2].

    Wrap it for torchrl's ``human`` group, e.g.
    ``TensorDictModule(ScriptedHumanModule("hsfm"), in_keys=[("human", "observation", "self")],
    out_keys=[("human", "action")])``.
    """

    def __init__(self, human_model: str = "hsfm", params: Mapping[str, Any] | None = None):
        super().__init__()
        self.policy = ScriptedHuman(human_model, params)

    def forward(self, own: torch.Tensor) -> torch.Tensor:
        intent = self.policy.intent(own.detach().cpu().numpy())
        return torch.as_tensor(intent, dtype=own.dtype, device=own.device)
