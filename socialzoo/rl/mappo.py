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

Checkpoints (:func:`save_human_checkpoint`) use :mod:`socialzoo.networks.checkpoint`'s format
with ``policy="learned_human"`` and a ``human_observation_layout``
(:func:`socialzoo.policies.learned_human.observation_layout`) that loading checks.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

from socialzoo.envs.goal_frame_features import observation_dim
from socialzoo.networks.crowd_actor import (  # noqa: F401  (re-exported: the earlier layout)
    DeterministicActor,
    actor_from_checkpoint,
    actor_network,
    crowd_mlp,
    load_human_checkpoint,
    save_human_checkpoint,
)

GROUP = "human"
OBS = (GROUP, "observation")
ACTION = (GROUP, "action")
LOG_PROB = (GROUP, "action_log_prob")
VALUE = (GROUP, "state_value")
REWARD = (GROUP, "reward")
DONE = (GROUP, "done")
TERMINATED = (GROUP, "terminated")
CRITICS = ("mappo", "ippo")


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
    net = crowd_mlp(observation_dim(n_neighbors), 1, n_agents, hidden, critic == "mappo")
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


__all__ = ["ACTION", "CRITICS", "GROUP", "OBS", "DeterministicActor", "actor_from_checkpoint",
           "advantages", "build_actor", "build_critic", "build_loss", "expand_done",
           "load_human_checkpoint", "save_human_checkpoint"]
