"""The observation layout: feature names, the flat vectors the ParallelEnv hands out, and
their structured views.

Every agent's observation is one flat vector (world frame, SI units: m, m/s, rad, rad/s):

* **robot** ``[9 + 7(N + K)]``: its own ``ROBOT_FEATURES``, then ``AGENT_FEATURES`` of each
  human ``0 .. N-1`` as the robot sees them (with the configured noise), then one row per
  static obstacle ``0 .. K-1`` in the same layout (``EnvConfig.robot_sees_obstacles``,
  K = ``EnvConfig.n_obstacle_rows``, 0 without obstacles or with the option off): a disc
  gives its centre and radius; a polygon or segment the point of its boundary closest to
  the robot and radius 0; velocity, heading and omega are 0, and no noise is added (the
  map is known). The discs come first, then the polygons and segments, each group in
  the layout's order. A policy reads the N + K rows alike as its *neighbours*: static
  obstacles are seen the way the reference software showed them to its networks, as
  static humans;
* **human i** ``[16 + 7(N-1)]``: its ``HUMAN_SELF_FEATURES`` (10), the robot's
  ``HUMAN_ROBOT_FEATURES`` (6, all zeros when the robot is invisible), then
  ``AGENT_FEATURES`` of every other human in index order.

:func:`split_robot_observation` and :func:`split_human_observation` give the structured views
(``{"robot": [9], "humans": [N, 7], "obstacles": [K, 7], "neighbours": [N + K, 7]}`` and
``{"self": [10], "robot": [6], "others": [N-1, 7]}``) as views of the same memory, for
numpy arrays or torch tensors with any leading batch dimensions; the row count is read from
the vector's length (K is passed), so code written for one ``n_humans`` runs at any other.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any, TypeAlias

import numpy as np

#: One robot observation as policies take it: the flat vector [9 + 7(N + K)] or its
#: structured view (``{"robot": [9], "neighbours": [N + K, 7], ...}``, or without
#: ``"neighbours"``: ``"humans"`` [N, 7] and, optionally, ``"obstacles"`` [K, 7]).
RobotObservation: TypeAlias = "np.ndarray | Mapping[str, np.ndarray]"

#: Features of the robot's own state in its observation.
ROBOT_FEATURES = ("px", "py", "vx", "vy", "gx", "gy", "radius", "v_max", "heading")
#: Features of every observed agent (a human, as seen by the robot or by another human) and
#: of every static obstacle the robot sees.
AGENT_FEATURES = ("px", "py", "vx", "vy", "radius", "heading", "omega")
#: Features of a human's own state in its observation.
HUMAN_SELF_FEATURES = ("px", "py", "vx", "vy", "gx", "gy", "radius", "v_max", "heading", "omega")
#: Features of the robot in a human's observation (all 0 when the robot is invisible).
HUMAN_ROBOT_FEATURES = ("px", "py", "vx", "vy", "radius", "visible")

#: Where the quantities policies read sit in the robot's own features ...
ROBOT_POSITION = slice(ROBOT_FEATURES.index("px"), ROBOT_FEATURES.index("py") + 1)
ROBOT_VELOCITY = slice(ROBOT_FEATURES.index("vx"), ROBOT_FEATURES.index("vy") + 1)
ROBOT_GOAL = slice(ROBOT_FEATURES.index("gx"), ROBOT_FEATURES.index("gy") + 1)
ROBOT_RADIUS = ROBOT_FEATURES.index("radius")
ROBOT_V_MAX = ROBOT_FEATURES.index("v_max")
#: ... and in each observed human's.
HUMAN_POSITION = slice(AGENT_FEATURES.index("px"), AGENT_FEATURES.index("py") + 1)
HUMAN_VELOCITY = slice(AGENT_FEATURES.index("vx"), AGENT_FEATURES.index("vy") + 1)
HUMAN_RADIUS = AGENT_FEATURES.index("radius")

ROBOT_SIZE = len(ROBOT_FEATURES)
AGENT_SIZE = len(AGENT_FEATURES)
SELF_SIZE = len(HUMAN_SELF_FEATURES)
SEEN_ROBOT_SIZE = len(HUMAN_ROBOT_FEATURES)
#: Where the other humans start in a human's vector.
OTHERS_START = SELF_SIZE + SEEN_ROBOT_SIZE


def robot_observation_size(n_humans: int, n_obstacles: int = 0) -> int:
    """Length of the robot's flat observation among ``n_humans`` humans and
    ``n_obstacles`` obstacle rows."""
    return ROBOT_SIZE + AGENT_SIZE * (n_humans + n_obstacles)


def human_observation_size(n_humans: int) -> int:
    """Length of a human's flat observation in a crowd of ``n_humans``."""
    return OTHERS_START + AGENT_SIZE * max(n_humans - 1, 0)


