"""Environment options: one dataclass, validated early, with the study's defaults.

The field names are the keyword arguments of :func:`socialzoo.parallel_env` and the keys
of the Hydra ``env`` config, so a config file and a Python call read the same.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeGuard

from socialzoo.scenarios import make_scenario
from socialzoo.sim import MODELS
from socialzoo.sim.mixed import per_model_params

REWARD_MODES = ("substeps", "lookahead")
KINEMATICS = ("holonomic", "unicycle")
ACTION_TYPES = ("continuous", "discrete")
OBS_DTYPES = ("float32", "float64")
OBSERVATION_FRAMES = ("world", "robot", "goal")
RENDER_MODES = (None, "rgb_array", "human")
DEFAULT_HUMAN_MODEL = "hsfm"
HUMAN_POLICIES = ("scripted", "learned")
#: Weights of a human's reward (see :mod:`socialzoo.envs.human_reward`). The defaults are
#: the env's long-standing reward of an externally driven human (its progress, -0.25 per
#: overlap); ``HUMAN_REWARD_LEARNED`` is the full reward the learned-humans experiment uses.
HUMAN_REWARD_DEFAULTS: dict[str, float] = {
    "progress": 1.0,  # per m of progress toward the current goal
    "arrival": 0.0,  # once, on first reaching the first goal
    "collision": -0.25,  # per step ending in an overlap with a human or the seen robot
    "discomfort": 0.0,  # times (discomfort_dist - d) * robot_step when 0 <= d < d_s
    "discomfort_dist": 0.2,  # m, personal space (surface distance)
    "effort": 0.0,  # times |v(t + robot_step) - v(t)| (m/s), the step's velocity change
}


class UnknownOptionError(TypeError, ValueError):
    """An unknown keyword option: a ``TypeError`` (as Python raises for an unexpected
    keyword, which is what wrappers such as torchrl's ``GymEnv`` probe for) and a
    ``ValueError`` (as every other bad option)."""


HUMAN_REWARD_LEARNED: dict[str, float] = {
    "progress": 1.0,
    "arrival": 1.0,
    "collision": -0.25,
    "discomfort": -0.5,
    "discomfort_dist": 0.2,
    "effort": -0.01,
}


@dataclass(frozen=True)
class EnvConfig:
    """Every option of the social-navigation environment (SI units: m, s, rad).

    Scenario and crowd:
        scenario: registered scenario name ("cc", "pt", "hs", "pet", "rc", "cn", "ccso").
        scenario_params: overrides of the scenario generator's parameters.
        human_model: the humans' registered motion model ("orca", "sfm", "hsfm",
            "hsfm_original"), or one per human: a sequence of n_humans names (human i
            follows entry i) or a mapping {"human_i" (or i): name, "default": name} whose
            unlisted humans follow "default" ("hsfm" unless given). Stored resolved: the
            one name when every human follows it, else the tuple of n_humans names (see
            :attr:`human_models`). Every human is advanced by its own model with the whole
            crowd as its neighbours (:class:`socialzoo.sim.MixedModel`). With Hydra, where
            ``human_model`` is a config group, give a per-human choice as an env option:
            ``+env.human_model=[orca,sfm,hsfm]``.
        human_model_params: model parameter overrides by their spec names, given to every
            model of the crowd; or per model, {"orca": {"pref_speed": "v_max"}, "sfm": {...}}.
        n_humans: crowd size (0 allowed: the robot alone).
        randomize_attributes: humans get v0 ~ U(0.5, 1.5) m/s and r ~ U(0.3, 0.5) m.
        robot_visible: whether the humans see (and avoid) the robot. The study's tests use
            True (the default here); its training used False.
        external_humans: names of humans ("human_3") whose action must be given in every
            ``step``; any other human without an action is driven by its scripted policy.
        robot: False gives the humans-only mode: no robot agent (``possible_agents`` are the
            humans), the robot neither moves nor is seen (``robot_visible`` becomes False),
            every human gets its reward (scripted or not), and the episode *terminates*
            when every (non-static) human has reached its first goal (within its radius,
            checked after each step; CC humans would otherwise go back and forth), or is
            truncated at ``time_limit``. Collisions do not end it.
        human_policy: "scripted" (default) or "learned": the humans named in
            ``learned_humans`` (all humans when empty) are driven by the learned crowd of
            ``human_checkpoint`` (a ``train.py +experiment=learned_humans`` checkpoint)
            whenever no action is passed for them; the others stay exactly scripted.
        human_checkpoint: path of that checkpoint (required with "learned").
        learned_humans: the humans ("human_i") the learned policy drives; () = all.
        human_reward: weights of the humans' reward, any subset of
            :data:`HUMAN_REWARD_DEFAULTS` (stored complete); see
            :mod:`socialzoo.envs.human_reward`.
    Timing:
        robot_step: robot decision period (s), 0.25.  human_dt: human substep (s), 0.01.
        time_limit: episode length (s), 50.
        max_cycles: the time limit in robot steps (PettingZoo's name): when given,
            ``time_limit = max_cycles * robot_step``; None (default) keeps ``time_limit``.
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
        progress_reward: shaping for off-the-shelf learners, added to the robot's reward
            in the ParallelEnv and Gymnasium views: this many reward units per m of
            progress toward the goal in the step (0, the default: the study's reward).
            The study's metrics and ``discounted_return`` always use the study's reward.
    Observation:
        noise: Gaussian noise on the humans' positions/velocities relative to the robot, as a
            fraction of their magnitude (study: up to 0.3).
        robot_sees_obstacles: True (default): each of the scenario's K static obstacles is
            one more neighbour row of the robot's observation, after the humans, in the
            humans' 7-feature layout (a disc: centre and radius; a polygon or segment: its
            boundary point closest to the robot, radius 0; velocity, heading and omega 0;
            never noisy), so the robot's vector is ``[9 + 7(N + K)]``
            (:mod:`socialzoo.envs.observations`). False: the robot sees only the humans.
        obs_dtype: "float32" (default) or "float64".
        observation_frame: the frame of the robot's observation: "world" (default, the
            study's), "robot" (origin at the robot, x along its heading) or "goal" (origin
            at the robot, x toward its goal); the same columns, rigidly transformed (see
            :mod:`socialzoo.envs.frames`).
    """

    scenario: str = "cc"
    scenario_params: Mapping[str, Any] = field(default_factory=dict)
    human_model: str | tuple[str, ...] = DEFAULT_HUMAN_MODEL
    human_model_params: Mapping[str, Any] = field(default_factory=dict)
    n_humans: int = 5
    randomize_attributes: bool = False
    robot_visible: bool = True
    external_humans: tuple[str, ...] = ()
    robot: bool = True
    human_policy: str = "scripted"
    human_checkpoint: str | None = None
    learned_humans: tuple[str, ...] = ()
    human_reward: Mapping[str, float] = field(default_factory=dict)
    robot_step: float = 0.25
    human_dt: float = 0.01
    time_limit: float = 50.0
    max_cycles: int | None = None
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
    progress_reward: float = 0.0
    noise: float = 0.0
    robot_sees_obstacles: bool = True
    obs_dtype: str = "float32"
    observation_frame: str = "world"
    render_mode: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "scenario_params", dict(self.scenario_params or {}))
        object.__setattr__(self, "human_model_params", dict(self.human_model_params or {}))
        external = self.external_humans or ()
        if isinstance(external, str):  # one name, e.g. a Hydra override env.external_humans=human_1
            external = (external,)
        object.__setattr__(self, "external_humans", tuple(external))
        learned = self.learned_humans or ()
        if isinstance(learned, str):
            learned = (learned,)
        object.__setattr__(self, "learned_humans", tuple(learned))
        object.__setattr__(self, "human_reward", _human_reward(self.human_reward))
        for option in dataclasses.fields(self):  # every boolean option: true / false only
            if option.type in ("bool", bool):
                object.__setattr__(
                    self, option.name, strict_bool(option.name, getattr(self, option.name))
                )
        if not self.robot:
            object.__setattr__(self, "robot_visible", False)
        n = self.n_humans
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 0:
            raise ValueError(f"n_humans must be an integer >= 0, got {n!r}")
        models = _crowd_models(self.human_model, n)
        params = per_model_params(_distinct(models), self.human_model_params)
        object.__setattr__(self, "human_model", models)
        if isinstance(models, str):  # a uniform crowd keeps flat overrides
            object.__setattr__(self, "human_model_params", params[models])
        if self.max_cycles is not None:
            cycles = self.max_cycles
            if isinstance(cycles, bool) or not isinstance(cycles, numbers.Integral) or cycles < 1:
                raise ValueError(
                    f"max_cycles must be an integer >= 1 (robot steps), got {cycles!r}"
                )
            _positive("robot_step", self.robot_step)
            limit = int(cycles) * float(self.robot_step)
            if self.time_limit not in (50.0, limit):
                raise ValueError(
                    f"max_cycles={cycles} (time_limit {limit} s) contradicts "
                    f"time_limit={self.time_limit!r}; give one of them"
                )
            object.__setattr__(self, "time_limit", limit)
        for name in (
            "robot_step",
            "human_dt",
            "time_limit",
            "robot_radius",
            "robot_v_max",
            "robot_omega_max",
        ):
            _positive(name, getattr(self, name))
        for name in ("discomfort_dist", "discomfort_factor", "noise"):
            value = getattr(self, name)
            if not _is_number(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        for name in ("success_reward", "collision_penalty", "progress_reward"):
            if not _is_number(getattr(self, name)):
                raise ValueError(f"{name} must be a finite number, got {getattr(self, name)!r}")
        if not _is_number(self.gamma) or not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma!r}")
        _choice("reward_mode", self.reward_mode, REWARD_MODES)
        _choice("robot_kinematics", self.robot_kinematics, KINEMATICS)
        _choice("action_type", self.action_type, ACTION_TYPES)
        _choice("obs_dtype", self.obs_dtype, OBS_DTYPES)
        _choice("observation_frame", self.observation_frame, OBSERVATION_FRAMES)
        _choice("render_mode", self.render_mode, RENDER_MODES)
        if self.action_type == "discrete" and self.robot_kinematics != "holonomic":
            raise ValueError(
                "action_type='discrete' is the reference's holonomic action set; "
                "use robot_kinematics='holonomic'"
            )
        names = set(self.human_names)
        for option in ("external_humans", "learned_humans"):
            unknown = [h for h in getattr(self, option) if h not in names]
            if unknown:
                raise ValueError(
                    f"{option} {unknown} are not agents of this env "
                    f"(humans are human_0 .. human_{self.n_humans - 1})"
                )
        if not self.robot and n == 0:
            raise ValueError("robot=False needs n_humans >= 1 (the env would have no agent)")
        _choice("human_policy", self.human_policy, HUMAN_POLICIES)
        if self.human_policy == "learned":
            if not self.human_checkpoint:
                raise ValueError(
                    "human_policy='learned' needs human_checkpoint=PATH (a "
                    "train.py +experiment=learned_humans checkpoint)"
                )
        elif self.learned_humans or self.human_checkpoint:
            raise ValueError(
                "learned_humans / human_checkpoint are set but human_policy is "
                f"{self.human_policy!r}; use human_policy='learned'"
            )
        count = round(self.robot_step / self.human_dt)
        if count < 1 or abs(count * self.human_dt - self.robot_step) > 1e-9 * self.robot_step:
            raise ValueError(
                f"robot_step={self.robot_step} s must be a whole multiple of "
                f"human_dt={self.human_dt} s"
            )

    @property
    def learned_mask(self) -> tuple[bool, ...]:
        """Per human, whether the learned crowd drives it (all False when scripted)."""
        if self.human_policy != "learned":
            return (False,) * self.n_humans
        if not self.learned_humans:
            return (True,) * self.n_humans
        return tuple(h in self.learned_humans for h in self.human_names)

    @property
    def n_obstacle_rows(self) -> int:
        """K, the obstacle rows of the robot's observation: the scenario's static obstacle
        count when ``robot_sees_obstacles`` (and there is a robot), else 0."""
        if not (self.robot and self.robot_sees_obstacles):
            return 0
        return make_scenario(self.scenario, **self.scenario_params).obstacle_count()

    @property
    def human_names(self) -> tuple[str, ...]:
        return tuple(f"human_{i}" for i in range(self.n_humans))

    @property
    def human_models(self) -> tuple[str, ...]:
        """The motion model name of each human (n_humans entries)."""
        if isinstance(self.human_model, str):
            return (self.human_model,) * self.n_humans
        return self.human_model

    @property
    def human_model_name(self) -> str:
        """The crowd's model as one string: its name, or the per-human names joined by "+"."""
        return self.human_model if isinstance(self.human_model, str) else "+".join(self.human_model)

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
            # the suffix is Python's own wording, which wrappers match (torchrl's GymEnv
            # drops a probed ``frameskip`` on "unexpected keyword argument 'frameskip'")
            python = ", ".join(f"unexpected keyword argument {k!r}" for k in unknown)
            raise UnknownOptionError(
                f"unknown env option(s) {unknown}; valid options: {sorted(known)} ({python})"
            )
        return cls(**kwargs)


