"""The value loss as a torchrl ``LossModule``, and the value targets.

The loss is the reference's MSE between V(s_t) and the target y_t:

* ``targets="at_insert"`` (the reference): y_t is computed once, when the episode enters
  memory, with the target network of that moment (:meth:`ValueLoss.episode_targets`):
  y_t = r_t + γ̄ V_target(s_{t+1}), and y_t = r_t for the last state of the episode
  (terminal: success or collision; the reference stores no timeout episodes).
* ``targets="at_sample"`` (DQN-style): the transition is stored and y_t is recomputed
  for every batch with the current target network.

The target network is a copy of the value network refreshed by :meth:`update_target`
(every 50 episodes in the reference).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import NestedKey, TensorDict, TensorDictBase
from torch import nn
from torchrl.objectives import LossModule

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

    def __init__(self, value_network: nn.Module, discount: float,
                 targets: str = "at_insert") -> None:
        super().__init__()
        if targets not in TARGET_MODES:
            raise ValueError(f"targets must be one of {TARGET_MODES}, got {targets!r}")
        if not 0.0 < discount <= 1.0:
            raise ValueError(f"discount must be in (0, 1], got {discount!r}")
        self.value_network = value_network
        self.target_network = copy.deepcopy(value_network)
        for p in self.target_network.parameters():
            p.requires_grad_(False)
        self.discount = float(discount)
        self.targets = targets
        self._fused = fused_loss_grad(value_network)

    def update_target(self) -> None:
        """Hard update: target network <- value network."""
        with torch.no_grad():
            for t, p in zip(self.target_network.parameters(), self.value_network.parameters(),
                            strict=True):
                t.copy_(p)

    def batch_targets(self, reward: torch.Tensor, next_state: torch.Tensor,
                      terminal: torch.Tensor) -> torch.Tensor:
        """y = r + γ̄ (1 - terminal) V_target(s') for a batch ([..., 1] each)."""
        with torch.no_grad():
            bootstrap = self.target_network(next_state)
        return reward + self.discount * (~terminal).to(reward.dtype) * bootstrap

    def episode_targets(self, states: torch.Tensor, rewards: np.ndarray) -> torch.Tensor:
        """At-insert targets [T, 1] of one episode (states [T, N, 13], rewards [T]), on the
        CPU (the target network's forward pass runs on its own device)."""
        rewards_t = torch.as_tensor(np.asarray(rewards), dtype=torch.float64)
        target = rewards_t.clone()
        if states.shape[0] > 1:
            device = next(self.target_network.parameters()).device
            with torch.no_grad():
                nxt = self.target_network(states[1:].to(device))[:, 0].double().cpu()
            target[:-1] += self.discount * nxt
        return target.to(torch.float32).unsqueeze(-1)

    def value_loss(self, state: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """MSE between V(state) and ``target`` (the hot path: plain tensors)."""
        return F.mse_loss(self.value_network(state), target)

    def loss_and_grad(self, state: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """The value loss, with its gradient accumulated into the parameters' ``.grad``.

        The same as ``value_loss(state, target).backward()`` (to float32 round-off), by
        the hand-written pass of :mod:`socialzoo.rl.fused` where it covers the network.
        Returns the detached loss.
        """
        if self._fused is not None and state.dim() == 3:
            return self._fused(state, target)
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
