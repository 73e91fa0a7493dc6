"""On-policy actor-critic learning of LSTM-RL with torchrl: imitation, rollouts, PPO.

The study describes LSTM-RL as an actor-critic: one network
(:class:`~socialzoo.networks.lstm_rl.LSTMRLActorCritic`) with a value head V(s) and a
categorical policy over the 81 discrete actions, stochastic in training and greedy
(arg-max) at test time. This module trains it:

1. **Imitation warm start** (:meth:`ActorCriticLearner.imitation`): on demonstrator
   episodes (:func:`~socialzoo.rl.episodes.run_demonstrations`), the value head is
   regressed (MSE) to the discounted Monte-Carlo returns Σ_k γ̄^k r_{t+k} and the policy
   head is trained by cross-entropy on the demonstrator's velocity mapped to the nearest
   of the 81 actions; the loss is their sum, SGD with momentum as the value-based
   imitation (the spec: 50 epochs, lr 0.01, momentum 0.9, batch 100). The demonstrator's
   velocity u_t is read back from the next joint state (:func:`demonstration_velocities`).
2. **On-policy optimisation**: :meth:`~ActorCriticLearner.collect` runs B whole episodes
   with actions sampled from the policy, :meth:`~ActorCriticLearner.update` computes
   advantages with torchrl's :class:`~torchrl.objectives.value.GAE` and optimises
   torchrl's :class:`~torchrl.objectives.ClipPPOLoss` over them.

**Algorithm: clipped PPO with GAE** (rather than A2C): it takes several epochs of
minibatch steps from each batch of episodes, which matters with the reference's budget of
10,000 episodes, and its clipped ratio keeps those steps close to the collecting policy.
Its hyperparameters are not in the spec (the reference trained LSTM-RL value-based);
these are the usual PPO values (Schulman et al. 2017; torchrl's examples), all in
:class:`ActorCriticSettings`:

==================  ===========  ===================================================
discount γ̄          0.9^(Δt·v)   ``EnvConfig.discount`` = 0.9^(0.25·1) ≈ 0.974 per step
GAE λ               0.95         ``gae_lambda``
clip ε              0.2          ``clip_epsilon``
entropy coef        0.01         ``entropy_coeff`` (of the policy's entropy, nats)
critic coef         0.5          ``critic_coeff``, squared error ("l2") as the reference
episodes / batch    16           ``episodes_per_batch`` (≈ 1,000-3,000 transitions)
epochs / batch      4            ``epochs``
minibatch           256          ``minibatch_size`` (transitions)
optimizer           Adam 3e-4    ``lr``; gradient norm clipped at 0.5 (``max_grad_norm``)
advantages          normalised   per minibatch (``normalize_advantage``)
==================  ===========  ===================================================

Actions are read in the joint state's rotated frame (x toward the goal, see
:mod:`socialzoo.policies.learned_ac`); episodes are driven with the corresponding world
velocities, so the env runs with ``action_type="continuous"`` (the rest of the training
env -- look-ahead reward, invisible robot -- is as configured). A timeout is a
truncation: GAE bootstraps it with V(s_T); success and collision are terminal.

Reproducibility: episode ``k`` of a phase is seeded ``episode_seed(seed, phase, k)`` and
samples its actions with one uniform draw per step from its own stream
(:func:`sampling_rng`), so it is the same whatever slots or batch it runs in; the
minibatch order comes from the learner's generator, saved by :meth:`state_dict`.

No humans (``n_humans = 0``): joint states carry one padding row (see
:func:`~socialzoo.networks.lstm_rl.padded_joint_state`) and the LSTM's hidden state is
0. Imitation needs N >= 1: a demonstration's joint states hold the robot features only
in their human rows.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import TensorDict
from tensordict.nn import InteractionType, TensorDictModule
from torchrl.modules import ActorValueOperator, ProbabilisticActor, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.reward import NONE, OUTCOME_NAMES
from socialzoo.networks.lstm_rl import LSTMRLActorCritic, padded_joint_state
from socialzoo.policies.learned_ac import nearest_action, world_velocity
from socialzoo.rl.episodes import PHASES, EpisodeData, discounted_returns, episode_seed
from socialzoo.rl.settings import ActorCriticSettings  # noqa: F401  (its earlier home)

LOG_PROB_KEY = "sample_log_prob"
LOSS_KEYS = ("loss_objective", "loss_critic", "loss_entropy", "entropy", "clip_fraction",
             "kl_approx")


def sampling_rng(seed: int, phase: str, index: int) -> np.random.Generator:
    """The action-sampling stream of episode ``index`` of ``phase``."""
    return np.random.default_rng([int(seed), 200 + PHASES[phase], int(index)])


def demonstration_velocities(states: torch.Tensor, robot_step: float) -> torch.Tensor:
    """The robot's velocity u_t [T-1, 2] (m/s) over each step, in the frame of s_t.

    ``states`` [T, N, 13] are the joint states s_0 .. s_{T-1} of one episode (N >= 1).
    After step t the robot's velocity is u_t, seen in s_{t+1}'s frame as u' (features
    vx', vy'); that frame's goal is at (d_{t+1}, 0), so the robot's previous position is
    -u' Δt and the goal direction of s_t's frame is ψ = atan2(u'_y Δt, d_{t+1} + u'_x Δt):
    u_t = R(-ψ) u'.
    """
    if states.dim() != 3 or states.shape[-2] < 1:
        raise ValueError(f"demonstration states must be [T, N >= 1, 13], got "
                         f"{tuple(states.shape)}")
    nxt = states[1:, 0].double()
    d, vx, vy = nxt[:, 0], nxt[:, 4], nxt[:, 5]
    psi = torch.atan2(vy * robot_step, d + vx * robot_step)
    c, s = torch.cos(psi), torch.sin(psi)
    return torch.stack([c * vx + s * vy, c * vy - s * vx], dim=-1)


def imitation_data(demos: Sequence[EpisodeData], config: EnvConfig) -> TensorDict:
    """Imitation targets of demonstrator episodes as a TensorDict [sum T].

    Keys: ``"joint_state"`` [T, N, 13]; ``"value_target"`` [T, 1], the discounted
    Monte-Carlo return; ``"action"`` [T], the nearest goal-frame action to the
    demonstrator's velocity; ``"action_valid"`` [T] (False at each episode's last state,
    whose velocity is not observed).
    """
    if not demos:
        raise ValueError("imitation needs at least one demonstration episode")
    parts = []
    for ep in demos:
        states = ep.states
        if states.dim() != 3 or states.shape[-2] < 1:
            raise ValueError(f"demonstration {ep.index} has joint states of shape "
                             f"{tuple(states.shape)}: imitation needs n_humans >= 1")
        t = states.shape[0]
        actions = torch.zeros(t, dtype=torch.int64)
        valid = torch.zeros(t, dtype=torch.bool)
        if t > 1:
            velocity = demonstration_velocities(states, config.robot_step)
            actions[:-1] = nearest_action(velocity, config.robot_v_max)
            valid[:-1] = True
        returns = discounted_returns(np.asarray(ep.rewards, dtype=np.float64), config.discount)
        parts.append(TensorDict({
            "joint_state": states.float(),
            "value_target": torch.as_tensor(returns, dtype=torch.float32).unsqueeze(-1),
            "action": actions, "action_valid": valid}, batch_size=[t]))
    shapes = {p["joint_state"].shape[1:] for p in parts}
    if len(shapes) > 1:
        raise ValueError(f"demonstrations of different crowd sizes: {sorted(shapes)}")
    return torch.cat(parts)


def make_actor_critic_modules(network: LSTMRLActorCritic) -> ActorValueOperator:
    """torchrl modules over ``network``: ``"joint_state"`` -> ``"hidden"`` (the trunk),
    a :class:`ProbabilisticActor` (``"logits"`` -> categorical ``"action"`` and
    ``"sample_log_prob"``; sampling by default, the arg-max under
    ``set_exploration_type(ExplorationType.DETERMINISTIC)``) and a
    :class:`ValueOperator` (``"state_value"``), sharing the trunk's parameters."""
    common = TensorDictModule(network.trunk, in_keys=["joint_state"], out_keys=["hidden"])
    head = TensorDictModule(network.policy_head, in_keys=["hidden"], out_keys=["logits"])
    policy = ProbabilisticActor(head, in_keys=["logits"], out_keys=["action"],
                                distribution_class=torch.distributions.Categorical,
                                return_log_prob=True, log_prob_key=LOG_PROB_KEY,
                                default_interaction_type=InteractionType.RANDOM)
    value = ValueOperator(network.value_head, in_keys=["hidden"])
    return ActorValueOperator(common, policy, value)