def options_from_hydra(cfg: Any, **fields: Any) -> dict[str, Any]:
    """The EnvConfig options of a resolved ``train.py`` / ``evaluate.py`` config: its
    ``scenario`` and ``human_model`` groups, ``n_humans``, then ``fields`` (e.g. evaluate's
    ``noise``), then its ``env`` section and the top-level env keys (``human_policy=...``,
    :data:`socialzoo.utils.run_dirs.TOP_LEVEL_ENV_KEYS`), which win. ValueError when a key is
    given both ways with different values."""
    from omegaconf import OmegaConf

    from socialzoo.utils.run_dirs import top_level_env_options

    section = OmegaConf.to_container(cfg.env, resolve=True) or {}
    if not isinstance(section, dict):
        raise ValueError(f"env must be a mapping of EnvConfig options, got {section!r}")
    return {
        "scenario": cfg.scenario.name,
        "scenario_params": OmegaConf.to_container(cfg.scenario.params, resolve=True),
        "human_model": cfg.human_model.name,
        "human_model_params": OmegaConf.to_container(cfg.human_model.params, resolve=True),
        "n_humans": cfg.n_humans,
        **fields,
        **{str(key): value for key, value in section.items()},
        **top_level_env_options(cfg),
    }


def strict_bool(name: str, value: object) -> bool:
    """``value`` as a bool: True / False, or the strings "true" / "false" (any case);
    ValueError naming ``name`` for anything else ("no", "off", 0, 1, ...)."""
    if isinstance(value, bool):
        return value
    if type(value).__name__ == "bool" and type(value).__module__ == "numpy":
        return bool(value)  # a numpy bool
    if isinstance(value, str) and value.lower() in ("true", "false"):
        return value.lower() == "true"
    raise ValueError(f"{name} must be true or false, got {value!r}")


