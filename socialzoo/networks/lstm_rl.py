"""LSTM-RL's networks: an LSTM over the humans sorted by distance, then an MLP.

The architecture of the reference (CrowdNav's ``lstm_rl`` value network without the
interaction module, ``global_state_dim = 50``, ``mlp2_dims = 150, 100, 100, 1``):

* the N robot-human joint states [..., N, 13] (:mod:`.joint_state`) are sorted by
  *decreasing* centre distance robot-human (the joint-state feature ``d_robot``, index 11),
  so the closest human is fed last and weighs most on the final hidden state;
* an LSTM (13 -> hidden 50) runs over that sequence from a zero state; its final hidden
  state h is concatenated with the 6 robot features (the first 6 of any row);
* an MLP 56 -> 150 -> 100 -> 100 (ReLU between layers).

Two networks share this trunk (:class:`LSTMRLTrunk`):

* :class:`LSTMRLValueNet` (``kind = "lstm_rl_value"``): the MLP ends in one output,
  V(s) [..., 1] -- the value-based reading (as the reference's software trained it),
  a drop-in for :class:`~socialzoo.networks.sarl.SARLValueNet` in the look-ahead;
* :class:`LSTMRLActorCritic` (``kind = "lstm_rl"``): two linear heads on the trunk's
  100 features, V(s) [..., 1] and logits [..., 81] of a categorical policy over the
  discrete actions -- the actor-critic reading (as the study describes it).

The sort is batched (``argsort`` + ``gather``): the value network scores B x 81
candidate states in one pass. It sorts by the distance *in the state it is given* (for a
look-ahead candidate: after the robot's move; the reference sorted once per decision, by
the current distance); ties keep the input order (a stable sort).

No humans: rows whose human radius (index 10) is exactly 0 are padding, not humans (a
real human has a positive radius). They are left out of the LSTM (a packed sequence),
and a state with no human at all gets h = 0, the LSTM's initial state. :func:`padded_joint_state`
builds such a state for an empty crowd (n_humans = 0): one padding row that carries the
robot features.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence

from socialzoo.networks.cadrl import mlp
from socialzoo.networks.joint_state import (
    JOINT_HUMAN_FEATURES,
    JOINT_STATE_DIM,
    ROBOT_STATE_DIM,
    joint_state,
)
from socialzoo.networks.registry import register_network

#: Index (in a 13-feature joint state) of the sort key, the centre distance robot-human.
DISTANCE_INDEX = ROBOT_STATE_DIM + JOINT_HUMAN_FEATURES.index("d_robot")
#: Index of the human's radius; 0 marks a padding row (no human).
RADIUS_INDEX = ROBOT_STATE_DIM + JOINT_HUMAN_FEATURES.index("radius")
N_ACTIONS = 81


def padded_joint_state(robot: torch.Tensor, humans: torch.Tensor) -> torch.Tensor:
    """Joint states [..., max(N, 1), 13] from observations robot [..., 9], humans [..., N, 7].

    Equal to :func:`~socialzoo.networks.joint_state.joint_state` when N >= 1; for an
    empty crowd one padding row: the 6 robot features and 7 zeros (human radius 0).
    """
    if humans.shape[-2] >= 1:
        return joint_state(robot, humans)
    dummy = torch.zeros(
        *humans.shape[:-2], 1, humans.shape[-1], dtype=humans.dtype, device=humans.device
    )
    state = joint_state(robot, dummy)
    state[..., ROBOT_STATE_DIM:] = 0.0
    return state


def sort_by_distance(states: torch.Tensor) -> torch.Tensor:
    """Rows of ``states`` [..., N, 13] in decreasing robot-human distance (closest last),
    padding rows (radius 0) after all humans; a stable sort."""
    valid = states[..., RADIUS_INDEX] != 0
    key = torch.where(
        valid, states[..., DISTANCE_INDEX], torch.full_like(states[..., DISTANCE_INDEX], -torch.inf)
    )
    order = torch.argsort(key, dim=-1, descending=True, stable=True)
    return torch.gather(states, -2, order.unsqueeze(-1).expand_as(states))


def _check_states(states: torch.Tensor) -> None:
    if states.dim() < 2 or states.shape[-1] != JOINT_STATE_DIM:
        raise ValueError(
            f"LSTM-RL takes joint states [..., N, {JOINT_STATE_DIM}], got shape "
            f"{tuple(states.shape)}"
        )
    if states.shape[-2] < 1:
        raise ValueError(
            "LSTM-RL needs N >= 1 rows per state (the robot features live in "
            "them): for an empty crowd use padded_joint_state (one padding row)"
        )


def _widths(name: str, dims: Sequence[int]) -> list[int]:
    out = [int(d) for d in dims]
    if not out or min(out) < 1:
        raise ValueError(f"lstm_rl {name} must be positive widths, got {out}")
    return out


class LSTMRLTrunk(nn.Module):
    """Sorted humans -> LSTM final hidden h, [robot features, h] -> MLP features.

    ``features(states)`` maps [..., N, 13] to [..., mlp_dims[-1]] (ReLU after every layer
    when ``last_relu``, otherwise the last layer is linear).
    """

    def __init__(self, lstm_hidden_dim: int, mlp_dims: Sequence[int], last_relu: bool) -> None:
        super().__init__()
        hidden = int(lstm_hidden_dim)
        if hidden < 1:
            raise ValueError(f"lstm_rl lstm_hidden_dim must be >= 1, got {lstm_hidden_dim!r}")
        self.hidden_dim = hidden
        self.lstm = nn.LSTM(JOINT_STATE_DIM, hidden, batch_first=True)
        self.mlp = mlp(ROBOT_STATE_DIM + hidden, mlp_dims, last_relu=last_relu)

    def crowd_encoding(self, states: torch.Tensor) -> torch.Tensor:
        """The LSTM's final hidden state [..., H] over the sorted humans (0: no human)."""
        _check_states(states)
        lead, n = states.shape[:-2], states.shape[-2]
        flat = sort_by_distance(states.reshape(-1, n, JOINT_STATE_DIM))
        valid = flat[..., RADIUS_INDEX] != 0
        if bool(valid.all()):
            _, (h, _) = self.lstm(flat)
            h = h[-1]
        else:
            lengths = valid.sum(dim=-1)
            if not bool(lengths.any()):
                h = flat.new_zeros(flat.shape[0], self.hidden_dim)
            else:
                packed = pack_padded_sequence(
                    flat, lengths.clamp(min=1).cpu(), batch_first=True, enforce_sorted=False
                )
                _, (h, _) = self.lstm(packed)
                h = h[-1] * (lengths > 0).unsqueeze(-1).to(h.dtype)
        return h.reshape(*lead, self.hidden_dim)

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        """states [..., N, 13] (N >= 1) -> features [..., mlp_dims[-1]]."""
        h = self.crowd_encoding(states)
        return self.mlp(torch.cat([states[..., 0, :ROBOT_STATE_DIM], h], dim=-1))


