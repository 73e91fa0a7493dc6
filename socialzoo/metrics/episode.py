"""Episode metrics of the reference study, computed from plain arrays.

An :class:`EpisodeRecord` holds what an environment records for one test episode;
:func:`episode_metrics` turns it into the study's per-episode numbers and
:func:`socialzoo.metrics.statistics.aggregate` averages a list of them the way the study
does (see the reference
paper's section "Evaluation metrics", CITATION.cff). Nothing here depends on the simulator
or the environment.

Sampling convention
-------------------
The robot decides every ``dt`` (0.25 s). Sample ``i`` (``i = 0 .. T``) is the state at
time ``t_i = i * dt``; sample 0 is the start, sample ``T`` the state in which the episode
ended. Step ``i`` (``i = 0 .. T-1``) moves the system from sample ``i`` to sample ``i+1``
and earns ``rewards[i]``.

* ``robot_position[i]``: robot centre at ``t_i``.
* ``robot_velocity[i]``: robot velocity *in the state* at ``t_i``, CrowdNav style. The
  velocity executed (held) during step ``i`` is therefore ``robot_velocity[i + 1]``;
  ``robot_velocity[0]`` is the initial velocity (0 when the robot starts at rest). For a
  holonomic robot ``robot_velocity[i] == (robot_position[i] - robot_position[i-1]) / dt``
  for ``i >= 1``.
* ``human_position[i]``: the humans' centres at ``t_i``.
* ``min_step_distance[i]``: the smallest robot-human *surface* distance
  ``|p_h - p_r| - r_h - r_r`` over the simulated substeps of step ``i`` (negative =
  overlap, i.e. a collision under the test semantics).

Definitions (per episode)
-------------------------
Let ``S`` be 1 for a successful episode, ``T = len(rewards)`` the number of steps and
``d_i = min_h (|p_h,i - p_r,i| - r_h - r_r)`` the surface distance to the closest human at
sample ``i``.

* ``success``, ``collision``, ``timeout``: 0/1 from ``outcome`` (the environment decides
  the outcome; under the test semantics a collision is any substep with
  ``min_step_distance < 0`` or a robot path touching a static obstacle, a success is the
  robot within ``r_r`` of its goal).
* ``collision_human``, ``collision_obstacle``: 0/1, a collision with a human / with a
  static obstacle (``collided_with``; a step touching both counts for both), so
  ``collision`` is their union. A collision record that names nothing was hit is a
  collision with a human (the only kind of older records).
* ``time_to_goal``: ``T * dt`` (s).
* ``path_length``: ``sum_{i=1..T} |p_i - p_{i-1}|`` (m).
* ``average_speed``: mean of ``|v_i|`` over the executed velocities ``v_1 .. v_T``.
* ``average_acceleration``: mean of ``|a_i|``, ``a_i = (v_{i+1} - v_i) / dt`` over
  consecutive executed velocities (``T - 1`` values).
* ``average_jerk``: mean of ``|j_i|``, ``j_i = (a_{i+1} - a_i) / dt`` (``T - 2`` values).
  With ``include_initial_velocity=True`` the initial velocity ``v_0`` is prepended, so the
  start from rest counts as an acceleration. The default leaves it out, as the study
  author's code does (it differentiates the positions reached after each step), so a run
  at constant speed has zero acceleration and jerk. Too few samples give NaN.
* ``min_distance``: ``max(0, min(min_i d_i for i = 1..T, min(min_step_distance)))`` (m),
  i.e. the closest surface distance seen on the substeps or the samples, clipped at 0;
  exactly 0 for a ``"collision"`` outcome.
* ``mean_distance``: ``mean_{i=1..T} max(0, d_i)`` (m): the mean, over the samples
  reached after each step, of the surface distance to the closest human.
* ``space_compliance``: fraction of the samples ``i = 1..T`` with ``d_i >=
  compliance_distance`` (0.5 m), i.e. every human at least 0.5 m (surface) away. The
  paper writes "over 50 centimeters"; ``>=`` and ``>`` differ only on a measure-zero set.
* ``spl``: ``S * l / max(l, path)`` with ``l = |robot_goal - robot_start|``, the path
  length above (for ``l == path == 0`` it is ``S``).
* ``discounted_return``: ``sum_{i=0}^{T-1} gamma_bar**i * rewards[i]`` with
  ``gamma_bar = gamma ** (dt * v_max)``, i.e. ``0.9 ** (0.25 * i)`` for the study's
  ``gamma = 0.9``, ``dt = 0.25`` s, ``v_max = 1`` m/s (the spec's
  ``sum 0.9^{0.25 i} r_i``; CrowdNav's ``pow(gamma, t * time_step * v_pref)``). The first
  reward is undiscounted; the exponent is ``i * dt * v_max``, not ``i``.

The sample-based quantities skip sample 0 (the scenario's start, not something the
policy did). Samples and substeps are the test semantics of the spec.

Which metrics are defined for which episodes
--------------------------------------------
``success``, ``collision``, ``timeout``, ``spl`` and ``discounted_return`` are defined for
every episode and :func:`aggregate` averages them over all trials. The other metrics are
averaged over successful episodes only (the study's rule); :func:`episode_metrics` sets
them to NaN for failed episodes, except ``min_distance``, which it always reports (0 on a
collision, the closest approach for a timeout) so that per-episode tables keep it;
:func:`aggregate` still averages it over successful episodes only.

Episodes without humans (``N == 0``): ``min_distance`` and ``mean_distance`` are NaN (no
human to measure; they drop out of the averages and their ``count`` says so),
``space_compliance`` is 1 (every sample is trivially compliant) and ``min_step_distance``
is not read (an environment may fill it with ``inf``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

OUTCOMES = ("success", "collision", "timeout")
#: What a collision can hit (:attr:`EpisodeRecord.collided_with`).
COLLISION_KINDS = ("human", "obstacle")

#: Metrics averaged over all trials.
ALL_TRIAL_METRICS = ("success", "collision", "timeout", "collision_human", "collision_obstacle",
                     "spl", "discounted_return")

#: Metrics averaged over successful episodes only.
SUCCESS_ONLY_METRICS = (
    "time_to_goal",
    "path_length",
    "average_speed",
    "average_acceleration",
    "average_jerk",
    "min_distance",
    "mean_distance",
    "space_compliance",
)

#: Keys of :func:`episode_metrics`, in order.
METRIC_NAMES = (
    "success",
    "collision",
    "timeout",
    "collision_human",
    "collision_obstacle",
    "time_to_goal",
    "path_length",
    "average_speed",
    "average_acceleration",
    "average_jerk",
    "min_distance",
    "mean_distance",
    "space_compliance",
    "spl",
    "discounted_return",
)

def _array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a float array, got {value!r}") from exc
    ok = arr.ndim == len(shape) and all(
        want is None or got == want for got, want in zip(arr.shape, shape, strict=True)
    )
    if not ok:
        want = "[" + ", ".join("*" if s is None else str(s) for s in shape) + "]"
        raise ValueError(f"{name} must have shape {want}, got {list(arr.shape)}")
    return arr


@dataclass
class EpisodeRecord:
    """One recorded episode, SI units, float64 (see the module docstring for indexing).

    Attributes:
        dt: robot decision period (s), 0.25 in the study.
        robot_position: [T+1, 2] robot centre at every decision time, index 0 = start.
        robot_velocity: [T+1, 2] robot velocity in the state at every decision time; the
            velocity executed during step ``i`` is ``robot_velocity[i + 1]``.
        human_position: [T+1, N, 2] human centres at every decision time.
        human_radius: [N] human radii (m).
        robot_radius: robot radius (m).
        robot_start: [2] start position (m).
        robot_goal: [2] goal position (m).
        rewards: [T] reward of each step.
        min_step_distance: [T] smallest robot-human surface distance over the substeps of
            each step (negative = overlap); not read when N == 0.
        outcome: "success", "collision" or "timeout".
        human_goal: [N, 2] each human's first goal (m), or None when not recorded; read by
            :mod:`socialzoo.metrics.crowd`.
        collided_with: what a ``"collision"`` hit, a subset of :data:`COLLISION_KINDS`
            (empty for other outcomes; empty on a collision means a human).

    Raises:
        ValueError: inconsistent shapes (naming the field), non-finite values, dt <= 0,
            a negative radius, T == 0 or an unknown outcome.
    """

    dt: float
    robot_position: np.ndarray
    robot_velocity: np.ndarray
    human_position: np.ndarray
    human_radius: np.ndarray
    robot_radius: float
    robot_start: np.ndarray
    robot_goal: np.ndarray
    rewards: np.ndarray
    min_step_distance: np.ndarray
    outcome: str
    human_goal: np.ndarray | None = None
    collided_with: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        self.validate()

    @property
    def n_steps(self) -> int:
        """Number of robot steps T."""
        return int(self.rewards.shape[0])

    @property
    def n_humans(self) -> int:
        """Number of humans N."""
        return int(self.human_radius.shape[0])

    def validate(self) -> None:
        """Convert every field to float64 and check shapes and values (ValueError)."""
        dt = float(self.dt)
        if not math.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be a finite number > 0 (s), got {self.dt!r}")
        self.dt = dt
        robot_radius = float(self.robot_radius)
        if not math.isfinite(robot_radius) or robot_radius < 0:
            raise ValueError(f"robot_radius must be finite and >= 0, got {self.robot_radius!r}")
        self.robot_radius = robot_radius
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome!r}")
        if isinstance(self.collided_with, str):
            raise ValueError(f"collided_with must be a tuple of {COLLISION_KINDS}, got the "
                             f"string {self.collided_with!r}")
        self.collided_with = tuple(self.collided_with)
        unknown = [kind for kind in self.collided_with if kind not in COLLISION_KINDS]
        if unknown:
            raise ValueError(f"collided_with holds {unknown}; kinds are {COLLISION_KINDS}")
        if self.collided_with and self.outcome != "collision":
            raise ValueError(f"collided_with={self.collided_with} needs outcome 'collision', "
                             f"got {self.outcome!r}")

        self.rewards = _array("rewards", self.rewards, (None,))
        t = self.rewards.shape[0]
        if t == 0:
            raise ValueError("rewards must hold at least one step (T >= 1), got shape [0]")
        self.human_radius = _array("human_radius", self.human_radius, (None,))
        n = self.human_radius.shape[0]
        self.robot_position = _array("robot_position", self.robot_position, (t + 1, 2))
        self.robot_velocity = _array("robot_velocity", self.robot_velocity, (t + 1, 2))
        self.human_position = _array("human_position", self.human_position, (t + 1, n, 2))
        self.robot_start = _array("robot_start", self.robot_start, (2,))
        self.robot_goal = _array("robot_goal", self.robot_goal, (2,))
        self.min_step_distance = _array("min_step_distance", self.min_step_distance, (t,))
        if self.human_goal is not None:
            self.human_goal = _array("human_goal", self.human_goal, (n, 2))

        finite = ("rewards", "human_radius", "robot_position", "robot_velocity",
                  "human_position", "robot_start", "robot_goal")
        for name in finite:
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be finite (no NaN/inf)")
        if np.any(self.human_radius < 0):
            raise ValueError("human_radius must be >= 0")
        if n > 0 and np.any(np.isnan(self.min_step_distance)):
            raise ValueError("min_step_distance must not contain NaN")

    def sample_distances(self) -> np.ndarray:
        """[T+1, N] robot-human surface distances at every sample (m)."""
        centre = np.linalg.norm(self.human_position - self.robot_position[:, None, :], axis=2)
        return centre - self.human_radius[None, :] - self.robot_radius


def _mean_norm(vectors: np.ndarray) -> float:
    if vectors.shape[0] == 0:
        return math.nan
    return float(np.mean(np.linalg.norm(vectors, axis=1)))


def episode_metrics(
    record: EpisodeRecord,
    gamma: float = 0.9,
    v_max: float = 1.0,
    compliance_distance: float = 0.5,
    include_initial_velocity: bool = False,
) -> dict[str, float]:
    """The study's metrics of one episode (definitions in the module docstring).

    Args:
        record: the episode.
        gamma: discount factor of the return; the per-step factor is
            ``gamma ** (record.dt * v_max)``.
        v_max: robot maximum speed (m/s) in that exponent.
        compliance_distance: personal-space radius of the space compliance (m, surface).
        include_initial_velocity: count ``robot_velocity[0]`` in speed, acceleration and
            jerk (so a start from rest is an acceleration).

    Returns:
        ``{name: float}`` for every name of :data:`METRIC_NAMES`; NaN where the metric does
        not apply (failed episode, too few samples, no humans).
    """
    record.validate()
    if not 0 < gamma <= 1:
        raise ValueError(f"gamma must be in (0, 1], got {gamma!r}")
    if not math.isfinite(v_max) or v_max <= 0:
        raise ValueError(f"v_max must be finite and > 0, got {v_max!r}")
    nan = math.nan
    dt = record.dt
    t_steps = record.n_steps
    success = record.outcome == "success"
    collision = record.outcome == "collision"
    hit_obstacle = collision and "obstacle" in record.collided_with
    hit_human = collision and ("human" in record.collided_with or not record.collided_with)

    steps = np.diff(record.robot_position, axis=0)
    path = float(np.sum(np.linalg.norm(steps, axis=1)))
    shortest = float(np.linalg.norm(record.robot_goal - record.robot_start))
    if not success:
        spl = 0.0
    elif max(shortest, path) == 0.0:
        spl = 1.0
    else:
        spl = shortest / max(shortest, path)

    exponents = np.arange(t_steps, dtype=np.float64) * (dt * v_max)
    discounted = float(np.sum(np.power(float(gamma), exponents) * record.rewards))

    velocity = record.robot_velocity if include_initial_velocity else record.robot_velocity[1:]
    acceleration = np.diff(velocity, axis=0) / dt
    jerk = np.diff(acceleration, axis=0) / dt

    if record.n_humans == 0:
        min_distance = mean_distance = nan
        compliance = 1.0
    else:
        closest = record.sample_distances()[1:].min(axis=1)  # samples 1 .. T
        min_distance = max(0.0, float(min(closest.min(), record.min_step_distance.min())))
        if collision:
            min_distance = 0.0
        mean_distance = float(np.mean(np.maximum(closest, 0.0)))
        compliance = float(np.mean(closest >= compliance_distance))

    out = {
        "success": float(success),
        "collision": float(collision),
        "timeout": float(record.outcome == "timeout"),
        "collision_human": float(hit_human),
        "collision_obstacle": float(hit_obstacle),
        "time_to_goal": t_steps * dt,
        "path_length": path,
        "average_speed": _mean_norm(velocity),
        "average_acceleration": _mean_norm(acceleration),
        "average_jerk": _mean_norm(jerk),
        "min_distance": min_distance,
        "mean_distance": mean_distance,
        "space_compliance": compliance,
        "spl": float(spl),
        "discounted_return": discounted,
    }
    if not success:
        for name in SUCCESS_ONLY_METRICS:
            if name != "min_distance":
                out[name] = nan
    return out