def _count(length: int, start: int, who: str) -> int:
    count, rest = divmod(length - start, AGENT_SIZE)
    if length < start or rest:
        raise ValueError(f"a {who} observation has {start} + 7k entries, got {length}")
    return count


def split_robot_observation(observation: Any, n_obstacles: int = 0) -> dict[str, Any]:
    """Views of the robot's flat vector(s) [..., 9 + 7(N + K)]: ``{"robot": [..., 9],
    "humans": [..., N, 7], "obstacles": [..., K, 7], "neighbours": [..., N + K, 7]}``.

    ``n_obstacles`` is K, the env's ``n_obstacle_rows`` (0: every row is a human).
    """
    count = _count(observation.shape[-1], ROBOT_SIZE, "robot")
    if (
        isinstance(n_obstacles, bool)
        or not isinstance(n_obstacles, numbers.Integral)
        or not 0 <= n_obstacles <= count
    ):
        raise ValueError(
            f"n_obstacles must be an integer in [0, {count}] (the vector holds "
            f"{count} neighbour rows), got {n_obstacles!r}"
        )
    lead = tuple(observation.shape[:-1])
    neighbours = observation[..., ROBOT_SIZE:].reshape(*lead, count, AGENT_SIZE)
    n_humans = count - int(n_obstacles)
    return {
        "robot": observation[..., :ROBOT_SIZE],
        "humans": neighbours[..., :n_humans, :],
        "obstacles": neighbours[..., n_humans:, :],
        "neighbours": neighbours,
    }


def split_human_observation(observation: Any) -> dict[str, Any]:
    """``{"self": [..., 10], "robot": [..., 6], "others": [..., N-1, 7]}``: views of a
    human's flat vector(s)."""
    count = _count(observation.shape[-1], OTHERS_START, "human")
    lead = tuple(observation.shape[:-1])
    return {
        "self": observation[..., :SELF_SIZE],
        "robot": observation[..., SELF_SIZE:OTHERS_START],
        "others": observation[..., OTHERS_START:].reshape(*lead, count, AGENT_SIZE),
    }


def robot_parts(observation: RobotObservation) -> tuple[np.ndarray, np.ndarray]:
    """(robot [9], neighbours [N + K, 7]) of one robot observation: its flat vector or its
    structured view (a mapping with ``"robot"`` and ``"neighbours"``, or ``"humans"`` and
    optionally ``"obstacles"``, which follow the humans)."""
    if isinstance(observation, Mapping):
        robot = np.asarray(observation["robot"])
        if "neighbours" in observation:
            return robot, np.asarray(observation["neighbours"])
        humans = np.asarray(observation["humans"])
        if "obstacles" in observation:
            humans = np.concatenate([humans, np.asarray(observation["obstacles"])], axis=-2)
        return robot, humans
    parts = split_robot_observation(np.asarray(observation))
    return parts["robot"], parts["neighbours"]


def human_self(observation: Any) -> np.ndarray:
    """A human's own features [..., 10]: from its flat vector, its structured view, or the
    self-features themselves."""
    if isinstance(observation, Mapping):
        return np.asarray(observation["self"])
    return np.asarray(observation)[..., :SELF_SIZE]
