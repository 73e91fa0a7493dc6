"""Test trials in lockstep: B episodes of one setting stepped together through the batched
core, each robot decision of the B episodes made in one call of the policy.

:func:`run_lockstep` plays the trials seeded ``seeds`` as :func:`socialzoo.experiments.evaluation.
run_episode` plays them one at a time on the ParallelEnv: slot b runs one trial from its
seed, and when it ends its row is taken and the slot starts the next trial. Each slot is
the same episode as the serial one: its own random streams (crowd, noise) reseeded by the
trial's seed, one noise draw per robot decision, observations cast to the env's
``obs_dtype`` as the ParallelEnv casts them. Policies that keep no state between the
decisions of an episode (every registered robot policy; see
:attr:`~socialzoo.policies.RobotPolicy.episode_state`) share one object across the slots;
the value-based ones score the B x 81 candidate actions of a step in one network pass
(:meth:`~socialzoo.policies.RobotPolicy.act_batch`). For the baselines the rows are
bit-identical to the serial ones; for learned policies the batched matrix products may
sum in another order (float32), so a decision between two nearly equal values can differ.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.reward import OUTCOME_NAMES
from socialzoo.metrics import episode_metrics
from socialzoo.metrics.crowd import crowd_metrics


def supports_lockstep(config: EnvConfig, policy: Any) -> str:
    """Why the setting cannot run in lockstep ("" when it can)."""
    if getattr(policy, "episode_state", True):
        return f"policy {policy.name!r} keeps state across an episode's decisions"
    if config.observation_frame != "world":
        return f"observation_frame={config.observation_frame!r} (lockstep feeds world frames)"
    if config.progress_reward:
        return "progress_reward is a ParallelEnv reward term"
    if not config.robot or config.external_humans:
        return "the robot and a scripted or learned crowd drive every step in lockstep"
    return ""


def run_lockstep(config: EnvConfig, policy: Any, seeds: Sequence[int],
                 batch_size: int) -> list[dict[str, Any]]:
    """Rows (``outcome``, ``steps``, every metric, the crowd's metrics) of the episodes
    seeded ``seeds``, in the order of ``seeds``, ``batch_size`` of them at a time.

    Raises:
        ValueError: a bad ``batch_size``, or a setting :func:`supports_lockstep` refuses.
    """
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be an integer >= 1, got {batch_size!r}")
    why = supports_lockstep(config, policy)
    if why:
        raise ValueError(f"cannot run trials in lockstep: {why}")
    seeds = list(seeds)
    if not seeds:
        return []
    slots = min(batch_size, len(seeds))
    core = SocialNavCore(config, batch_size=slots, record=True)
    if hasattr(policy, "bind"):
        policy.bind(core)
    policy.reset(config)
    dtype = np.dtype(config.obs_dtype)
    trial_of = [-1] * slots  # index into seeds of the episode each slot plays (-1: idle)
    steps = np.zeros(slots, dtype=np.int64)
    rows: list[dict[str, Any] | None] = [None] * len(seeds)
    started = 0
    for b in range(slots):
        core.reset(b, seed=seeds[started])
        trial_of[b] = started
        started += 1
    actions = None
    while any(t >= 0 for t in trial_of):
        robot, humans = core.robot_observation(noisy=True, dtype=dtype)
        active = np.flatnonzero(np.asarray(trial_of) >= 0)
        chosen = np.asarray(policy.act_batch(robot[active].astype(np.float64),
                                             humans[active].astype(np.float64), core=core,
                                             slots=active))
        if actions is None:  # idle slots (no trial left) stand still, their decisions unmade
            actions = np.zeros((slots,) + chosen.shape[1:], dtype=chosen.dtype)
        actions[:] = 0
        actions[active] = chosen
        result = core.step(actions)
        steps += 1
        for b in np.flatnonzero(result.terminated | result.truncated):
            if trial_of[b] >= 0:
                rows[trial_of[b]] = _row(core, int(b), int(result.outcome[b]), int(steps[b]))
            steps[b] = 0
            if started < len(seeds):
                core.reset(int(b), seed=seeds[started])
                trial_of[b] = started
                started += 1
            else:  # no trial left: the slot idles through an unread episode
                core.reset(int(b), seed=seeds[trial_of[b]] if trial_of[b] >= 0 else seeds[0])
                trial_of[b] = -1
    return rows  # type: ignore[return-value]


def _row(core: SocialNavCore, b: int, outcome: int, steps: int) -> dict[str, Any]:
    record = core.finished_records[b]
    cfg = core.config
    row: dict[str, Any] = {"outcome": OUTCOME_NAMES[outcome], "steps": steps,
                           **episode_metrics(record, gamma=cfg.gamma, v_max=cfg.robot_v_max)}
    row = {k: (math.nan if v is None else v) for k, v in row.items()}
    if record.human_goal is not None and record.human_position.shape[1] > 0:
        row.update(crowd_metrics(record, robot=True))
    return row
