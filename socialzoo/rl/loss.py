"""The value loss as a torchrl ``LossModule``, and the value targets.

The loss is the reference's MSE between V(s_t) and the target y_t:

* ``targets="at_insert"`` (the reference): y_t is computed once, when the episode enters
  memory, with the target network of that moment (:meth:`ValueLoss.episode_targets`):
  y_t = r_t + γ̄ V_target(s_{t+1}), and y_t = r_t for the last state of the episode
  (terminal: success or collision; the reference stores no timeout episodes).
* ``targets="at_sample"`` (DQN-style): the transition is stored and y_t is recomputed
  for every batch with the current target network.

The target parameters are torchrl's (``convert_to_functional(...,
create_target_params=True)``): a frozen copy of the value network's parameters, copied
again by a :class:`torchrl.objectives.utils.HardUpdate` on every :meth:`update_target`
(every 50 episodes in the reference); the target value is the value network run with
them in place.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import NestedKey, TensorDict, TensorDictBase
from tensordict.nn import TensorDictParams
from torch import nn
from torchrl.objectives import LossModule
from torchrl.objectives.utils import HardUpdate

from socialzoo.networks.precision import check_precision_name, forward_precision
from socialzoo.rl.fused import fused_loss_grad
from socialzoo.rl.memory import TARGET_MODES


class ValueLoss(LossModule):
    """MSE value loss of a state-value network with a hard-updated target network.

    Input keys (torchrl's settable keys, :meth:`set_keys`): ``state`` [..., N, 13] and
    ``value`` [..., 1] (at_insert) or ``reward`` [..., 1], ``next_state`` [..., N, 13],
    ``terminal`` [..., 1] (at_sample). Output: ``"loss_value"``.
    """

    @dataclass
    class _AcceptedKeys:
        """The input entries :meth:`forward` reads (``loss.set_keys(state=...)``)."""

        state: NestedKey = "state"
        value: NestedKey = "value"
        reward: NestedKey = "reward"
        next_state: NestedKey = "next_state"
        terminal: NestedKey = "terminal"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    value_network: nn.Module
    value_network_params: TensorDictParams
    target_value_network_params: TensorDictParams

    def __init__(self, value_network: nn.Module, discount: float,
                 targets: str = "at_insert", precision: str = "float32") -> None:
        """``precision``: of :meth:`loss_and_grad`'s forward ("float32", or "bfloat16": its
        products under autocast, the gradient by autograd; :mod:`socialzoo.networks.precision`)."""
        super().__init__()
        if targets not in TARGET_MODES:
            raise ValueError(f"targets must be one of {TARGET_MODES}, got {targets!r}")
        self.precision = check_precision_name(precision)
        if not 0.0 < discount <= 1.0:
            raise ValueError(f"discount must be in (0, 1], got {discount!r}")
        # the network keeps its own parameters (the optimizer's); the target is a copy
        self.convert_to_functional(value_network, "value_network", create_target_params=True)
        self._target_updater = HardUpdate(self, value_network_update_interval=1)
        self.discount = float(discount)
        self.targets = targets
        # the hand-written gradient is float32's
        self._fused = fused_loss_grad(value_network) if precision == "float32" else None

    def update_target(self) -> None:
        """Hard update: target parameters <- the value network's."""
        self._target_updater.step()

    @torch.no_grad()
    def target_value(self, state: torch.Tensor) -> torch.Tensor:
        """V_target(state): the value network run with the target parameters."""
        with self.target_value_network_params.to_module(self.value_network):
            return self.value_network(state)

    def target_state_dict(self) -> dict[str, torch.Tensor]:
        """The target parameters under the value network's ``state_dict`` names."""
        return {k: v.detach().clone()
                for k, v in self.target_value_network_params.flatten_keys(".").items()}

    def load_target_state_dict(self, state: Mapping[str, torch.Tensor]) -> None:
        """Set the target parameters from :meth:`target_state_dict` (or the value network's
        ``state_dict``: the same names); KeyError naming a missing or unknown one."""
        flat = self.target_value_network_params.flatten_keys(".")
        if set(state) != set(flat.keys()):
            raise KeyError(f"target weights {sorted(set(state) ^ set(flat.keys()))} do not "
                           f"match the value network's parameters")
        with torch.no_grad():
            for key, value in state.items():
                flat[key].copy_(value)

    def batch_targets(self, reward: torch.Tensor, next_state: torch.Tensor,
                      terminal: torch.Tensor) -> torch.Tensor:
        """y = r + γ̄ (1 - terminal) V_target(s') for a batch ([..., 1] each)."""
        bootstrap = self.target_value(next_state)
        return reward + self.discount * (~terminal).to(reward.dtype) * bootstrap

    def episode_targets(self, states: torch.Tensor, rewards: np.ndarray) -> torch.Tensor:
        """At-insert targets [T, 1] of one episode (states [T, N, 13], rewards [T]), on the
        CPU (the target network's forward pass runs on its own device)."""
        rewards_t = torch.as_tensor(np.asarray(rewards), dtype=torch.float64)
        target = rewards_t.clone()
        if states.shape[0] > 1:
            device = next(self.value_network.parameters()).device
            nxt = self.target_value(states[1:].to(device))[:, 0].double().cpu()
            target[:-1] += self.discount * nxt
        return target.to(torch.float32).unsqueeze(-1)

    def value_loss(self, state: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """MSE between V(state) and ``target`` (the hot path: plain tensors)."""
        return F.mse_loss(self.value_network(state), target)

    def loss_and_grad(self, state: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """The value loss, with its gradient accumulated into the parameters' ``.grad``.

        The same as ``value_loss(state, target).backward()`` (to float32 round-off), by
        the hand-written pass of :mod:`socialzoo.rl.fused` where it covers the network
        (float32); in bfloat16 the forward runs under autocast and autograd differentiates it.
        Returns the detached loss.
        """
        if self._fused is not None and state.dim() == 3:
            return self._fused(state, target)
        if self.precision == "float32":
            loss = self.value_loss(state, target)
        else:
            with forward_precision(self.precision, state.device):
                loss = self.value_loss(state, target)
        loss.backward()
        return loss.detach()

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        keys = self.tensor_keys
        if self.targets == "at_insert":
            target = tensordict.get(keys.value)
        else:
            target = self.batch_targets(tensordict.get(keys.reward),
                                        tensordict.get(keys.next_state),
                                        tensordict.get(keys.terminal))
        loss = self.value_loss(tensordict.get(keys.state), target)
        return TensorDict({"loss_value": loss}, batch_size=[])
