"""Multi-agent PPO for the ``human`` group: shared actor, MAPPO / IPPO critic, ClipPPOLoss.

* **Actor**: a ``torchrl.modules.MultiAgentMLP`` (shared parameters, decentralised: each
  human reads only its own features, :func:`socialzoo.policies.learned_human.human_features`)
  giving the (loc, scale) of a tanh-normal over the goal-frame intent in [-1, 1]^2 (units
  of v0); a ``ProbabilisticActor`` samples ``("human", "action")`` and its log-probability
  ``("human", "action_log_prob")``.
* **Critic**: a ``MultiAgentMLP`` with shared parameters giving ``("human", "state_value")``;
  ``critic="mappo"`` is centralised (every human's value reads all humans' features),
  ``critic="ippo"`` decentralised (its own features only).
* **Loss**: torchrl's ``ClipPPOLoss`` on the group keys, advantages by ``GAE`` (the
  episode's shared done flag expanded to every human).

Checkpoints (:func:`save_human_checkpoint`) use :mod:`socialzoo.rl.checkpoint`'s format
with ``policy="learned_human"`` and a ``human_observation_layout``
(:func:`socialzoo.policies.learned_human.observation_layout`) that loading checks.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

from socialzoo.policies.learned_human import (
    ACTION_DIM,
    FEATURE_VERSION,
    POLICY,
    observation_dim,
    observation_layout,
)
from socialzoo.rl.checkpoint import check_weights, load_checkpoint, save_checkpoint

GROUP = "human"
OBS = (GROUP, "observation")
ACTION = (GROUP, "action")
LOG_PROB = (GROUP, "action_log_prob")
VALUE = (GROUP, "state_value")
REWARD = (GROUP, "reward")
DONE = (GROUP, "done")
TERMINATED = (GROUP, "terminated")
CRITICS = ("mappo", "ippo")


def _mlp(n_in: int, n_out: int, n_agents: int, hidden: Sequence[int], centralized: bool
         ) -> MultiAgentMLP:
    hidden = [int(h) for h in hidden]
    if not hidden or any(h < 1 for h in hidden):
        raise ValueError(f"hidden must be a non-empty list of widths >= 1, got {hidden!r}")
    return MultiAgentMLP(n_agent_inputs=n_in, n_agent_outputs=n_out, n_agents=n_agents,
                         centralized=centralized, share_params=True, depth=len(hidden),
                         num_cells=hidden, activation_class=nn.Tanh)


def actor_network(n_agents: int, n_neighbors: int, hidden: Sequence[int]) -> MultiAgentMLP:
    """The shared decentralised actor MLP: [..., n_agents, D] -> [..., n_agents, 4]."""
    return _mlp(observation_dim(n_neighbors), 2 * ACTION_DIM, n_agents, hidden, False)


def build_actor(n_agents: int, n_neighbors: int = 4, hidden: Sequence[int] = (128, 128)
                ) -> ProbabilisticActor:
    """The stochastic actor over the ``human`` group (tanh-normal in [-1, 1]^2)."""
    net = nn.Sequential(actor_network(n_agents, n_neighbors, hidden),
                        NormalParamExtractor(scale_mapping="biased_softplus_0.5"))
    module = TensorDictModule(net, in_keys=[OBS], out_keys=[(GROUP, "loc"), (GROUP, "scale")])
    return ProbabilisticActor(module, in_keys=[(GROUP, "loc"), (GROUP, "scale")],
                              out_keys=[ACTION], distribution_class=TanhNormal,
                              distribution_kwargs={"low": -1.0, "high": 1.0},
                              return_log_prob=True, log_prob_key=LOG_PROB)


def build_critic(n_agents: int, n_neighbors: int = 4, hidden: Sequence[int] = (128, 128),
                 critic: str = "mappo") -> TensorDictModule:
    """The value network over the ``human`` group: centralised ("mappo") or not ("ippo")."""
    if critic not in CRITICS:
        raise ValueError(f"critic must be one of {CRITICS}, got {critic!r}")
    net = _mlp(observation_dim(n_neighbors), 1, n_agents, hidden, critic == "mappo")
    return TensorDictModule(net, in_keys=[OBS], out_keys=[VALUE])


def build_loss(actor: ProbabilisticActor, critic: TensorDictModule, *, gamma: float = 0.99,
               lmbda: float = 0.95, clip_epsilon: float = 0.2, entropy_coeff: float = 1e-3,
               critic_coeff: float = 1.0) -> ClipPPOLoss:
    """``ClipPPOLoss`` on the group keys with a GAE value estimator (advantages are
    normalised over the whole batch, every human included, by :func:`advantages`)."""
    loss = ClipPPOLoss(actor_network=actor, critic_network=critic, clip_epsilon=clip_epsilon,
                       entropy_coeff=entropy_coeff, critic_coeff=critic_coeff,
                       normalize_advantage=False, loss_critic_type="smooth_l1")
    loss.set_keys(reward=REWARD, action=ACTION, sample_log_prob=LOG_PROB, value=VALUE,
                  done=DONE, terminated=TERMINATED)
    loss.make_value_estimator(ValueEstimators.GAE, gamma=gamma, lmbda=lmbda)
    return loss


def expand_done(batch) -> None:
    """Copy the episode-level ``("next", "done"/"terminated")`` [..., 1] to every human,
    ``("next", "human", ...)`` [..., N, 1], as GAE on the group keys reads them."""
    shape = batch.get(("next", *REWARD)).shape
    for key in ("done", "terminated"):
        batch.set(("next", GROUP, key), batch.get(("next", key)).unsqueeze(-1).expand(shape))


@torch.no_grad()
def advantages(loss: ClipPPOLoss, batch, normalize: bool = True) -> None:
    """GAE advantages and value targets of a collected batch [..., T] in place
    (``("human", "advantage")``, ``("human", "value_target")``), after
    :func:`expand_done`; with ``normalize`` the advantages get zero mean and unit variance
    over the batch and every human."""
    expand_done(batch)
    loss.value_estimator(batch, params=loss.critic_network_params,
                         target_params=loss.target_critic_network_params)
    if normalize:
        adv = batch.get(loss.tensor_keys.advantage)
        batch.set(loss.tensor_keys.advantage, (adv - adv.mean()) / adv.std().clamp_min(1e-6))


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


def save_human_checkpoint(path: str | os.PathLike, actor_weights: dict[str, torch.Tensor],
                          *, n_neighbors: int, hidden: Sequence[int], n_agents: int,
                          payload: dict[str, Any]) -> None:
    """Write a learned-human checkpoint (``policy="learned_human"``). ``actor_weights`` is
    the state dict of the actor's ``MultiAgentMLP``."""
    save_checkpoint(path, {
        "policy": POLICY,
        "network": {"kind": POLICY, "dims": {"n_neighbors": int(n_neighbors),
                                             "hidden": [int(h) for h in hidden],
                                             "n_agents": int(n_agents)}},
        "human_observation_layout": observation_layout(n_neighbors),
        "weights": {k: v.detach().cpu().clone() for k, v in actor_weights.items()},
        **payload,
    })


