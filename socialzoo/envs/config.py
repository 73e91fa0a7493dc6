"""Environment options: one dataclass, validated early, with the study's defaults.

The field names are the keyword arguments of :func:`socialzoo.parallel_env` and the keys
of the Hydra ``env`` config, so a config file and a Python call read the same.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

REWARD_MODES = ("substeps", "lookahead")
KINEMATICS = ("holonomic", "unicycle")
ACTION_TYPES = ("continuous", "discrete")
OBS_DTYPES = ("float32", "float64")
RENDER_MODES = (None, "rgb_array", "human")


@dataclass(frozen=True)
class EnvConfig:
    """Every option of the social-navigation environment (SI units: m, s, rad).

    Scenario and crowd:
        scenario: registered scenario name ("cc", "pt", "hs", "pet", "rc", "cn", "ccso").
        scenario_params: overrides of the scenario generator's parameters.
        human_model: registered motion model ("orca", "sfm", "hsfm", "hsfm_original").
        human_model_params: model parameter overrides by their spec names.
        n_humans: crowd size (0 allowed: the robot alone).
        randomize_attributes: humans get v0 ~ U(0.5, 1.5) m/s and r ~ U(0.3, 0.5) m.
        robot_visible: whether the humans see (and avoid) the robot. The study's tests use
            True (the default here); its training used False.
        external_humans: names of humans ("human_3") whose action must be given in every
            ``step``; any other human without an action is driven by its scripted policy.
    Timing:
        robot_step: robot decision period (s), 0.25.  human_dt: human substep (s), 0.01.
        time_limit: episode length (s), 50.
    Robot:
        robot_radius (m), robot_v_max (m/s); robot_kinematics "holonomic" (action =
        velocity, norm clipped to v_max) or "unicycle" (action = (v, omega), |v| <= v_max,
        |omega| <= robot_omega_max rad/s); action_type "continuous" or "discrete" (the
        reference's 81 holonomic actions).
    Reward (see :mod:`socialzoo.envs.reward`):
        reward_mode: "substeps" (checked on the simulated substeps, the default) or
            "lookahead" (the reference training env's closest-approach reward before moving).
        success_reward 1, collision_penalty -0.25, discomfort_dist 0.2 m,
        discomfort_factor 0.5, gamma 0.9 (discount per second of travel at v_max).
    Observation:
        noise: Gaussian noise on the humans' positions/velocities relative to the robot, as a
            fraction of their magnitude (study: up to 0.3).
        obs_dtype: "float32" (default) or "float64".
    """

    scenario: str = "cc"
    scenario_params: Mapping[str, Any] = field(default_factory=dict)
    human_model: str = "hsfm"
    human_model_params: Mapping[str, Any] = field(default_factory=dict)
    n_humans: int = 5
    randomize_attributes: bool = False
    robot_visible: bool = True
    external_humans: tuple[str, ...] = ()
    robot_step: float = 0.25
    human_dt: float = 0.01
    time_limit: float = 50.0
    robot_radius: float = 0.3
    robot_v_max: float = 1.0
    robot_kinematics: str = "holonomic"
    robot_omega_max: float = math.pi
    action_type: str = "continuous"
    reward_mode: str = "substeps"
    success_reward: float = 1.0
    collision_penalty: float = -0.25
    discomfort_dist: float = 0.2
    discomfort_factor: float = 0.5
    gamma: float = 0.9
    noise: float = 0.0
    obs_dtype: str = "float32"
    render_mode: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "scenario_params", dict(self.scenario_params or {}))
        object.__setattr__(self, "human_model_params", dict(self.human_model_params or {}))
        external = self.external_humans or ()
        if isinstance(external, str):  # one name, e.g. a Hydra override env.external_humans=human_1
            external = (external,)
        object.__setattr__(self, "external_humans", tuple(external))
        n = self.n_humans
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 0:
            raise ValueError(f"n_humans must be an integer >= 0, got {n!r}")
        for name in ("robot_step", "human_dt", "time_limit", "robot_radius", "robot_v_max",
                     "robot_omega_max"):
            _positive(name, getattr(self, name))
        for name in ("discomfort_dist", "discomfort_factor", "noise"):
            value = getattr(self, name)
            if not _is_number(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        for name in ("success_reward", "collision_penalty"):
            if not _is_number(getattr(self, name)):
                raise ValueError(f"{name} must be a finite number, got {getattr(self, name)!r}")
        if not _is_number(self.gamma) or not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma!r}")
        _choice("reward_mode", self.reward_mode, REWARD_MODES)
        _choice("robot_kinematics", self.robot_kinematics, KINEMATICS)
        _choice("action_type", self.action_type, ACTION_TYPES)
        _choice("obs_dtype", self.obs_dtype, OBS_DTYPES)
        _choice("render_mode", self.render_mode, RENDER_MODES)
        if self.action_type == "discrete" and self.robot_kinematics != "holonomic":
            raise ValueError("action_type='discrete' is the reference's holonomic action set; "
                             "use robot_kinematics='holonomic'")
        names = set(self.human_names)
        unknown = [h for h in self.external_humans if h not in names]
        if unknown:
            raise ValueError(f"external_humans {unknown} are not agents of this env "
                             f"(humans are human_0 .. human_{self.n_humans - 1})")
        count = round(self.robot_step / self.human_dt)
        if count < 1 or abs(count * self.human_dt - self.robot_step) > 1e-9 * self.robot_step:
            raise ValueError(f"robot_step={self.robot_step} s must be a whole multiple of "
                             f"human_dt={self.human_dt} s")

    @property
    def human_names(self) -> tuple[str, ...]:
        return tuple(f"human_{i}" for i in range(self.n_humans))

    @property
    def substeps(self) -> int:
        """Human substeps per robot step."""
        return int(round(self.robot_step / self.human_dt))

    @property
    def max_steps(self) -> int:
        """Robot steps until the time limit."""
        return int(math.ceil(self.time_limit / self.robot_step - 1e-9))

    @property
    def discount(self) -> float:
        """Per-step discount gamma^(robot_step * v_max) of the study."""
        return float(self.gamma ** (self.robot_step * self.robot_v_max))

    def replace(self, **changes: Any) -> EnvConfig:
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Build from keyword arguments, naming any unknown option."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown env option(s) {unknown}; valid options: {sorted(known)}")
        return cls(**kwargs)


def _is_number(value: object) -> bool:
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(value))


def _positive(name: str, value: object) -> None:
    if not _is_number(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def _choice(name: str, value: object, options: tuple) -> None:
    if value not in options:
        raise ValueError(f"{name} must be one of {options}, got {value!r}")
