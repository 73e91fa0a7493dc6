"""A scenario's crowd on its own: humans moving by a motion model, no robot.

This is the smallest end-to-end use of the simulator and the scenarios (and the body of
``simulate.py``): sample an episode, then alternate ``robot_step`` seconds of model
substeps with the scenario's rules (goal lists, respawns, new goals).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from socialzoo.scenarios import make_scenario
from socialzoo.sim import CrowdState, make_model, pack_obstacles


def substeps_per_step(robot_step: float, dt: float) -> int:
    """Number of substeps of ``dt`` s in one robot step of ``robot_step`` s.

    Raises:
        ValueError: non-positive values, or ``robot_step`` not a whole multiple of ``dt``.
    """
    for name, value in (("robot_step", robot_step), ("dt", dt)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0 (s), got {value!r}")
    count = round(robot_step / dt)
    if count < 1 or abs(count * dt - robot_step) > 1e-9 * robot_step:
        raise ValueError(f"robot_step={robot_step} s is not a whole multiple of dt={dt} s")
    return int(count)


def simulate_crowd(
    scenario: str = "cc",
    human_model: str = "hsfm",
    n_humans: int = 5,
    duration: float = 30.0,
    seed: int = 0,
    dt: float = 0.01,
    robot_step: float = 0.25,
    scenario_params: Mapping[str, Any] | None = None,
    model_params: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Simulate one scenario episode's humans for ``duration`` seconds.

    Returns:
        "time" [T+1] s, "position"/"velocity" [T+1, N, 2], "heading" [T+1, N] sampled
        every ``robot_step``; "goal" [T+1, N, 2] each human's current goal; "radius" [N];
        "respawned" [T+1, N] bool; "obstacles" (list of dicts); "layout" (the sampled
        :class:`~socialzoo.scenarios.Layout`, as it was at the start).
    """
    n_sub = substeps_per_step(robot_step, dt)
    if not (isinstance(duration, int | float) and math.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be a finite number >= 0 (s), got {duration!r}")
    rng = np.random.default_rng(seed)
    sc = make_scenario(scenario, **dict(scenario_params or {}))
    model = make_model(human_model, model_params)
    layout = sc.sample(n_humans, rng)
    initial_layout = layout.copy()
    obstacles = pack_obstacles(layout.obstacles)
    state = CrowdState.from_init({
        "position": layout.position, "velocity": np.zeros_like(layout.position),
        "goal": layout.goal, "radius": layout.radius, "v_max": layout.v_max,
    })
    model.prepare(state)
    steps = int(round(duration / robot_step))
    frames: dict[str, list[np.ndarray]] = {k: [] for k in
                                           ("position", "velocity", "heading", "goal")}
    respawned = [np.zeros(layout.n_humans, dtype=bool)]

    def record() -> None:
        frames["position"].append(state.position[0].copy())
        frames["velocity"].append(state.velocity[0].copy())
        frames["heading"].append(state.heading[0].copy())
        frames["goal"].append(layout.goal.copy())

    record()
    for _ in range(steps):
        model.advance(state, n_sub, dt, obstacles)
        moved = sc.update(layout, state.position[0], state.velocity[0], rng)
        state.goal[0] = layout.goal
        if moved.any():
            state.reset_agents(0, moved)
        respawned.append(moved)
        record()
    out: dict[str, Any] = {k: np.stack(v) for k, v in frames.items()}
    out.update(time=np.arange(steps + 1) * robot_step, radius=layout.radius.copy(),
               respawned=np.stack(respawned), obstacles=layout.obstacles,
               layout=initial_layout)
    return out

