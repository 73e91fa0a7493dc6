"""Scenario base class, the episode :class:`Layout` and the scenario registry.

A scenario generates the initial configuration of one episode (:meth:`Scenario.sample`)
and applies its per-step rules (goal switching, respawning; :meth:`Scenario.update`).
Units: m, s, rad. All randomness comes from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import numpy as np

from socialzoo.scenarios.kernels import rotate_goal_lists
from socialzoo.utils.registry import Registry

#: Ranges of the optional randomised human attributes (spec "Agents"): v0 in m/s, r in m.
RANDOM_V_MAX_RANGE = (0.5, 1.5)
RANDOM_RADIUS_RANGE = (0.3, 0.5)

#: Densest possible packing of equal discs in the plane (hexagonal), pi / sqrt(12). By
#: Fejes Toth's theorem no finite packing inside a convex container is denser.
HEX_PACKING_DENSITY = math.pi / math.sqrt(12.0)

Obstacle = dict[str, Any]


@dataclass
class Layout:
    """One episode: the initial configuration plus the scenario state that update() edits.

    Attributes:
        robot_start: [2] robot start (m).
        robot_goal: [2] robot goal (m).
        position: [N, 2] human positions (m).
        goal: [N, 2] each human's current goal (m); always equal to ``goals[:, 0]``.
        goals: [N, K, 2] each human's goal list (m), current goal first. CC: [opposite
            point, start]; the traffic scenarios, RC and CN have K = 1.
        radius: [N] human radii (m).
        v_max: [N] human preferred/maximum speeds v0 (m/s).
        static: [N] bool, humans that stay at their start (RC).
        obstacles: static obstacles as dicts, ``{"type": "circle", "center": (x, y),
            "radius": r}``, ``{"type": "polygon", "vertices": [...]}`` (CCW) or
            ``{"type": "segment", "a": (x, y), "b": (x, y)}``.
        scenario: name of the scenario that generated the layout; for HS the drawn
            sub-scenario ("cc" or "pt").
        robot_radius: robot radius (m).
        robot_v_max: robot maximum speed (m/s).
    """

    robot_start: np.ndarray
    robot_goal: np.ndarray
    position: np.ndarray
    goal: np.ndarray
    goals: np.ndarray
    radius: np.ndarray
    v_max: np.ndarray
    static: np.ndarray
    obstacles: list[Obstacle] = field(default_factory=list)
    scenario: str = ""
    robot_radius: float = 0.3
    robot_v_max: float = 1.0

    def __post_init__(self) -> None:
        self.robot_start = np.array(self.robot_start, dtype=np.float64).reshape(2)
        self.robot_goal = np.array(self.robot_goal, dtype=np.float64).reshape(2)
        self.position = np.asarray(self.position, dtype=np.float64).reshape(-1, 2)
        n = self.position.shape[0]
        self.goals = np.asarray(self.goals, dtype=np.float64)
        if self.goals.ndim != 3 or self.goals.shape[0] != n or self.goals.shape[2] != 2:
            raise ValueError(f"goals must have shape ({n}, K, 2), got {self.goals.shape}")
        self.goal = np.asarray(self.goal, dtype=np.float64).reshape(n, 2)
        self.radius = np.asarray(self.radius, dtype=np.float64).reshape(n)
        self.v_max = np.asarray(self.v_max, dtype=np.float64).reshape(n)
        self.static = np.asarray(self.static, dtype=bool).reshape(n)
        self.robot_radius = float(self.robot_radius)
        self.robot_v_max = float(self.robot_v_max)
        if self.goals.shape[1] < 1:
            raise ValueError("goals must hold at least one goal per human")

    @property
    def n_humans(self) -> int:
        """Number of humans N."""
        return int(self.position.shape[0])

    def copy(self) -> Layout:
        """A deep copy (update() mutates a layout in place)."""
        return copy.deepcopy(self)


def check_n_humans(n_humans: object) -> int:
    """Return ``n_humans`` as an int, or raise ValueError if it is not an integer >= 0."""
    if isinstance(n_humans, bool) or not isinstance(n_humans, numbers.Integral):
        raise ValueError(f"n_humans must be an integer >= 0, got {n_humans!r}")
    if n_humans < 0:
        raise ValueError(f"n_humans must be >= 0, got n_humans={int(n_humans)}")
    return int(n_humans)


def _check_rng(rng: object) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def packing_limit(container_area: float, min_center_distance: float) -> int:
    """Upper bound on how many points with pairwise distance >= ``min_center_distance``
    fit in a convex region, given the area (m^2) of that region grown by half the
    distance (the discs of diameter ``min_center_distance`` around the points are
    disjoint and lie in it)."""
    disc = math.pi * (0.5 * min_center_distance) ** 2
    return int(math.floor(HEX_PACKING_DENSITY * container_area / disc))


class Placer:
    """Sequential rejection sampling of human positions against a growing set of blockers.

    A blocker is a centre c with a reach and an absolute minimum distance; a candidate
    p of radius r is accepted when |p - c| >= max(r + reach, min_dist) for every blocker.
    Candidates are drawn in growing batches (vectorised), at most ``max_tries`` per human.
    """

    def __init__(self, scenario: str, n_humans: int, max_tries: int) -> None:
        self._scenario = scenario
        self._n_humans = n_humans
        self._max_tries = max_tries
        self._centers: list[np.ndarray] = []
        self._reach: list[float] = []
        self._min_dist: list[float] = []

    def block(self, center: Sequence[float] | np.ndarray, reach: float, min_dist: float = 0.0
              ) -> None:
        """Add a blocker at ``center`` (m)."""
        self._centers.append(np.asarray(center, dtype=np.float64).reshape(2))
        self._reach.append(float(reach))
        self._min_dist.append(float(min_dist))

    def place(self, index: int, radius: float,
              propose: Callable[[np.random.Generator, int], np.ndarray],
              rng: np.random.Generator) -> np.ndarray:
        """Draw candidates from ``propose(rng, batch) -> [batch, 2]`` until one is valid.

        Raises ValueError (naming the scenario and n_humans) after ``max_tries`` failures.
        """
        if self._centers:
            centers = np.stack(self._centers)
            threshold = np.maximum(radius + np.asarray(self._reach), np.asarray(self._min_dist))
        tries, batch = 0, 8
        while tries < self._max_tries:
            size = min(batch, self._max_tries - tries)
            candidates = np.asarray(propose(rng, size), dtype=np.float64).reshape(size, 2)
            tries += size
            if not self._centers:
                return candidates[0].copy()
            dist = np.linalg.norm(candidates[:, None, :] - centers[None, :, :], axis=2)
            ok = np.all(dist >= threshold[None, :], axis=1)
            if ok.any():
                return candidates[int(np.argmax(ok))].copy()
            batch = min(2 * batch, 1024)
        raise ValueError(
            f"scenario {self._scenario!r}: cannot fit n_humans={self._n_humans} with the "
            f"required separations (human {index} rejected {self._max_tries} times); "
            f"use fewer humans"
        )


S = TypeVar("S", bound="Scenario")


@dataclass(frozen=True)
class Scenario(ABC):
    """Base class of all scenarios. Instances are immutable parameter sets.

    Attributes:
        robot_radius: robot radius (m).
        robot_v_max: robot maximum speed (m/s).
        human_radius: human radius when attributes are not randomised (m).
        human_v_max: human preferred speed v0 when not randomised (m/s).
        max_tries_per_human: rejection-sampling attempts per human before giving up.
    """

    robot_radius: float = 0.3
    robot_v_max: float = 1.0
    human_radius: float = 0.3
    human_v_max: float = 1.0
    max_tries_per_human: int = 10_000

    #: Registry name, set by :func:`register_scenario`.
    name: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for attr in ("robot_radius", "robot_v_max", "human_radius", "human_v_max"):
            value = getattr(self, attr)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0):
                raise ValueError(f"{attr} must be a finite number > 0, got {value!r}")
        tries = self.max_tries_per_human
        if isinstance(tries, bool) or not isinstance(tries, numbers.Integral) or tries < 1:
            raise ValueError(f"max_tries_per_human must be an integer >= 1, got {tries!r}")

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        """Names of the constructor keyword arguments."""
        return tuple(f.name for f in dataclasses.fields(cls))

    # -- public API ---------------------------------------------------------------------

    def sample(self, n_humans: int, rng: np.random.Generator,
               randomize_attributes: bool = False) -> Layout:
        """Generate one episode with ``n_humans`` humans.

        With ``randomize_attributes`` every human gets v0 ~ U(0.5, 1.5) m/s and
        r ~ U(0.3, 0.5) m, otherwise ``human_v_max`` and ``human_radius``.
        Raises ValueError for a negative or non-integer ``n_humans`` and for crowds that
        cannot fit.
        """
        n = check_n_humans(n_humans)
        rng = _check_rng(rng)
        if randomize_attributes:
            v_max = rng.uniform(*RANDOM_V_MAX_RANGE, size=n)
            radius = rng.uniform(*RANDOM_RADIUS_RANGE, size=n)
        else:
            v_max = np.full(n, float(self.human_v_max))
            radius = np.full(n, float(self.human_radius))
        self.check_capacity(n, radius)
        return self._sample(n, rng, radius, v_max)

    def update(self, layout: Layout, position: np.ndarray, velocity: np.ndarray | None,
               rng: np.random.Generator) -> np.ndarray:
        """Apply the scenario's rules after one robot step (0.25 s).

        ``position`` [N, 2] (m) are the humans' current positions; respawned humans get
        new positions written into it in place and their rows of ``velocity`` [N, 2]
        (m/s) zeroed. ``layout.goal``/``layout.goals`` are updated in place.
        Returns the bool mask [N] of respawned (teleported) humans.
        """
        rng = _check_rng(rng)
        n = layout.n_humans
        if (not isinstance(position, np.ndarray) or position.shape != (n, 2)
                or position.dtype.kind != "f"):
            raise ValueError(f"position must be a float ndarray of shape ({n}, 2), got "
                             f"{getattr(position, 'shape', type(position).__name__)}")
        if velocity is not None and (not isinstance(velocity, np.ndarray)
                                     or velocity.shape != (n, 2)):
            raise ValueError(f"velocity must be None or an ndarray of shape ({n}, 2), got "
                             f"{getattr(velocity, 'shape', type(velocity).__name__)}")
        return self._update(layout, position, velocity, rng)

    def trigger_distance(self, layout: Layout) -> np.ndarray:
        """[N] distance (m) to its current goal within which a human may be changed by
        :meth:`update` (goal switch, respawn); farther from its goal, ``update`` leaves it
        alone. Lets a batched caller skip episodes where nothing can happen (-inf: never)."""
        return np.where(layout.static, -np.inf, layout.radius)

    def obstacle_count(self) -> int:
        """How many static obstacles every layout of this scenario holds (0: none).

        The robot observes each obstacle as one neighbour row, so the count must be the
        same in every episode; a scenario with obstacles overrides this."""
        return 0

    def check_capacity(self, n_humans: int, radius: np.ndarray) -> None:
        """Raise ValueError early when ``n_humans`` humans of ``radius`` [N] (m) cannot fit.

        The base class only checks the shape; scenarios with a known bound override it.
        """
        if np.shape(radius) != (n_humans,):
            raise ValueError(f"radius must have shape ({n_humans},), got {np.shape(radius)}")

    # -- subclass hooks -----------------------------------------------------------------

    @abstractmethod
    def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                v_max: np.ndarray) -> Layout:
        """Build the layout for ``n`` humans with the given attributes."""

    def _update(self, layout: Layout, position: np.ndarray, velocity: np.ndarray | None,
                rng: np.random.Generator) -> np.ndarray:
        advance_goal_lists(layout, position)
        return np.zeros(layout.n_humans, dtype=bool)

    def _layout(self, robot_start: Sequence[float], robot_goal: Sequence[float],
                position: np.ndarray, goals: np.ndarray, radius: np.ndarray,
                v_max: np.ndarray, static: np.ndarray | None = None,
                obstacles: list[Obstacle] | None = None) -> Layout:
        n = position.shape[0]
        goals = np.asarray(goals, dtype=np.float64)
        return Layout(
            robot_start=np.asarray(robot_start, dtype=np.float64),
            robot_goal=np.asarray(robot_goal, dtype=np.float64),
            position=position,
            goal=goals[:, 0].copy(),
            goals=goals,
            radius=radius,
            v_max=v_max,
            static=np.zeros(n, dtype=bool) if static is None else static,
            obstacles=[] if obstacles is None else obstacles,
            scenario=self.name,
            robot_radius=self.robot_radius,
            robot_v_max=self.robot_v_max,
        )


def advance_goal_lists(layout: Layout, position: np.ndarray) -> np.ndarray:
    """Move the current goal of every non-static human within its radius of it to the end
    of its goal list (spec "Goals"); return the bool mask [N] of humans that arrived."""
    arrived = np.empty(layout.n_humans, dtype=bool)
    rotate_goal_lists(position, layout.goal, layout.goals, layout.radius, layout.static,
                      arrived)
    return arrived


# -- registry -----------------------------------------------------------------------------

#: Registered scenario classes by name.
SCENARIOS = Registry("scenario", Scenario)


def register_scenario(name: str, cls: type[S] | None = None) -> Any:
    """Register a :class:`Scenario` subclass under ``name``.

    Usable as ``register_scenario("x", Cls)`` or as the decorator ``@register_scenario("x")``.
    Raises ValueError when the name is taken by another class.
    """
    return SCENARIOS.register(name, cls)


def make_scenario(name: str, **params: Any) -> Scenario:
    """Build the scenario registered as ``name`` with constructor keyword ``params``.

    Raises ValueError for an unknown name (listing the known ones) or parameter.
    """
    try:
        cls = SCENARIOS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown scenario {name!r}; known scenarios: {', '.join(sorted(SCENARIOS))}"
        ) from None
    accepted = cls.parameter_names()
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {', '.join(unknown)} for scenario {name!r}; "
            f"accepted: {', '.join(accepted)}"
        )
    return cls(**params)
