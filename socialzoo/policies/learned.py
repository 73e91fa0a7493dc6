"""Trained value-based robot policies ("cadrl", "sarl", "lstm_rl_value") behind the shared
interface.

``make_policy("sarl", checkpoint="runs/.../checkpoints/best.pt")`` loads a checkpoint
written by ``train.py`` (see :mod:`socialzoo.networks.checkpoint`) and acts greedily by the
one-step look-ahead over the 81 actions (:mod:`socialzoo.policies.lookahead`).

The humans' next state for the look-ahead: the robot policy interface only sees the
observation, so a policy built on its own predicts it at constant velocity (CrowdNav's
alternative to querying the env). :meth:`LearnedValuePolicy.bind` hands it an env's
:class:`~socialzoo.envs.core.SocialNavCore`, after which ``predictor="model"`` queries the
crowd's motion model as the reference's test runs did; ``evaluate.py`` and the study's
test blocks bind the env and use ``predictor="model"`` (``conf/policy/*.yaml``).

The static obstacles the robot sees are neighbours like the humans (rows after them,
velocity 0): the value network takes them as static humans, the look-ahead keeps them
still and its reward counts them like humans (:mod:`socialzoo.policies.lookahead`).
"""

from __future__ import annotations

import numpy as np
import torch

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.observations import RobotObservation, robot_parts
from socialzoo.networks.cadrl import CADRLValueNet
from socialzoo.networks.joint_state import joint_state
from socialzoo.networks.lstm_rl import LSTMRLValueNet
from socialzoo.networks.sarl import SARLValueNet
from socialzoo.policies.base import RobotPolicy, register_policy

VALUE_NETWORKS = {"cadrl": CADRLValueNet, "sarl": SARLValueNet, "lstm_rl_value": LSTMRLValueNet}


