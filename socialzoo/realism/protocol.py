"""The evaluation protocol: predict real pedestrians with a crowd model or a baseline.

Windows: every run of ``OBS_FRAMES + PRED_FRAMES`` = 8 + 12 consecutive observed frames
of a pedestrian (3.2 s observed, 4.8 s predicted at 0.4 s per frame, the field's
convention), at every start frame (stride 1).

Replayed neighbours (``mode="replayed"``, the default): the window's pedestrian (the
agent) starts from its state at the last observed frame: position, finite-difference
velocity ``(p7 - p6) / 0.4 s``, heading = that velocity's angle; its preferred speed v0
is its mean observed speed (over the 7 observed displacements) and its goal its real
position at the window's end (goal-conditioned, as social-force calibration studies do).
Every other pedestrian is replayed from the data: on each 0.4 s interval the
``POOL_SLOTS`` = 8 of them nearest to the simulated agent (among those observed at both
ends of the interval) move linearly between their recorded positions, at their
finite-difference velocity, and the model sees them as ordinary neighbours (their own
model update is overwritten every substep, so only the agent reacts). The model runs at
the study's 0.01 s substep; the agent's position is read at every frame.

Everyone simulated (``mode="scene"``): for every start frame, all pedestrians observed
on all 20 frames start from their observed states (as above) and are simulated together;
the others (entering or leaving during the window) are replayed.

All windows of a recording are one batch of the numba crowd kernels (B = windows).

Baselines: ``constant_velocity`` (p7 + v7 t) and ``straight_line`` (towards the goal at
v0, stopping there). ``replay`` moves the agent as the neighbours are moved: a check of
the protocol's timing, it reproduces the data exactly (ADE 0).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numba as nb
import numpy as np

from socialzoo.realism.data import Recording
from socialzoo.sim import MODELS, CrowdState, MotionModel, make_model, pack_obstacles

OBS_FRAMES = 8
PRED_FRAMES = 12
WINDOW_FRAMES = OBS_FRAMES + PRED_FRAMES
#: Simulation substep (s), the study's.
SUBSTEP = 0.01
#: Pedestrian radius (m), the study's; collisions are centre distances below 2 RADIUS.
RADIUS = 0.3
#: Replayed neighbours a simulated agent sees on each frame interval (its nearest).
POOL_SLOTS = 8
#: Baselines and the protocol check, beside the registered crowd models.
BASELINES = ("constant_velocity", "straight_line", "replay")
MODES = ("replayed", "scene")

_PARK = 1.0e5  # m: unused slots wait far away, 100 m apart (beyond every interaction)


def predictors() -> tuple[str, ...]:
    """Every name :func:`predict` accepts: the crowd models, then the baselines."""
    return tuple(sorted(MODELS)) + BASELINES


@dataclass(frozen=True)
class Windows:
    """Prediction windows of one recording.

    Attributes:
        recording: the recording.
        start: [W] grid index of each window's first observed frame.
        agents: [W, S] pedestrian columns simulated in each window (-1: unused slot);
            S = 1 in the replayed mode.
        goal: [W, S, 2] m, the agents' goals; None (the protocol): their real positions
            at the window's end. Given goals serve synthetic data whose generating goals
            are known.
    """

    recording: Recording
    start: np.ndarray
    agents: np.ndarray
    goal: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.agents.ndim != 2 or self.agents.shape[0] != self.start.size:
            raise ValueError(f"agents must have shape [W, S] with W = {self.start.size} "
                             f"windows, got {self.agents.shape}")
        if self.goal is not None and self.goal.shape != self.agents.shape + (2,):
            raise ValueError(f"goal must have shape {self.agents.shape + (2,)}, "
                             f"got {self.goal.shape}")

    def __len__(self) -> int:
        return int(self.start.size)

    def subset(self, index: np.ndarray) -> Windows:
        goal = None if self.goal is None else self.goal[index]
        return Windows(self.recording, self.start[index], self.agents[index], goal)

    def truth(self) -> tuple[np.ndarray, np.ndarray]:
        """(observed [W, S, 8, 2], future [W, S, 12, 2]) positions (m), NaN in unused
        slots."""
        frames = self.start[:, None] + np.arange(WINDOW_FRAMES)[None]  # [W, 20]
        cols = np.maximum(self.agents, 0)
        pos = self.recording.position[frames[:, None, :], cols[:, :, None]]  # [W, S, 20, 2]
        pos[self.agents < 0] = np.nan
        return pos[:, :, :OBS_FRAMES], pos[:, :, OBS_FRAMES:]


def make_windows(recording: Recording, mode: str = "replayed") -> Windows:
    """All windows of ``recording`` (stride 1) for ``mode`` ("replayed" or "scene")."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    start, column = recording.window_starts(WINDOW_FRAMES)
    if mode == "replayed":
        return Windows(recording, start, column[:, None])
    frames, first = np.unique(start, return_index=True)
    counts = np.diff(np.append(first, start.size))
    width = int(counts.max()) if counts.size else 1
    agents = np.full((frames.size, width), -1, dtype=np.int64)
    slot = np.arange(start.size) - np.repeat(first, counts)
    agents[np.repeat(np.arange(frames.size), counts), slot] = column
    return Windows(recording, frames, agents)