def _crowd_models(spec: object, n: int) -> str | tuple[str, ...]:
    """The resolved ``human_model``: one name, or the n per-human names when they differ.

    Raises:
        ValueError: an unknown model (naming the entry), a sequence of the wrong length,
            a mapping key that is no human of the env, or a spec of another type.
    """
    if isinstance(spec, str):
        return _known_model("human_model", spec)
    if isinstance(spec, Mapping):
        default = _known_model("human_model['default']", spec.get("default", DEFAULT_HUMAN_MODEL))
        names = [default] * n
        for key, name in spec.items():
            if key != "default":
                names[_human_index(key, n)] = _known_model(f"human_model[{key!r}]", name)
    elif isinstance(spec, Sequence):
        names = [_known_model(f"human_model[{i}]", name) for i, name in enumerate(spec)]
        if len(names) != n:
            raise ValueError(
                f"human_model has {len(names)} entries, expected one per human (n_humans={n})"
            )
        default = names[0] if names else DEFAULT_HUMAN_MODEL
    else:
        raise ValueError(
            "human_model must be a model name, a sequence of n_humans names or "
            f"a mapping human -> name, got {spec!r}"
        )
    if not names:
        return default
    return names[0] if len(set(names)) == 1 else tuple(names)


def _human_reward(weights: object) -> dict[str, float]:
    """The complete human reward weights: the defaults updated by ``weights``."""
    if weights is None:
        weights = {}
    if not isinstance(weights, Mapping):
        raise ValueError(f"human_reward must be a mapping of weights, got {weights!r}")
    unknown = sorted(set(weights) - set(HUMAN_REWARD_DEFAULTS))
    if unknown:
        raise ValueError(
            f"unknown human_reward weight(s) {unknown}; valid: {sorted(HUMAN_REWARD_DEFAULTS)}"
        )
    out = dict(HUMAN_REWARD_DEFAULTS)
    for key, value in weights.items():
        if not _is_number(value):
            raise ValueError(f"human_reward[{key!r}] must be a finite number, got {value!r}")
        out[key] = float(value)
    if out["discomfort_dist"] < 0:
        raise ValueError(
            f"human_reward['discomfort_dist'] must be >= 0 (m), got {out['discomfort_dist']!r}"
        )
    return out


def _known_model(label: str, name: object) -> str:
    if not isinstance(name, str) or name not in MODELS:
        raise ValueError(f"{label}: unknown motion model {name!r}; known models: {sorted(MODELS)}")
    return name


def _human_index(key: object, n: int) -> int:
    """Index of a human named "human_i" or i (a key of the per-human model mapping)."""
    index = -1
    if isinstance(key, numbers.Integral) and not isinstance(key, bool):
        index = int(key)
    elif isinstance(key, str) and re.fullmatch(r"human_\d+", key):
        index = int(key.split("_")[1])
    if not 0 <= index < n:
        raise ValueError(
            f"human_model key {key!r} is neither 'default' nor a human of this "
            f"env (human_0 .. human_{n - 1})"
        )
    return index


def _distinct(models: str | tuple[str, ...]) -> tuple[str, ...]:
    return (models,) if isinstance(models, str) else tuple(dict.fromkeys(models))


def _is_number(value: object) -> TypeGuard[numbers.Real]:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _positive(name: str, value: object) -> None:
    if not _is_number(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def _choice(name: str, value: object, options: tuple) -> None:
    if value not in options:
        raise ValueError(f"{name} must be one of {options}, got {value!r}")