class LearnedValuePolicy(RobotPolicy):
    """Greedy one-step look-ahead with a trained value network.

    Args:
        checkpoint: path of a ``train.py`` checkpoint (``best.pt`` / ``last.pt``).
        predictor: "constant_velocity" (default) or "model" (needs :meth:`bind`).
        network: an already built value network instead of a checkpoint (tests, training).
        precision: of the network's forward, "float32" (default) or "bfloat16" (off by
            default; only where the network's device does bfloat16 natively, refused
            elsewhere when the policy is reset; :mod:`socialzoo.networks.precision`).
    """

    action_types = ("continuous", "discrete")
    network_kind = ""
    #: candidate-neighbour rows (observations x 81 actions x neighbours) one network pass of
    #: :meth:`act_batch` scores at most; larger batches go in groups (None: no limit). The
    #: pairwise networks slow down once their activations leave the cache: at 15 and 25
    #: humans one pass over 8 observations took 1.2x the time per observation of 1-2
    #: (`benchmarks/lockstep_speed.py`).
    batch_rows: int | None = 4096

    def __init__(self, checkpoint: str | None = None, predictor: str = "constant_velocity",
                 network: torch.nn.Module | None = None, precision: str = "float32") -> None:
        from socialzoo.networks.checkpoint import load_policy_network
        from socialzoo.networks.precision import check_precision_name
        from socialzoo.policies.lookahead import check_predictor

        check_predictor(predictor)
        self.precision = check_precision_name(precision)
        self.predictor_name = predictor
        self.checkpoint_data = None
        if network is None:
            network, self.checkpoint_data = load_policy_network(checkpoint, self.network_kind,
                                                                self.name)
        self.network = network.eval()
        self._core = None
        self.planner = None

    def bind(self, core) -> None:
        """Let the look-ahead read the env's simulator state (``predictor="model"``)."""
        self._core = core

    def reset(self, config: EnvConfig, seed: int | None = None) -> None:
        super().reset(config, seed)
        from socialzoo.policies.lookahead import HumanPredictor, LookaheadPlanner

        if config.n_humans + config.n_obstacle_rows < 1:
            raise ValueError(f"policy {self.name!r} scores robot-neighbour pairs: it needs "
                             "n_humans >= 1 or static obstacles the robot sees")
        if self.planner is None or self.planner.config != config:
            self.planner = LookaheadPlanner(self.network, config, self.precision)
            self.predictor = HumanPredictor(config, self.predictor_name)

    def _next_humans(self, humans: np.ndarray, core=None):
        """The humans' predicted next (positions, velocities): from ``core`` (or the bound
        core) with ``predictor="model"``, else at constant velocity from ``humans``."""
        if self.predictor_name == "model":
            core = core if core is not None else self._core
            if core is None:
                raise RuntimeError(f"policy {self.name!r} with predictor='model' needs the "
                                   "env's core: call policy.bind(env.core) or pass core=")
            return self.predictor.from_core(core)
        return self.predictor.from_observation(humans)

    def action_values(self, observation: RobotObservation) -> np.ndarray:
        """Look-ahead values [81] of the actions for one observation."""
        if self.planner is None:
            raise RuntimeError("call reset(config) before act()")
        robot, humans = (part.astype(np.float64)[None] for part in robot_parts(observation))
        return self.planner.evaluate(robot, humans, *self._next_humans(humans)).values[0]

    def act(self, observation: RobotObservation) -> np.ndarray:
        index = int(np.argmax(self.action_values(observation)))
        if self.config.action_type == "discrete":
            return np.int64(index)
        return self.planner.action_set[index].copy()

    def act_batch(self, robot: np.ndarray, humans: np.ndarray, core=None,
                  slots: np.ndarray | None = None) -> np.ndarray:
        """Greedy actions of B observations in one look-ahead pass (B x 81 candidates).

        With ``predictor="model"`` the humans' next states come from ``core`` (the batched
        env's simulator; observation i is its slot ``slots[i]``, default slot i), or from
        the bound core if none is given.
        """
        if self.planner is None:
            raise RuntimeError("call reset(config) before act_batch()")
        robot = np.asarray(robot, dtype=np.float64)
        humans = np.asarray(humans, dtype=np.float64)
        core = core if core is not None else self._core
        if self.predictor_name == "model" and core is not None:
            wanted = core.batch_size if slots is None else len(slots)
            if wanted != robot.shape[0]:
                chosen = "" if slots is None else f" ({wanted} chosen)"
                raise ValueError(f"core has {core.batch_size} slots{chosen}, got "
                                 f"{robot.shape[0]} observations")
        predicted = self._next_humans(humans, core)
        if slots is not None and self.predictor_name == "model":
            predicted = tuple(part[slots] for part in predicted)
        rows = len(self.planner.action_set) * max(1, humans.shape[1])
        group = robot.shape[0] if self.batch_rows is None else max(1, self.batch_rows // rows)
        index = np.zeros(robot.shape[0], dtype=np.int64)
        for i in range(0, robot.shape[0], group):
            chunk = slice(i, i + group)
            index[chunk] = self.planner.evaluate(robot[chunk], humans[chunk],
                                                 *(p[chunk] for p in predicted)).actions
        if self.config.action_type == "discrete":
            return index.astype(np.int64)
        return self.planner.action_set[index].copy()

    def value(self, observation: RobotObservation) -> float:
        """V(s) of the current joint state."""
        states = self._joint(observation)
        with torch.no_grad():
            return float(self.network(states)[0, 0])

    @staticmethod
    def _joint(observation: RobotObservation) -> torch.Tensor:
        robot, humans = (torch.as_tensor(part, dtype=torch.float32)[None]
                         for part in robot_parts(observation))
        return joint_state(robot, humans)


@register_policy("cadrl")
class CADRLPolicy(LearnedValuePolicy):
    """CADRL: value = min over the robot-human pairs (trained with one human)."""

    network_kind = "cadrl"


@register_policy("sarl")
class SARLPolicy(LearnedValuePolicy):
    """SARL: attention-pooled crowd value; :meth:`attention_weights` for figures."""

    network_kind = "sarl"

    def attention_weights(self, observation: RobotObservation,
                          include_obstacles: bool = False) -> np.ndarray:
        """The attention weights [N] of the humans in the current joint state; with
        ``include_obstacles`` those of all N + K neighbours (the obstacle rows last; the
        N + K weights sum to 1)."""
        weights = self.network.attention_weights(self._joint(observation))[0].numpy()
        if include_obstacles or not self.config.n_obstacle_rows:
            return weights
        return weights[:weights.shape[0] - self.config.n_obstacle_rows]


@register_policy("lstm_rl_value")
class LSTMRLValuePolicy(LearnedValuePolicy):
    """Value-based LSTM-RL (as the reference's software trained it): LSTM over the humans
    sorted by decreasing distance, scored by the same look-ahead as CADRL/SARL."""

    network_kind = "lstm_rl_value"
    batch_rows = None  # the LSTM's steps gain from every observation added to a pass