def initial_state(windows: Windows) -> dict[str, np.ndarray]:
    """The agents' start at the last observed frame: "position", "velocity" [W, S, 2],
    "v0" [W, S] (mean observed speed, m/s) and "goal" [W, S, 2] (real end position, or
    the windows' given goals); NaN in unused slots."""
    obs, fut = windows.truth()
    dt = windows.recording.frame_dt
    steps = np.diff(obs, axis=2)  # [W, S, 7, 2]
    return {
        "position": obs[:, :, -1],
        "velocity": steps[:, :, -1] / dt,
        "v0": np.linalg.norm(steps, axis=-1).mean(axis=-1) / dt,
        "goal": fut[:, :, -1] if windows.goal is None else windows.goal,
    }


def predict(name: str, windows: Windows, params: Mapping[str, object] | None = None,
            pool_slots: int = POOL_SLOTS, substep: float = SUBSTEP,
            radius: float = RADIUS) -> np.ndarray:
    """Predicted future positions [W, S, 12, 2] (m) of the windows' agents.

    Args:
        name: a crowd model (:data:`socialzoo.sim.MODELS`) or a baseline
            (:data:`BASELINES`).
        windows: from :func:`make_windows`.
        params: model parameter overrides (crowd models only).
        pool_slots: replayed neighbours seen on each interval (the nearest).
        substep: simulation substep (s); the frame interval must be a whole number of them.
        radius: every pedestrian's radius (m) in the crowd models.

    Raises:
        ValueError: unknown name or parameter, params for a baseline, bad pool_slots or
            substep.
    """
    if name not in predictors():
        raise ValueError(f"unknown model {name!r}; known: {list(predictors())}")
    if name in BASELINES and params:
        raise ValueError(f"baseline {name!r} takes no parameters, got {dict(params)}")
    if isinstance(pool_slots, bool) or not isinstance(pool_slots, int) or pool_slots < 0:
        raise ValueError(f"pool_slots must be an integer >= 0, got {pool_slots!r}")
    frame_dt = windows.recording.frame_dt
    ratio = frame_dt / substep if substep > 0 else np.nan
    if not (np.isfinite(ratio) and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1):
        raise ValueError(f"substep must divide the frame interval {frame_dt} s, got {substep!r}")
    if not (isinstance(radius, int | float) and np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be a finite number > 0 (m), got {radius!r}")
    if len(windows) == 0:
        return np.zeros((0, windows.agents.shape[1], PRED_FRAMES, 2))
    init = initial_state(windows)
    horizon = frame_dt * np.arange(1, PRED_FRAMES + 1)  # s
    if name == "constant_velocity":
        return init["position"][:, :, None] + init["velocity"][:, :, None] * horizon[:, None]
    if name == "straight_line":
        offset = init["goal"] - init["position"]
        dist = np.linalg.norm(offset, axis=-1, keepdims=True)
        unit = np.divide(offset, dist, out=np.zeros_like(offset), where=dist > 0)
        travelled = np.minimum(init["v0"][..., None] * horizon, dist)  # [W, S, 12]
        return init["position"][:, :, None] + travelled[..., None] * unit[:, :, None]
    model = None if name == "replay" else make_model(name, params)
    return _simulate(model, windows, init, pool_slots, int(round(ratio)), substep,
                     float(radius))


def _simulate(model: MotionModel | None, windows: Windows, init: Mapping[str, np.ndarray],
              pool_slots: int, substeps: int, substep: float, radius: float) -> np.ndarray:
    rec = windows.recording
    agents = windows.agents
    n_batch, n_sim = agents.shape
    used = agents >= 0
    if windows.agents.shape[1] > 1:  # scene mode: everybody else observed is replayed
        present = rec.present.sum(axis=1)
        pool_slots = max(0, int(present.max()) - 1) if present.size else 0
    n = n_sim + pool_slots
    park = np.stack([_PARK + 100.0 * np.arange(n), np.full(n, _PARK)], axis=-1)
    position = np.broadcast_to(park, (n_batch, n, 2)).copy()
    velocity = np.zeros((n_batch, n, 2))
    goal = position.copy()
    v_max = np.zeros((n_batch, n))
    position[:, :n_sim][used] = init["position"][used]
    velocity[:, :n_sim][used] = init["velocity"][used]
    goal[:, :n_sim][used] = init["goal"][used]
    v_max[:, :n_sim][used] = init["v0"][used]
    speed = np.hypot(velocity[..., 0], velocity[..., 1])
    to_goal = goal - position
    heading = np.where(speed > 1e-9, np.arctan2(velocity[..., 1], velocity[..., 0]),
                       np.arctan2(to_goal[..., 1], to_goal[..., 0]))
    state = CrowdState.from_init({
        "position": position, "velocity": velocity, "goal": goal,
        "radius": np.full((n_batch, n), radius), "v_max": v_max, "heading": heading,
    })
    run = None
    if model is not None:
        model.prepare(state)
        run, _ = model.stepper(state, 1, substep, pack_obstacles(None))
    table = rec.position
    start_a = np.empty((n_batch, n, 2))
    end_a = np.empty((n_batch, n, 2))
    on = np.zeros((n_batch, n), dtype=np.bool_)
    out = np.empty((n_batch, n_sim, PRED_FRAMES, 2))
    inv_dt = 1.0 / rec.frame_dt
    replay_agents = model is None
    for k in range(PRED_FRAMES):
        f0 = windows.start + OBS_FRAMES - 1 + k
        _fill_slots(table, f0, agents, state.position, pool_slots, replay_agents,
                    start_a, end_a, on)
        _place(state.position, state.velocity, start_a, end_a, on, 0.0, inv_dt, park, n_sim,
               replay_agents)
        for m in range(1, substeps + 1):
            if run is not None:
                run()
            _place(state.position, state.velocity, start_a, end_a, on, m / substeps, inv_dt,
                   park, n_sim, replay_agents)
        out[:, :, k] = state.position[:, :n_sim]
    out[~used] = np.nan
    return out


@nb.njit(cache=True)
def _fill_slots(table, f0, agents, pos, n_pool, replay_agents, start_a, end_a, on):
    """For every window b, the interval from grid frame f0[b] to f0[b]+1: the replayed
    pedestrians' start/end positions into slots n_sim.. (the n_pool nearest to a simulated
    agent among those observed at both ends), ``on`` where a slot is filled; with
    ``replay_agents`` the agents' own slots too."""
    n_batch, n_sim = agents.shape
    n_ped = table.shape[1]
    best_d = np.empty(max(n_pool, 1))
    best_c = np.empty(max(n_pool, 1), np.int64)
    for b in range(n_batch):
        fa = f0[b]
        fb = fa + 1
        for s in range(n_sim):
            c = agents[b, s]
            on[b, s] = replay_agents and c >= 0
            if on[b, s]:
                for d in range(2):
                    start_a[b, s, d] = table[fa, c, d]
                    end_a[b, s, d] = table[fb, c, d]
        count = 0
        for c in range(n_ped):
            if np.isnan(table[fa, c, 0]) or np.isnan(table[fb, c, 0]):
                continue
            dist = np.inf
            own = False
            for s in range(n_sim):
                a = agents[b, s]
                if a == c:
                    own = True
                    break
                if a >= 0:
                    dx = table[fa, c, 0] - pos[b, s, 0]
                    dy = table[fa, c, 1] - pos[b, s, 1]
                    dist = min(dist, dx * dx + dy * dy)
            if own or n_pool == 0:
                continue
            if count < n_pool:
                j = count
                count += 1
            elif dist < best_d[count - 1]:
                j = count - 1
            else:
                continue
            while j > 0 and best_d[j - 1] > dist:  # insertion into the sorted best list
                best_d[j] = best_d[j - 1]
                best_c[j] = best_c[j - 1]
                j -= 1
            best_d[j] = dist
            best_c[j] = c
        for q in range(n_pool):
            slot = n_sim + q
            on[b, slot] = q < count
            if q < count:
                c = best_c[q]
                for d in range(2):
                    start_a[b, slot, d] = table[fa, c, d]
                    end_a[b, slot, d] = table[fb, c, d]


@nb.njit(cache=True)
def _place(pos, vel, start_a, end_a, on, w, inv_dt, park, n_sim, replay_agents):
    """Replayed slots to (1 - w) start + w end at the interval's velocity; unfilled pool
    slots to their parking place at rest. Agent slots only with ``replay_agents``."""
    n_batch, n = on.shape
    first = 0 if replay_agents else n_sim
    for b in range(n_batch):
        for i in range(first, n):
            if on[b, i]:
                for d in range(2):
                    pos[b, i, d] = (1.0 - w) * start_a[b, i, d] + w * end_a[b, i, d]
                    vel[b, i, d] = (end_a[b, i, d] - start_a[b, i, d]) * inv_dt
            elif i >= n_sim:
                for d in range(2):
                    pos[b, i, d] = park[i, d]
                    vel[b, i, d] = 0.0
