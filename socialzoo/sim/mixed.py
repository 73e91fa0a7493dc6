"""Crowds whose agents follow different motion models (a model chosen per agent).

:class:`MixedModel` advances a crowd in which agent i follows ``models[owner[i]]``. Every
substep each distinct model runs its own one-substep update over the whole crowd's state
at the start of the substep (every other agent is a neighbour, whatever its model) and
only its own agents' rows are kept, so an agent moves exactly as its model would move it
from that state. This costs one kernel call per model and substep; a crowd of one model
uses that model directly (:func:`make_crowd_model`), at full speed.

Models without a heading state report, as they do alone, the velocity angle and its
change over the whole ``advance`` call (or over each substep when recording).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numba as nb
import numpy as np

from socialzoo.sim.models import MODELS, MotionModel, make_model
from socialzoo.sim.obstacles import PackedObstacles
from socialzoo.sim.sfm import update_velocity_heading
from socialzoo.sim.state import CrowdState, Drive, Recorder, RobotState

#: The state arrays a model kernel writes (goal, radius and v_max are only read).
DYNAMIC_FIELDS = ("position", "velocity", "heading", "angular_velocity", "body_velocity")


def per_model_params(
    names: Sequence[str], params: Mapping[str, object] | None
) -> dict[str, dict[str, object]]:
    """Parameter overrides of each model in ``names``.

    ``params`` is either flat (parameter name -> value, given to every model) or keyed by
    model name (model name -> its own overrides), e.g. ``{"orca": {"pref_speed": "v_max"},
    "sfm": {"A": 1500.0}}``.

    Raises:
        ValueError: a per-model key that is not one of ``names``, a per-model value that
            is not a mapping, or flat and per-model keys mixed.
    """
    params = dict(params or {})
    nested = [k for k in params if k in MODELS]
    if not nested:
        return {name: dict(params) for name in names}
    flat = sorted(set(params) - set(nested))
    if flat:
        raise ValueError(
            f"human_model_params mixes parameters {flat} with per-model keys "
            f"{sorted(nested)}: give every model's overrides under its name"
        )
    unused = sorted(set(nested) - set(names))
    if unused:
        raise ValueError(
            f"human_model_params has overrides for {unused}, which no agent "
            f"follows (models: {sorted(set(names))})"
        )
    overrides: dict[str, Mapping[str, object]] = {}
    for key, value in params.items():
        if not isinstance(value, Mapping):
            raise ValueError(
                f"human_model_params[{key!r}] must be a mapping of parameter "
                f"overrides, got {value!r}"
            )
        overrides[key] = value
    return {name: dict(overrides.get(name, {})) for name in names}


def make_crowd_model(
    models: str | Sequence[str], params: Mapping[str, object] | None = None
) -> MotionModel:
    """The motion model of a crowd: one registered model, or one name per agent.

    Args:
        models: a model name for every agent, or a sequence of N names (agent i follows
            ``models[i]``).
        params: overrides, flat or per model name (see :func:`per_model_params`).

    Returns:
        The model itself when every agent follows the same one, else a :class:`MixedModel`.
    """
    names = (models,) if isinstance(models, str) else tuple(models)
    distinct = list(dict.fromkeys(names))
    if not distinct:
        raise ValueError("a crowd model needs at least one model name")
    resolved = per_model_params(distinct, params)
    if len(distinct) == 1:
        return make_model(distinct[0], resolved[distinct[0]])
    instances = [make_model(name, resolved[name]) for name in distinct]
    return MixedModel(instances, [distinct.index(name) for name in names])


class MixedModel(MotionModel):
    """Agent i of every crowd follows ``models[owner[i]]`` (see the module docstring).

    Args:
        models: the distinct models (instances; ORCA's ``"rvo2"`` backend is refused: its
            simulators keep their own state between calls).
        owner: [N] index into ``models`` of each agent's model.
    """

    name = "mixed"

    def __init__(self, models: Sequence[MotionModel], owner: Sequence[int]) -> None:
        self.models = tuple(models)
        self.owner = np.asarray(owner, dtype=np.int64)
        if self.owner.ndim != 1 or not np.all((self.owner >= 0) & (self.owner < len(self.models))):
            raise ValueError(
                f"owner must be [N] indices into {len(self.models)} models, got {owner!r}"
            )
        for model in self.models:
            if model.params.get("backend") == "rvo2":
                raise ValueError(
                    f"model {model.name!r} with backend 'rvo2' cannot share a "
                    "crowd with other models; use backend='numba'"
                )
        self.params = {}
        self.masks = tuple(self.owner == k for k in range(len(self.models)))
        self._everyone = np.ones(self.owner.shape[0], dtype=np.bool_)
        # agents whose heading is the velocity angle (fixed up at the end of a call)
        self._velocity_heading = np.flatnonzero(
            [not self.models[k].has_heading_state for k in self.owner]
        )

    @property
    def model_names(self) -> tuple[str, ...]:
        """[N] the model name of each agent."""
        return tuple(self.models[k].name for k in self.owner)

    def _check(self, state: CrowdState) -> None:
        if state.n_agents != self.owner.shape[0]:
            raise ValueError(
                f"this mixed crowd has {self.owner.shape[0]} agents, the state has {state.n_agents}"
            )

    def prepare(self, state: CrowdState) -> None:
        self._check(state)
        heading = state.heading.copy()
        for model, mask in zip(self.models, self.masks, strict=True):
            part = state.copy()
            model.prepare(part)
            heading[:, mask] = part.heading[:, mask]
        state.heading = heading

    def scripted_intent(
        self, position: np.ndarray, goal: np.ndarray, radius: np.ndarray, v_max: np.ndarray
    ) -> np.ndarray:
        """Each agent's own model's intent [..., N, 2] (m/s); the agent axis is -2."""
        out: np.ndarray = np.zeros(np.broadcast_shapes(position.shape, goal.shape))
        if out.ndim < 2 or out.shape[-2] != self.owner.shape[0]:
            raise ValueError(
                f"a mixed crowd's intents need positions [..., "
                f"{self.owner.shape[0]}, 2] (one row per agent), got "
                f"{position.shape}"
            )
        for model, mask in zip(self.models, self.masks, strict=True):
            intent = model.scripted_intent(position, goal, radius, v_max)
            out[..., mask, :] = intent[..., mask, :]
        return out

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
        self._check(state)
        min_dist = np.full(state.batch_size, np.inf)
        if n_substeps <= 0:
            return min_dist
        start_heading = state.heading.copy()
        others = []  # (one-substep call, its agents, its state copy, its robot copy)
        for model, mask in zip(self.models[:-1], self.masks[:-1], strict=True):
            part, part_robot = _scratch(state), _scratch_robot(robot)
            run, _ = model.stepper(part, 1, dt, obstacles, drive, part_robot)
            others.append((run, mask, part, part_robot))
        run_last, _ = self.models[-1].stepper(state, 1, dt, obstacles, drive, robot)
        active = recorder if recorder is not None and recorder.active else None
        for s in range(int(n_substeps)):
            for run, _, part, part_robot in others:
                _copy_dynamic(part, state, self._everyone)
                if part_robot is not None:
                    assert robot is not None  # part_robot is robot's scratch copy
                    np.copyto(part_robot.position, robot.position)
                run()
            run_last()  # in place, and it moves the robot (once)
            for _, mask, part, _ in others:
                _copy_dynamic(state, part, mask)
            if robot is not None:
                _lower_robot_gap(
                    state.position, state.radius, robot.position, robot.radius, min_dist
                )
            if active is not None:
                _record(active, s, state)
        if active is None:
            self._velocity_heading_over(state, start_heading, n_substeps * dt)
        return min_dist

    def _velocity_heading_over(
        self, state: CrowdState, start_heading: np.ndarray, elapsed: float
    ) -> None:
        """Velocity-angle heading and its rate over the whole call (s), as such models
        report them when they step alone."""
        rows = self._velocity_heading
        if rows.size == 0:
            return
        heading = start_heading[:, rows]
        omega = np.empty_like(heading)
        update_velocity_heading(
            state.velocity[:, rows], heading, omega, elapsed, 0, state.batch_size
        )
        state.heading[:, rows] = heading
        state.angular_velocity[:, rows] = omega


def _scratch(state: CrowdState) -> CrowdState:
    """A state with private dynamic arrays and the read-only ones of ``state``."""
    return CrowdState(
        **{k: (v.copy() if k in DYNAMIC_FIELDS else v) for k, v in state.__dict__.items()}
    )


def _scratch_robot(robot: RobotState | None) -> RobotState | None:
    if robot is None:
        return None
    return RobotState(robot.position.copy(), robot.velocity, robot.radius, robot.visible)


def _copy_dynamic(dst: CrowdState, src: CrowdState, mask: np.ndarray) -> None:
    """Copy the dynamic arrays of the agents ``mask`` [N] of ``src`` into ``dst``."""
    _copy_agents(
        mask,
        src.position,
        src.velocity,
        src.heading,
        src.angular_velocity,
        src.body_velocity,
        dst.position,
        dst.velocity,
        dst.heading,
        dst.angular_velocity,
        dst.body_velocity,
    )


@nb.njit(cache=True)
def _copy_agents(
    mask, pos, vel, heading, omega, body, out_pos, out_vel, out_heading, out_omega, out_body
):
    for b in range(pos.shape[0]):
        for i in range(pos.shape[1]):
            if mask[i]:
                out_pos[b, i, 0] = pos[b, i, 0]
                out_pos[b, i, 1] = pos[b, i, 1]
                out_vel[b, i, 0] = vel[b, i, 0]
                out_vel[b, i, 1] = vel[b, i, 1]
                out_heading[b, i] = heading[b, i]
                out_omega[b, i] = omega[b, i]
                out_body[b, i, 0] = body[b, i, 0]
                out_body[b, i, 1] = body[b, i, 1]


@nb.njit(cache=True, error_model="numpy")
def _lower_robot_gap(pos, radius, robot_pos, robot_radius, min_dist):
    """Lower ``min_dist`` [B] to the smallest robot-human surface distance (m), exactly as
    the model kernels compute it after a substep."""
    for b in range(pos.shape[0]):
        best = min_dist[b]
        for i in range(pos.shape[1]):
            dx = pos[b, i, 0] - robot_pos[b, 0]
            dy = pos[b, i, 1] - robot_pos[b, 1]
            best = min(best, math.sqrt(dx * dx + dy * dy) - radius[b, i] - robot_radius[b])
        min_dist[b] = best


def _record(recorder: Recorder, s: int, state: CrowdState) -> None:
    recorder.position[s] = state.position
    recorder.velocity[s] = state.velocity
    recorder.heading[s] = state.heading
    recorder.angular_velocity[s] = state.angular_velocity