@register_network("lstm_rl_value")
class LSTMRLValueNet(nn.Module):
    """V(s) [..., 1] of joint states [..., N, 13]: the value-based LSTM-RL."""

    kind = "lstm_rl_value"

    def __init__(
        self, lstm_hidden_dim: int = 50, mlp_dims: Sequence[int] = (150, 100, 100, 1)
    ) -> None:
        super().__init__()
        dims = _widths("mlp_dims", mlp_dims)
        if dims[-1] != 1:
            raise ValueError(f"lstm_rl_value mlp_dims must end in 1, got {dims}")
        self.dims = {"lstm_hidden_dim": int(lstm_hidden_dim), "mlp_dims": dims}
        self.trunk = LSTMRLTrunk(lstm_hidden_dim, dims, last_relu=False)

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        """states [..., N, 13] (N >= 1, padding rows allowed) -> values [..., 1]."""
        return self.trunk(states)


@register_network("lstm_rl")
class LSTMRLActorCritic(nn.Module):
    """One trunk, two heads: V(s) [..., 1] and policy logits [..., n_actions].

    The actions are the indices of the reference's discrete set
    (:func:`~socialzoo.envs.robot.discrete_action_set`), read in the joint state's
    rotated frame (x toward the goal; see :mod:`socialzoo.rl.actor_critic`).
    """

    kind = "lstm_rl"

    def __init__(
        self,
        lstm_hidden_dim: int = 50,
        mlp_dims: Sequence[int] = (150, 100, 100),
        n_actions: int = N_ACTIONS,
    ) -> None:
        super().__init__()
        dims = _widths("mlp_dims", mlp_dims)
        if int(n_actions) < 1:
            raise ValueError(f"lstm_rl n_actions must be >= 1, got {n_actions!r}")
        self.dims = {
            "lstm_hidden_dim": int(lstm_hidden_dim),
            "mlp_dims": dims,
            "n_actions": int(n_actions),
        }
        self.n_actions = int(n_actions)
        self.trunk = LSTMRLTrunk(lstm_hidden_dim, dims, last_relu=True)
        self.value_head = nn.Linear(dims[-1], 1)
        self.policy_head = nn.Linear(dims[-1], self.n_actions)

    def forward(self, states: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """states [..., N, 13] -> (logits [..., n_actions], values [..., 1])."""
        x = self.trunk(states)
        return self.policy_head(x), self.value_head(x)

    def value(self, states: torch.Tensor) -> torch.Tensor:
        """V(s) [..., 1]."""
        return self.value_head(self.trunk(states))

    def probabilities(self, states: torch.Tensor) -> torch.Tensor:
        """The policy's action distribution [..., n_actions] (sums to 1)."""
        return torch.softmax(self.policy_head(self.trunk(states)), dim=-1)