@dataclass
class Rollout:
    """Transitions of whole episodes, concatenated in the order of their indices.

    ``data`` [T]: ``"joint_state"`` [T, N', 13] (N' = max(N, 1)), ``"action"`` [T]
    (goal-frame index), ``"sample_log_prob"`` [T], ``"episode"`` [T] (its index), and
    under ``"next"``: ``"joint_state"``, ``"reward"`` [T, 1], ``"done"``,
    ``"terminated"``, ``"truncated"`` [T, 1]. ``episodes``: one summary per episode
    (``index``, ``seed``, ``outcome``, ``return`` (discounted), ``steps``, ``time`` and
    ``time_to_goal`` (s)).
    """

    data: TensorDict
    episodes: list[dict]

    def summary(self) -> dict:
        """Mean discounted return and success rate over the episodes."""
        n = len(self.episodes)
        return {"episodes": n,
                "return": float(np.mean([e["return"] for e in self.episodes])) if n else math.nan,
                "success": sum(e["outcome"] == "success" for e in self.episodes) / max(n, 1)}


class ActorCriticLearner:
    """Imitation, rollouts and PPO updates of one :class:`LSTMRLActorCritic`.

    Args:
        network: the actor-critic (trained in place).
        config: the training env (its discount, robot step and v_max; the rollouts run in
            it with ``action_type="continuous"``).
        settings: PPO / GAE hyperparameters.
        seed: run seed (episode seeds and sampling streams, minibatch order).
        device: where the network, Adam and the loss live ("cpu", "cuda", "cuda:N"); the
            rollouts step on the CPU and sample their actions there, so they are the same
            episodes on every device (to float round-off of the network).
    """

    def __init__(self, network: LSTMRLActorCritic, config: EnvConfig,
                 settings: ActorCriticSettings | None = None, seed: int = 0,
                 device: str | torch.device = "cpu") -> None:
        from socialzoo.utils.devices import resolve_device

        if not isinstance(network, LSTMRLActorCritic):
            raise ValueError(f"the actor-critic learner trains an LSTMRLActorCritic, got "
                             f"{type(network).__name__}")
        if config.robot_kinematics != "holonomic":
            raise ValueError("LSTM-RL drives a holonomic robot; got robot_kinematics="
                             f"{config.robot_kinematics!r}")
        if network.n_actions != 81:
            raise ValueError(f"the actor-critic acts on the 81 discrete actions, the network "
                             f"has {network.n_actions}")
        self.settings = settings or ActorCriticSettings()
        self.settings.validate()
        self.device = resolve_device(device)
        self.network = network.to(self.device)
        self.config = config
        self.rollout_config = config.replace(action_type="continuous", render_mode=None)
        self.seed = int(seed)
        s = self.settings
        self.modules = make_actor_critic_modules(network)
        self.actor = self.modules.get_policy_operator()
        self.critic = self.modules.get_value_operator()
        self.advantage = GAE(gamma=config.discount, lmbda=s.gae_lambda,
                             value_network=self.critic, average_gae=False,
                             deactivate_vmap=True)  # the LSTM's packed path is data-dependent
        self.loss = ClipPPOLoss(self.actor, self.critic, clip_epsilon=s.clip_epsilon,
                                entropy_bonus=s.entropy_coeff > 0, entropy_coeff=s.entropy_coeff,
                                critic_coeff=s.critic_coeff, loss_critic_type="l2",
                                normalize_advantage=s.normalize_advantage)
        self.loss.set_keys(sample_log_prob=LOG_PROB_KEY)
        self.optimizer = torch.optim.Adam(network.parameters(), lr=s.lr)
        self.generator = torch.Generator().manual_seed(self.seed)
        self._core: SocialNavCore | None = None

    # -- imitation -----------------------------------------------------------------------

    def imitation_losses(self, data: TensorDict) -> dict[str, float]:
        """Mean value MSE and policy cross-entropy (nats) over imitation data."""
        with torch.no_grad():
            value_loss, policy_loss = self._imitation_terms(self._to_device(data))
        return {"loss_value": float(value_loss), "loss_policy": float(policy_loss)}

    def _imitation_terms(self, batch: TensorDict) -> tuple[torch.Tensor, torch.Tensor]:
        logits, value = self.network(batch["joint_state"])
        value_loss = F.mse_loss(value, batch["value_target"])
        valid = batch["action_valid"].to(logits.dtype)
        ce = F.cross_entropy(logits, batch["action"], reduction="none")
        policy_loss = (ce * valid).sum() / valid.sum().clamp(min=1.0)
        return value_loss, policy_loss

    def imitation(self, demos: Sequence[EpisodeData] | TensorDict, epochs: int = 50,
                  lr: float = 0.01, momentum: float = 0.9,
                  batch_size: int = 100) -> list[dict[str, float]]:
        """Imitation warm start on demonstrations (episodes, or :func:`imitation_data`).

        ``epochs`` passes of SGD (``lr``, ``momentum``) in shuffled batches of
        ``batch_size`` on value MSE + policy cross-entropy. Returns the mean losses of
        every epoch (``loss_value``, ``loss_policy``).
        """
        if epochs < 0 or batch_size < 1 or not lr > 0:
            raise ValueError(f"imitation needs epochs >= 0, batch_size >= 1, lr > 0; got "
                             f"{epochs!r}, {batch_size!r}, {lr!r}")
        data = demos if isinstance(demos, TensorDict) else imitation_data(demos, self.config)
        optimizer = torch.optim.SGD(self.network.parameters(), lr=lr, momentum=momentum)
        n = data.shape[0]
        history = []
        self.network.train()
        for _ in range(epochs):
            order = torch.randperm(n, generator=self.generator)
            totals, count = [0.0, 0.0], 0
            for start in range(0, n, batch_size):
                batch = self._to_device(data[order[start:start + batch_size]])
                value_loss, policy_loss = self._imitation_terms(batch)
                optimizer.zero_grad()
                (value_loss + policy_loss).backward()
                optimizer.step()
                totals[0] += value_loss.item()
                totals[1] += policy_loss.item()
                count += 1
            history.append({"loss_value": totals[0] / count, "loss_policy": totals[1] / count})
        return history

    # -- rollouts ------------------------------------------------------------------------

    def _core_for(self, slots: int) -> SocialNavCore:
        if self._core is None or self._core.batch_size != slots:
            self._core = SocialNavCore(self.rollout_config, batch_size=slots)
        return self._core

    def collect(self, indices: Sequence[int], phase: str = "train",
                greedy: bool = False) -> Rollout:
        """Whole episodes ``indices`` of ``phase``, ``settings.slots`` stepped together.

        Actions are sampled from the policy (``greedy=False``: training) or its arg-max
        (validation, tests). See :class:`Rollout` for what comes back.
        """
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {sorted(PHASES)}, got {phase!r}")
        indices = [int(i) for i in indices]
        if not indices or len(set(indices)) != len(indices):
            raise ValueError(f"collect needs distinct episode indices, got {indices}")
        b = min(self.settings.slots, len(indices))
        core = self._core_for(b)
        v_max = self.rollout_config.robot_v_max
        todo = indices[::-1]
        owner = [-1] * b                      # position in ``indices`` of each slot's episode
        rngs: list[np.random.Generator | None] = [None] * b
        position = {index: k for k, index in enumerate(indices)}

        def start(slot: int) -> None:
            if todo:
                index = todo.pop()
                owner[slot] = position[index]
                rngs[slot] = sampling_rng(self.seed, phase, index)
                core.reset(slot, seed=episode_seed(self.seed, phase, index))
            else:  # nothing left: a dummy episode keeps the slot stepping, ignored
                owner[slot] = -1
                core.reset(slot, seed=0)

        for slot in range(b):
            start(slot)
        steps: list[dict] = []
        summaries: list[dict | None] = [None] * len(indices)
        robot, states = self._observe(core)
        self.network.eval()
        while any(o >= 0 for o in owner):
            with torch.no_grad():
                logits, _ = self.network(self._to_device(states))
            logits = logits.cpu()  # actions are sampled on the CPU, beside the simulator
            log_probs = torch.log_softmax(logits, dim=-1)
            if greedy:
                actions = torch.argmax(logits, dim=-1).numpy()
            else:
                cum = torch.cumsum(log_probs.double().exp(), dim=-1).numpy()
                u = np.array([r.random() if r is not None and o >= 0 else 0.0
                              for r, o in zip(rngs, owner, strict=True)])
                actions = np.minimum((cum < u[:, None] * cum[:, -1:]).sum(axis=1),
                                     logits.shape[-1] - 1)
            actions_t = torch.as_tensor(actions, dtype=torch.int64)
            result = core.step(world_velocity(robot, actions, v_max))
            robot_next, next_states = self._observe(core)
            steps.append({"joint_state": states, "action": actions_t,
                          LOG_PROB_KEY: log_probs.gather(-1, actions_t[:, None])[:, 0],
                          "next_joint_state": next_states,
                          "reward": torch.as_tensor(result.reward, dtype=torch.float32),
                          "terminated": torch.as_tensor(result.terminated),
                          "truncated": torch.as_tensor(result.truncated),
                          "owner": torch.as_tensor(owner, dtype=torch.int64)})
            restarted = False
            for slot in np.flatnonzero(result.outcome != NONE):
                k = owner[slot]
                if k >= 0:
                    outcome = OUTCOME_NAMES[int(result.outcome[slot])]
                    time = float(core.time[slot])
                    summaries[k] = {
                        "index": indices[k], "seed": episode_seed(self.seed, phase, indices[k]),
                        "outcome": outcome, "return": float(core.discounted_return[slot]),
                        "steps": int(core.steps[slot]), "time": time,
                        "time_to_goal": time if outcome == "success" else math.nan}
                start(int(slot))
                restarted = True
            robot, states = self._observe(core) if restarted else (robot_next, next_states)
        return Rollout(self._assemble(steps, len(indices)), summaries)

    @staticmethod
    def _observe(core: SocialNavCore) -> tuple[np.ndarray, torch.Tensor]:
        """Robot observations [B, 9] (float64 of the float32 values) and padded joint
        states [B, N', 13] (float32), as the torchrl env hands them out."""
        robot, humans = core.robot_observation(dtype=np.float32)
        states = padded_joint_state(torch.from_numpy(robot), torch.from_numpy(humans))
        return robot.astype(np.float64), states

    @staticmethod
    def _assemble(steps: list[dict], n_episodes: int) -> TensorDict:
        owner = torch.stack([s["owner"] for s in steps])            # [S, B]
        t_idx, b_idx = torch.nonzero(owner >= 0, as_tuple=True)     # row-major: time order
        episode = owner[t_idx, b_idx]
        order = torch.argsort(episode, stable=True)                 # by episode, then time
        t_idx, b_idx = t_idx[order], b_idx[order]

        def pick(key: str) -> torch.Tensor:
            return torch.stack([s[key] for s in steps])[t_idx, b_idx]

        terminated = pick("terminated").unsqueeze(-1)
        truncated = pick("truncated").unsqueeze(-1)
        n = t_idx.shape[0]
        false = torch.zeros(n, 1, dtype=torch.bool)
        return TensorDict({
            "joint_state": pick("joint_state"), "action": pick("action"),
            LOG_PROB_KEY: pick(LOG_PROB_KEY), "episode": episode[order],
            "done": false, "terminated": false.clone(),
            "next": {"joint_state": pick("next_joint_state"),
                     "reward": pick("reward").unsqueeze(-1),
                     "done": terminated | truncated, "terminated": terminated,
                     "truncated": truncated},
        }, batch_size=[n])

    # -- PPO -----------------------------------------------------------------------------

    def update(self, batch: TensorDict | Rollout) -> dict[str, float]:
        """GAE advantages, then ``epochs`` passes of clipped-PPO minibatch steps.

        ``batch``: a :class:`Rollout` (or its ``data``) of whole episodes collected with
        the current weights. Returns the mean of each loss term over the minibatches
        (``loss_objective``, ``loss_critic``, ``loss_entropy``, ``entropy``,
        ``clip_fraction``, ``kl_approx``) and ``minibatches``.
        """
        data = batch.data if isinstance(batch, Rollout) else batch
        if data.shape[0] < 2:
            raise ValueError(f"a PPO update needs at least 2 transitions, got {data.shape[0]}")
        data = self._to_device(data.clone(False))
        s = self.settings
        self.network.train()
        with torch.no_grad():
            self.advantage(data)
        n = data.shape[0]
        chunks = max(1, round(n / s.minibatch_size))
        sums = dict.fromkeys(LOSS_KEYS, 0.0)
        count = 0
        params = list(self.network.parameters())
        for _ in range(s.epochs):
            order = torch.randperm(n, generator=self.generator)
            for index in order.tensor_split(chunks):
                out = self.loss(data[self._to_device(index)])
                total = out["loss_objective"] + out["loss_critic"]
                if "loss_entropy" in out.keys():
                    total = total + out["loss_entropy"]
                self.optimizer.zero_grad()
                total.backward()
                if s.max_grad_norm > 0:
                    torch.nn.utils.clip_grad_norm_(params, s.max_grad_norm)
                self.optimizer.step()
                for key in LOSS_KEYS:
                    if key in out.keys():
                        sums[key] += float(out[key].detach().mean())
                count += 1
        return {**{k: v / count for k, v in sums.items()}, "minibatches": float(count)}

    def _to_device(self, value):
        """A tensor / TensorDict on the learner's device (itself on the CPU)."""
        return value if self.device.type == "cpu" else value.to(self.device)

    # -- state ---------------------------------------------------------------------------

    def state_dict(self) -> dict:
        """Network weights, Adam state, minibatch generator and settings (plain values, CPU
        tensors)."""
        from socialzoo.utils.devices import cpu_copy

        return {"network": cpu_copy(dict(self.network.state_dict())),
                "optimizer": cpu_copy(copy.deepcopy(self.optimizer.state_dict())),
                "generator": self.generator.get_state(),
                "settings": dataclasses.asdict(self.settings), "seed": self.seed}

    def load_state_dict(self, state: dict) -> None:
        if state["settings"] != dataclasses.asdict(self.settings) or state["seed"] != self.seed:
            raise ValueError("actor-critic state of other settings or seed: "
                             f"{state['settings']}, seed {state['seed']}")
        self.network.load_state_dict(state["network"])
        self.optimizer.load_state_dict(copy.deepcopy(state["optimizer"]))
        self.generator.set_state(state["generator"])
