"""Experience collection: a torchrl collector of whole episodes, in process or beside it.

:class:`EpisodeCollector` is a torchrl ``BaseCollector`` over the torchrl env
:class:`~socialzoo.envs.torchrl_env.SocialNavBatchEnv` (one episode slot) and the
look-ahead actor: each iteration yields one complete training episode as a TensorDict,
seeded by its index (:func:`~socialzoo.rl.episodes.episode_seed`). By default it steps
the env's engine directly (``use_rollout=False``: the same transitions without the
per-step TensorDict round trip); ``use_rollout=True`` collects with ``env.rollout``.

The learner talks to a collector through :class:`InlineCollector` (everything in this
process) or :class:`ProcessCollector` (a worker process on the other core, so that
collection overlaps with the updates; with ``policy_lag=1`` the learner collects episode
k + 1 there while it runs the updates of episode k). Both take requests with the weights
to use (a snapshot: the learner keeps training meanwhile) and serve validation jobs in
the gaps between training episodes.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections import OrderedDict, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torch.nn.utils import parameters_to_vector, vector_to_parameters
from torchrl.collectors import BaseCollector

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.reward import OUTCOME_NAMES
from socialzoo.envs.torchrl_env import SocialNavBatchEnv
from socialzoo.policies.lookahead import HumanPredictor, LookaheadPlanner
from socialzoo.rl.episodes import (
    EpisodeData,
    episode_seed,
    exploration_rng,
    run_demonstrations,
    run_episode,
)
from socialzoo.rl.lookahead import LookaheadActor


def episode_to_tensordict(ep: EpisodeData) -> TensorDict:
    """An episode as a TensorDict [T]: joint states, rewards, done flags."""
    t = ep.steps
    done = torch.zeros(t, 1, dtype=torch.bool)
    done[-1] = True
    return TensorDict({
        "joint_state": ep.states,
        "next": {"reward": torch.as_tensor(ep.rewards, dtype=torch.float64).unsqueeze(-1),
                 "done": done},
        "index": torch.full((t,), ep.index, dtype=torch.int64),
    }, batch_size=[t])


class EpisodeCollector(BaseCollector):
    """torchrl collector yielding one whole ε-greedy look-ahead episode per iteration.

    Args:
        config: the training env's options (discrete actions, look-ahead reward).
        network: the value network the actor uses (weights via ``update_policy_weights_``).
        seed: run seed; episode k is seeded ``episode_seed(seed, "train", k)``.
        predictor: "model" or "constant_velocity" (see :mod:`socialzoo.policies.lookahead`).
        epsilon: ε for episode k (callable), used by the iterator.
        use_rollout: collect with ``env.rollout`` instead of stepping the engine.
    """

    def __init__(self, config: EnvConfig, network: nn.Module, seed: int = 0,
                 predictor: str = "model", epsilon: Callable[[int], float] | None = None,
                 use_rollout: bool = False) -> None:
        super().__init__()
        if config.action_type != "discrete":
            raise ValueError("the look-ahead collector needs action_type='discrete'")
        self.config = config
        self.env = SocialNavBatchEnv(config, batch_size=1, seed=0)
        self.network = network
        self.actor = LookaheadActor(LookaheadPlanner(network, config),
                                    HumanPredictor(config, predictor), core=self.env.core)
        self.seed = int(seed)
        self.epsilon = epsilon or (lambda k: 0.0)
        self.use_rollout = use_rollout
        self.next_index = 0

    def collect(self, index: int, epsilon: float) -> EpisodeData:
        """Training episode ``index`` with exploration ``epsilon``."""
        seed = episode_seed(self.seed, "train", index)
        rng = exploration_rng(self.seed, index)
        if not self.use_rollout:
            return run_episode(self.env.core, self.actor, index, seed, epsilon, rng)
        self.actor.set_episode(epsilon, rng)
        self.env.set_seed(seed)
        td = self.env.rollout(self.config.max_steps + 1, self.actor, break_when_any_done=True,
                              auto_reset=True)[0]
        core = self.env.core
        return EpisodeData(index=index, seed=seed, states=td["joint_state"],
                           rewards=td["next", "reward"][:, 0].double().numpy(),
                           outcome=OUTCOME_NAMES[int(td["next", "outcome"][-1, 0])],
                           discounted_return=float(core.discounted_return[0]),
                           time=float(core.time[0]))

    def validate(self, seeds: list[int]) -> list[dict]:
        """Greedy episodes with the given env seeds (summaries)."""
        return [{"seed": s, **run_episode(self.env.core, self.actor, k, s, 0.0,
                                          np.random.default_rng(0)).summary()}
                for k, s in enumerate(seeds)]

    # -- torchrl collector API ---------------------------------------------------------------

    def iterator(self) -> Iterator[TensorDictBase]:
        while True:
            index = self.next_index
            self.next_index += 1
            yield episode_to_tensordict(self.collect(index, self.epsilon(index)))

    def update_policy_weights_(self, weights=None, **kwargs) -> None:
        """Load ``weights`` (a state dict or a flat parameter vector) into the actor."""
        if weights is None:
            return
        with torch.no_grad():
            if isinstance(weights, torch.Tensor):
                vector_to_parameters(weights, self.network.parameters())
            else:
                self.network.load_state_dict(weights)

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        self.seed = int(seed)
        return self.seed

    def state_dict(self) -> OrderedDict:
        return OrderedDict(seed=self.seed, next_index=self.next_index)

    def load_state_dict(self, state_dict: OrderedDict) -> None:
        self.seed = int(state_dict["seed"])
        self.next_index = int(state_dict["next_index"])

    def shutdown(self, timeout: float | None = None, close_env: bool = True, **kwargs) -> None:
        if close_env and not self.env.is_closed:
            self.env.close()


# -- the learner's side ------------------------------------------------------------------------


@dataclass
class CollectorSpec:
    """Everything a collector (in a worker process too) needs to rebuild itself."""

    config: EnvConfig
    network_factory: Callable[[], nn.Module]
    seed: int
    predictor: str = "model"
    demo_slots: int = 32
    safety_space: float = 0.15
    demonstrator: str = "crowd_model"
    threads: int = 1


def _build(spec: CollectorSpec) -> EpisodeCollector:
    return EpisodeCollector(spec.config, spec.network_factory(), seed=spec.seed,
                            predictor=spec.predictor)


class InlineCollector:
    """Collection in this process (``collector="inline"``): every request runs at once."""

    def __init__(self, spec: CollectorSpec) -> None:
        self.spec = spec
        self.collector = _build(spec)
        self._episodes: dict[int, EpisodeData] = {}
        self._validations: deque = deque()
        self._demos: list[EpisodeData] | None = None

    def request_episode(self, index: int, epsilon: float, weights: torch.Tensor) -> None:
        self.collector.update_policy_weights_(weights)
        self._episodes[index] = self.collector.collect(index, epsilon)

    def episode(self, index: int) -> EpisodeData:
        return self._episodes.pop(index)

    def request_validation(self, tag: int, weights: torch.Tensor, seeds: list[int]) -> None:
        self.collector.update_policy_weights_(weights)
        self._validations.append((tag, self.collector.validate(list(seeds))))

    def finished_validations(self, wait: bool = False) -> list[tuple[int, list[dict]]]:
        out = list(self._validations)
        self._validations.clear()
        return out

    def request_demonstrations(self, indices: list[int]) -> None:
        self._demos = run_demonstrations(self.spec.config, indices, self.spec.seed,
                                         self.spec.safety_space, self.spec.demo_slots,
                                         self.spec.demonstrator)

    def demonstrations(self) -> list[EpisodeData]:
        demos, self._demos = self._demos or [], None
        return demos

    def close(self) -> None:
        self.collector.shutdown()


def _worker(conn, spec: CollectorSpec) -> None:
    """The collector process: training episodes first, validation in the gaps."""
    from socialzoo.sim import set_sim_threads

    set_sim_threads(1)  # crowds stepped serially: this process has one core
    torch.set_num_threads(spec.threads)
    collector = _build(spec)
    val_net = spec.network_factory()
    val_collector = EpisodeCollector(spec.config, val_net, seed=spec.seed,
                                     predictor=spec.predictor)
    jobs: deque = deque()  # [tag, weights, seeds, rows]
    loaded_val = None
    while True:
        if jobs and not conn.poll():
            tag, weights, seeds, rows = jobs[0]
            if loaded_val != tag:
                val_collector.update_policy_weights_(weights)
                loaded_val = tag
            rows.extend(val_collector.validate([seeds[len(rows)]]))
            if len(rows) == len(seeds):
                conn.send(("validation", tag, rows))
                jobs.popleft()
            continue
        msg = conn.recv()
        kind = msg[0]
        if kind == "stop":
            break
        if kind == "episode":
            _, index, epsilon, weights = msg
            collector.update_policy_weights_(weights)
            conn.send(("episode", index, collector.collect(index, epsilon)))
        elif kind == "validation":
            jobs.append([msg[1], msg[2], msg[3], []])
        elif kind == "demonstrations":
            demos = run_demonstrations(spec.config, msg[1], spec.seed, spec.safety_space,
                                       spec.demo_slots, spec.demonstrator)
            conn.send(("demonstrations", demos))
    collector.shutdown()
    val_collector.shutdown()
    conn.close()


class ProcessCollector:
    """Collection in a worker process (``collector="process"``), talking over a pipe."""

    def __init__(self, spec: CollectorSpec) -> None:
        self.spec = spec
        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        env = dict(os.environ)
        os.environ.setdefault("OMP_NUM_THREADS", str(spec.threads))
        try:
            self.process = ctx.Process(target=_worker, args=(child, spec), daemon=True)
            self.process.start()
        finally:
            os.environ.clear()
            os.environ.update(env)
        child.close()
        self._episodes: dict[int, EpisodeData] = {}
        self._validations: list[tuple[int, list[dict]]] = []
        self._demos: list[EpisodeData] | None = None

    def _receive(self) -> None:
        try:
            msg = self.conn.recv()
        except (EOFError, OSError):
            raise RuntimeError("the collector process died (see its error above)") from None
        if msg[0] == "episode":
            self._episodes[msg[1]] = msg[2]
        elif msg[0] == "validation":
            self._validations.append((msg[1], msg[2]))
        elif msg[0] == "demonstrations":
            self._demos = msg[1]

    def request_episode(self, index: int, epsilon: float, weights: torch.Tensor) -> None:
        self.conn.send(("episode", index, float(epsilon), weights.clone()))

    def episode(self, index: int) -> EpisodeData:
        while index not in self._episodes:
            self._receive()
        return self._episodes.pop(index)

    def request_validation(self, tag: int, weights: torch.Tensor, seeds: list[int]) -> None:
        self.conn.send(("validation", tag, weights.clone(), list(seeds)))

    def finished_validations(self, wait: bool = False) -> list[tuple[int, list[dict]]]:
        while self.conn.poll():
            self._receive()
        if wait:
            while not self._validations:
                self._receive()
        out, self._validations = self._validations, []
        return out

    def request_demonstrations(self, indices: list[int]) -> None:
        self.conn.send(("demonstrations", list(indices)))

    def demonstrations(self) -> list[EpisodeData]:
        while self._demos is None:
            self._receive()
        demos, self._demos = self._demos, None
        return demos

    def close(self) -> None:
        if self.process.is_alive():
            try:
                self.conn.send(("stop",))
            except (BrokenPipeError, OSError):
                pass
            self.process.join(timeout=10)
            if self.process.is_alive():
                self.process.terminate()
        self.conn.close()


def flat_weights(network: nn.Module) -> torch.Tensor:
    """A detached CPU copy of the network's parameters as one vector (what collectors, which
    act on the CPU beside the simulator, get)."""
    vector = parameters_to_vector([p.detach() for p in network.parameters()])
    return vector.clone() if vector.device.type == "cpu" else vector.cpu()
