"""Motion-model interface and registry.

A motion model advances :class:`~socialzoo.sim.state.CrowdState` (B crowds of N agents)
by a number of fixed substeps, in place. Models register under a name so that
:func:`socialzoo.sim.rollout`, the environment and the configs pick them by string::

    @register_model("my_model")
    class MyModel(MotionModel):
        defaults = {...}
        def advance(self, state, n_substeps, dt, obstacles, drive, robot, recorder): ...
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from socialzoo.sim.libm import atan2
from socialzoo.sim.obstacles import PackedObstacles
from socialzoo.sim.state import CrowdState, Drive, Recorder, RobotState
from socialzoo.utils.registry import Registry


def make_model(name: str, params: Mapping[str, object] | None = None) -> MotionModel:
    """Instantiate a registered model by name with parameter overrides.

    Raises:
        ValueError: unknown model name (listing the known ones) or bad parameter.
    """
    if name not in MODELS:
        raise ValueError(f"unknown motion model {name!r}; known models: {sorted(MODELS)}")
    return MODELS[name](params)


class MotionModel(ABC):
    """Base class: parameter handling plus the ``advance`` contract.

    Class attributes:
        defaults: parameter name -> default value (float, or str for options).
        choices: option name -> allowed string values.
        positive: numeric parameters that must be > 0 (others must be >= 0).
    """

    name: ClassVar[str] = ""
    defaults: ClassVar[dict[str, float | str]] = {}
    choices: ClassVar[dict[str, tuple[str, ...]]] = {}
    positive: ClassVar[tuple[str, ...]] = ()
    #: True when the model carries a real heading state (HSFM); otherwise the reported
    #: heading is the velocity angle.
    has_heading_state: ClassVar[bool] = False

    def __init__(self, params: Mapping[str, object] | None = None) -> None:
        self.params: dict[str, float | str] = resolve_params(
            self.name, self.defaults, self.choices, self.positive, params
        )

    def prepare(self, state: CrowdState) -> None:
        """Make a freshly built state consistent with this model (in place).

        Models without a heading state report the velocity angle wherever an agent
        moves (the given or goal-facing heading where it stands still).
        """
        if self.has_heading_state:
            return
        vx, vy = state.velocity[..., 0], state.velocity[..., 1]
        moving = vx * vx + vy * vy > 1e-24
        state.heading = np.where(moving, atan2(vy, vx), state.heading)

    def scripted_intent(
        self, position: np.ndarray, goal: np.ndarray, radius: np.ndarray, v_max: np.ndarray
    ) -> np.ndarray:
        """The preferred velocity [..., 2] (m/s) a scripted agent tracks at ``position``.

        Force models: v0 * e_goal, and 0 within the agent's radius of its goal (where their
        desired force is switched off). Models with another rule override this. The
        environment treats an external action equal to this intent (to 1e-5 m/s) as
        "scripted", so the model keeps re-computing it every substep as the reference does.
        """
        offset = goal - position
        dist = np.linalg.norm(offset, axis=-1, keepdims=True)
        active = (dist >= radius[..., None]) & (dist > 1e-12)
        return np.where(active, v_max[..., None] * offset / np.where(active, dist, 1.0), 0.0)

    def stepper(
        self,
        state: CrowdState,
        n_substeps: int,
        dt: float,
        obstacles: PackedObstacles,
        drive: Drive | None = None,
        robot: RobotState | None = None,
        recorder: Recorder | None = None,
    ) -> tuple[Callable[[], None], np.ndarray]:
        """``advance`` prepared once and run many times: (run, min_dist).

        Every ``run()`` advances ``state`` exactly as ``advance`` with these arguments would
        and lowers ``min_dist`` [B] (m) to the closest robot-human surface distance seen.
        Models whose ``advance`` is one compiled call override it to skip the argument
        preparation per call (a mixed crowd calls its models once per substep).
        """
        min_dist = np.full(state.batch_size, np.inf)

        def run() -> None:
            np.minimum(
                min_dist,
                self.advance(state, n_substeps, dt, obstacles, drive, robot, recorder),
                out=min_dist,
            )

        return run, min_dist

    @abstractmethod
    def advance(
        self,
        state: CrowdState,
        n_substeps: int,
        dt: float,
        obstacles: PackedObstacles,
        drive: Drive | None = None,
        robot: RobotState | None = None,
        recorder: Recorder | None = None,
    ) -> np.ndarray:
        """Advance every crowd by ``n_substeps`` substeps of ``dt`` seconds, in place.

        Args:
            state: the crowds, modified in place.
            n_substeps: number of substeps (>= 0).
            dt: substep length (s).
            obstacles: packed static obstacles (shared by all crowds).
            drive: externally given preferred velocities; None: all scripted.
            robot: the robot, moved by ``velocity * dt`` per substep (in place) and, where
                visible, seen by the humans; None: no robot.
            recorder: per-substep buffers to fill; None: no recording.

        Returns:
            [B] smallest robot-human surface distance (m) after any substep (negative
            when overlapping; +inf without a robot or humans).
        """


#: Registered motion models by name.
MODELS = Registry("motion model", MotionModel)


def register_model(name: str, cls: type[MotionModel] | None = None) -> Any:
    """Register a :class:`MotionModel` subclass under ``name``: the decorator
    ``@register_model("x")`` or ``register_model("x", Cls)``."""
    return MODELS.register(name, cls)


def advance_episodes(
    model: MotionModel,
    state: CrowdState,
    n_substeps: int,
    dt: float,
    obstacles: Sequence[PackedObstacles],
    drive: Drive | None = None,
    robot: RobotState | None = None,
) -> np.ndarray:
    """:meth:`MotionModel.advance` for B crowds that may each have their own obstacles
    (``obstacles[b]``, e.g. CCSO's discs drawn per episode): one batched call when they
    share one set (or have none, or B = 1), else one call per crowd on views of its slot.
    In place; returns [B] the smallest robot-human surface distance (m)."""
    first = obstacles[0]
    if (
        state.batch_size == 1
        or all(o is first for o in obstacles)
        or not any(len(o) for o in obstacles)
    ):
        return model.advance(state, n_substeps, dt, first, drive=drive, robot=robot)
    return np.concatenate(
        [
            model.advance(
                state.slot(b),
                n_substeps,
                dt,
                obstacles[b],
                drive=None if drive is None else drive.slot(b),
                robot=None if robot is None else robot.slot(b),
            )
            for b in range(state.batch_size)
        ]
    )


class SteppedModel(MotionModel):
    """A model whose ``advance`` is its :meth:`stepper` run once (one compiled call)."""

    @abstractmethod
    def stepper(
        self,
        state: CrowdState,
        n_substeps: int,
        dt: float,
        obstacles: PackedObstacles,
        drive: Drive | None = None,
        robot: RobotState | None = None,
        recorder: Recorder | None = None,
    ) -> tuple[Callable[[], None], np.ndarray]:
        """See :meth:`MotionModel.stepper`."""

    def advance(
        self,
        state: CrowdState,
        n_substeps: int,
        dt: float,
        obstacles: PackedObstacles,
        drive: Drive | None = None,
        robot: RobotState | None = None,
        recorder: Recorder | None = None,
    ) -> np.ndarray:
        run, min_dist = self.stepper(state, n_substeps, dt, obstacles, drive, robot, recorder)
        run()
        return min_dist


def resolve_params(
    model: str,
    defaults: Mapping[str, float | str],
    choices: Mapping[str, tuple[str, ...]],
    positive: tuple[str, ...],
    overrides: Mapping[str, object] | None,
) -> dict[str, float | str]:
    """Merge ``overrides`` into ``defaults``, validating names and values.

    Raises:
        ValueError: unknown name (listing the valid ones), option value not among its
            choices, non-numeric / non-finite / out-of-range numeric value.
    """
    resolved = dict(defaults)
    for key, value in (overrides or {}).items():
        if key not in defaults:
            raise ValueError(
                f"unknown parameter {key!r} for model {model!r}; valid: {sorted(defaults)}"
            )
        if key in choices:
            if value not in choices[key]:
                raise ValueError(
                    f"parameter {key!r} of model {model!r} must be one of {choices[key]}, "
                    f"got {value!r}"
                )
            resolved[key] = value  # type: ignore[assignment]
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(
                f"parameter {key!r} of model {model!r} must be a number, got {value!r}"
            )
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"parameter {key!r} of model {model!r} must be finite, got {value!r}")
        if key in positive and number <= 0.0:
            raise ValueError(f"parameter {key!r} of model {model!r} must be > 0, got {value!r}")
        if number < 0.0:
            raise ValueError(f"parameter {key!r} of model {model!r} must be >= 0, got {value!r}")
        resolved[key] = number
    return resolved