def load_human_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """Read a learned-human checkpoint; ValueError when it holds another policy or was
    trained for another feature layout (naming the difference)."""
    data = load_checkpoint(path, verify_weights=False)
    if data.get("policy") != POLICY:
        raise ValueError(f"checkpoint {str(path)!r} holds policy {data.get('policy')!r}, not a "
                         f"learned crowd ({POLICY!r}: train.py +experiment=learned_humans)")
    layout = data.get("human_observation_layout") or {}
    dims = (data.get("network") or {}).get("dims") or {}
    expected = observation_layout(int(dims.get("n_neighbors", -1)))
    if layout != expected or layout.get("features") != FEATURE_VERSION:
        raise ValueError(f"checkpoint {str(path)!r} was trained for human observation layout "
                         f"{layout!r}; this socialzoo reads {FEATURE_VERSION!r} layouts like "
                         f"{expected!r}")
    check_weights(data, f"checkpoint {str(path)!r}")
    return data


def actor_from_checkpoint(data: dict[str, Any]) -> tuple[DeterministicActor, int]:
    """(deterministic actor, n_neighbors) of a loaded learned-human checkpoint."""
    dims = data["network"]["dims"]
    net = actor_network(1, int(dims["n_neighbors"]), dims["hidden"])
    try:
        net.load_state_dict(data["weights"])
    except RuntimeError as exc:
        raise ValueError(f"learned-human checkpoint weights do not fit its network {dims}: "
                         f"{exc}") from None
    return DeterministicActor(net).eval(), int(dims["n_neighbors"])


__all__ = ["ACTION", "CRITICS", "GROUP", "OBS", "DeterministicActor", "actor_from_checkpoint",
           "advantages", "build_actor", "build_critic", "build_loss", "expand_done",
           "load_human_checkpoint", "save_human_checkpoint"]
