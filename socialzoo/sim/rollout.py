"""``rollout``: integrate a crowd for a number of substeps and return its trajectory."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence

import numpy as np

from socialzoo.sim.models import make_model
from socialzoo.sim.obstacles import PackedObstacles, pack_obstacles
from socialzoo.sim.state import CrowdState, Recorder


def rollout(
    model: str,
    init: Mapping[str, np.ndarray],
    steps: int,
    dt: float = 0.01,
    params: Mapping[str, float | str] | None = None,
    obstacles: Sequence[Mapping] | PackedObstacles | None = None,
) -> dict[str, np.ndarray]:
    """Simulate a crowd with a registered motion model; goals stay fixed.

    Args:
        model: registered model name ("sfm", "hsfm", "hsfm_original", "orca", ...).
        init: "position" [N,2] m, "velocity" [N,2] m/s, "goal" [N,2] m, "radius" [N] m,
            "v_max" [N] m/s; optional "heading" [N] rad (default: toward the goal) and
            "angular_velocity" [N] rad/s (default 0). A leading batch dimension B
            ([B,N,2], [B,N]) simulates B independent crowds at once.
        steps: number of substeps (>= 0).
        dt: substep length (s, > 0).
        params: model parameter overrides by their spec names (e.g. "A", "tau").
        obstacles: static obstacles (see :mod:`socialzoo.sim.obstacles`).

    Returns:
        float64 "position" and "velocity" [steps+1, N, 2], "heading" and
        "angular_velocity" [steps+1, N] (with B: [steps+1, B, N, ...]); index 0 is the
        initial state.

    Raises:
        ValueError: unknown model or parameter, bad shapes, NaN/inf, non-positive radius,
            negative v_max, steps < 0, dt <= 0, an agent whose centre starts inside an
            obstacle (circle or polygon: the models' repulsion has no direction there).
    """
    if isinstance(steps, bool) or not isinstance(steps, numbers.Integral) or steps < 0:
        raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
    if isinstance(dt, bool) or not isinstance(dt, numbers.Real) or not math.isfinite(dt) or dt <= 0:
        raise ValueError(f"dt must be a finite number > 0 (s), got {dt!r}")
    motion = make_model(model, params)
    packed = pack_obstacles(obstacles)
    batched = np.ndim(init.get("position")) == 3 if isinstance(init, Mapping) else False
    state = CrowdState.from_init(init)
    _check_outside_obstacles(state.position, packed, batched)
    motion.prepare(state)
    recorder = Recorder.allocate(int(steps), state.batch_size, state.n_agents)
    initial = (
        state.position.copy(),
        state.velocity.copy(),
        state.heading.copy(),
        state.angular_velocity.copy(),
    )
    motion.advance(state, int(steps), float(dt), packed, recorder=recorder)
    out = {
        "position": np.concatenate([initial[0][None], recorder.position]),
        "velocity": np.concatenate([initial[1][None], recorder.velocity]),
        "heading": np.concatenate([initial[2][None], recorder.heading]),
        "angular_velocity": np.concatenate([initial[3][None], recorder.angular_velocity]),
    }
    if not batched:
        out = {k: v[:, 0] for k, v in out.items()}
    return out


def _check_outside_obstacles(position: np.ndarray, packed: PackedObstacles, batched: bool) -> None:
    """ValueError naming the first agent whose centre lies inside a circle or polygon."""
    points = position.reshape(-1, 2)
    n_agents = position.shape[-2]
    if points.shape[0] == 0:
        return
    inside = []
    for c, (cx, cy, r) in enumerate(packed.circles):
        hit = np.hypot(points[:, 0] - cx, points[:, 1] - cy) < r
        inside.append((hit, f"circle {c} (centre ({cx:g}, {cy:g}) m, radius {r:g} m)"))
    for k in np.flatnonzero(packed.polyline_closed):
        edges = packed.edges[packed.edge_owner == k]
        ax, ay, bx, by = (edges[:, i][None] for i in range(4))
        px, py = points[:, 0:1], points[:, 1:2]
        crosses = ((ay > py) != (by > py)) & (
            px < ax + (py - ay) * (bx - ax) / np.where(by == ay, 1.0, by - ay)
        )
        hit = crosses.sum(axis=1) % 2 == 1
        inside.append((hit, f"polygon {k}"))
    for hit, what in inside:
        if hit.any():
            index = int(np.flatnonzero(hit)[0])
            batch, agent = divmod(index, n_agents)
            where = f" of crowd {batch}" if batched else ""
            raise ValueError(
                f"agent {agent}{where} starts inside obstacle {what} at "
                f"{tuple(float(v) for v in points[index])}: start it outside"
            )
