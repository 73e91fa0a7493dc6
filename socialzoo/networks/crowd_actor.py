"""The learned crowd's network and checkpoints: one shared MLP over every human's
goal-frame features (:mod:`socialzoo.envs.goal_frame_features`).

* :func:`crowd_mlp` — torchrl's ``MultiAgentMLP`` with shared parameters (the actor and,
  in :mod:`socialzoo.rl.mappo`, the critic); :func:`actor_network` — the actor's
  [..., n_agents, D] -> [..., n_agents, 4] (loc and scale of the tanh-normal intent);
* :class:`DeterministicActor` — its deterministic action tanh(loc) for any number of humans;
* :func:`save_human_checkpoint` / :func:`load_human_checkpoint` /
  :func:`actor_from_checkpoint` — the :mod:`socialzoo.networks.checkpoint` format with
  ``policy="learned_human"`` and the ``human_observation_layout`` loading checks.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import torch
from torch import nn
from torchrl.modules import MultiAgentMLP

from socialzoo.envs.goal_frame_features import (
    ACTION_DIM,
    FEATURE_VERSION,
    observation_dim,
    observation_layout,
)
from socialzoo.networks.checkpoint import check_weights, load_checkpoint, save_checkpoint
from socialzoo.networks.registry import register_network

#: The ``policy`` (and network kind) of a learned-crowd checkpoint.
POLICY = "learned_human"


def crowd_mlp(
    n_in: int, n_out: int, n_agents: int, hidden: Sequence[int], centralized: bool
) -> MultiAgentMLP:
    hidden = [int(h) for h in hidden]
    if not hidden or any(h < 1 for h in hidden):
        raise ValueError(f"hidden must be a non-empty list of widths >= 1, got {hidden!r}")
    return MultiAgentMLP(
        n_agent_inputs=n_in,
        n_agent_outputs=n_out,
        n_agents=n_agents,
        centralized=centralized,
        share_params=True,
        depth=len(hidden),
        num_cells=hidden,
        activation_class=nn.Tanh,
    )


def actor_network(n_agents: int, n_neighbors: int, hidden: Sequence[int]) -> MultiAgentMLP:
    """The shared decentralised actor MLP: [..., n_agents, D] -> [..., n_agents, 4]."""
    return crowd_mlp(observation_dim(n_neighbors), 2 * ACTION_DIM, n_agents, hidden, False)


@register_network(POLICY)
def _checkpoint_actor(n_neighbors: int, hidden: Sequence[int], n_agents: int = 1) -> MultiAgentMLP:
    """The actor MLP a learned-crowd checkpoint's weights fit (parameters are shared, so
    ``n_agents`` does not change them)."""
    return actor_network(1, n_neighbors, hidden)


class DeterministicActor(nn.Module):
    """The actor's deterministic action tanh(loc) for features [..., D] of any number of
    humans (the shared MLP applied to each one)."""

    def __init__(self, net: MultiAgentMLP) -> None:
        super().__init__()
        self.net = net

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        flat = features.reshape(-1, 1, features.shape[-1])
        out = self.net(flat).reshape(*features.shape[:-1], 2 * ACTION_DIM)
        return torch.tanh(out[..., :ACTION_DIM])


def save_human_checkpoint(
    path: str | os.PathLike,
    actor_weights: dict[str, torch.Tensor],
    *,
    n_neighbors: int,
    hidden: Sequence[int],
    n_agents: int,
    payload: dict[str, Any],
) -> None:
    """Write a learned-human checkpoint (``policy="learned_human"``). ``actor_weights`` is
    the state dict of the actor's ``MultiAgentMLP``."""
    save_checkpoint(
        path,
        {
            "policy": POLICY,
            "network": {
                "kind": POLICY,
                "dims": {
                    "n_neighbors": int(n_neighbors),
                    "hidden": [int(h) for h in hidden],
                    "n_agents": int(n_agents),
                },
            },
            "human_observation_layout": observation_layout(n_neighbors),
            "weights": {k: v.detach().cpu().clone() for k, v in actor_weights.items()},
            **payload,
        },
    )


def load_human_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """Read a learned-human checkpoint; ValueError when it holds another policy or was
    trained for another feature layout (naming the difference)."""
    data = load_checkpoint(path, verify_weights=False)
    if data.get("policy") != POLICY:
        raise ValueError(
            f"checkpoint {str(path)!r} holds policy {data.get('policy')!r}, not a "
            f"learned crowd ({POLICY!r}: train.py +experiment=learned_humans)"
        )
    layout = data.get("human_observation_layout") or {}
    dims = (data.get("network") or {}).get("dims") or {}
    expected = observation_layout(int(dims.get("n_neighbors", -1)))
    if layout != expected or layout.get("features") != FEATURE_VERSION:
        raise ValueError(
            f"checkpoint {str(path)!r} was trained for human observation layout "
            f"{layout!r}; this socialzoo reads {FEATURE_VERSION!r} layouts like "
            f"{expected!r}"
        )
    check_weights(data, f"checkpoint {str(path)!r}")
    return data


def actor_from_checkpoint(data: dict[str, Any]) -> tuple[DeterministicActor, int]:
    """(deterministic actor, n_neighbors) of a loaded learned-human checkpoint."""
    dims = data["network"]["dims"]
    net = actor_network(1, int(dims["n_neighbors"]), dims["hidden"])
    try:
        net.load_state_dict(data["weights"])
    except RuntimeError as exc:
        raise ValueError(
            f"learned-human checkpoint weights do not fit its network {dims}: {exc}"
        ) from None
    return DeterministicActor(net).eval(), int(dims["n_neighbors"])
