"""MkDocs hook: the environment card's tables, generated from the code at build time.

``docs/environment.md`` holds the markers ``<!-- card:NAME -->``; this hook replaces each
with a table built from :mod:`socialzoo.envs.observations` (the observation columns),
:class:`socialzoo.envs.EnvConfig` (every option and its default) and a space summary of a
default env, so the card cannot drift from the code. An option or feature without a
description here is a build warning (an error under ``mkdocs build --strict``).
"""

from __future__ import annotations

import dataclasses
import logging
import re

log = logging.getLogger("mkdocs.plugins.socialzoo")

#: What each feature column means (unit), for the robot's own and the observed agents'.
FEATURES = {
    "px": "x position (m)", "py": "y position (m)",
    "vx": "x velocity (m/s)", "vy": "y velocity (m/s)",
    "gx": "goal x (m)", "gy": "goal y (m)",
    "radius": "radius (m)", "v_max": "maximum / preferred speed (m/s)",
    "heading": "heading (rad; the velocity angle for models without a heading state)",
    "omega": "angular velocity (rad/s)",
    "visible": "1 if the robot is visible to the humans, else 0 (then the row is all 0)",
}

#: Every option of EnvConfig: what it does.
OPTIONS = {
    "scenario": "scenario name: `cc`, `pt`, `hs`, `pet`, `rc`, `cn`, `ccso`",
    "scenario_params": "overrides of the scenario generator's parameters",
    "human_model": "motion model of the crowd (`orca`, `sfm`, `hsfm`, `hsfm_original`), or "
                   "one per human (a list, or a mapping with `default`)",
    "human_model_params": "model parameters by their spec names (flat, or per model)",
    "n_humans": "crowd size N (0 allowed)",
    "randomize_attributes": "humans get v0 ~ U(0.5, 1.5) m/s and r ~ U(0.3, 0.5) m",
    "robot_visible": "whether the humans see and avoid the robot (the study's tests: True)",
    "external_humans": "humans whose action is required in every step",
    "robot": "False: the humans-only mode (no robot agent; ends when all humans arrived)",
    "human_policy": "`scripted` or `learned` (the crowd of `human_checkpoint`)",
    "human_checkpoint": "a learned-crowd checkpoint (with `human_policy=learned`)",
    "learned_humans": "the humans the learned crowd drives (empty: all)",
    "human_reward": "weights of the humans' reward (progress, arrival, collision, "
                    "discomfort, effort)",
    "robot_step": "robot decision period (s)",
    "human_dt": "human substep (s); `robot_step` must be a whole multiple",
    "time_limit": "episode length (s)",
    "max_cycles": "the time limit in robot steps (PettingZoo's name; sets `time_limit`)",
    "robot_radius": "robot radius (m)",
    "robot_v_max": "robot maximum speed (m/s)",
    "robot_kinematics": "`holonomic` (action = velocity) or `unicycle` (action = (v, ω))",
    "robot_omega_max": "unicycle's maximum turn rate (rad/s)",
    "action_type": "`continuous` or `discrete` (the reference's 81 actions)",
    "reward_mode": "`substeps` (checked on the substeps) or `lookahead` (the reference "
                   "training env's closest approach before moving)",
    "success_reward": "reward on reaching the goal",
    "collision_penalty": "reward on a collision",
    "discomfort_dist": "personal space d_s (m, surface distance)",
    "discomfort_factor": "discomfort reward (d_min − d_s) · factor · robot_step",
    "gamma": "discount per second of travel at v_max (the study's discounted return)",
    "progress_reward": "shaping: reward per m of progress toward the goal (0: the study's)",
    "noise": "Gaussian noise on the humans' relative position and velocity (fraction)",
    "robot_sees_obstacles": "static obstacles as extra neighbour rows of the robot's vector",
    "obs_dtype": "`float32` or `float64` (observations and state)",
    "observation_frame": "`world`, `robot` or `goal`: the frame of the robot's vector",
    "render_mode": "None, `rgb_array` or `human` (a pygame window)",
}


def _features_table(start: int, block: tuple[str, ...], who: str, repeat: str = "") -> str:
    rows = []
    for i, name in enumerate(block):
        if name not in FEATURES:
            log.warning("env card: feature %r has no description in docs/hooks/env_card.py",
                        name)
        index = f"{start + i}" if not repeat else f"{start} + 7k + {i}"
        rows.append(f"| {index} | {who}`{name}` | {FEATURES.get(name, '')} |")
    return "\n".join(rows)


def robot_table() -> str:
    from socialzoo.envs.observations import AGENT_FEATURES, ROBOT_FEATURES, ROBOT_SIZE

    head = "| index | column | meaning |\n|---|---|---|\n"
    return head + _features_table(0, ROBOT_FEATURES, "robot ") + "\n" + _features_table(
        ROBOT_SIZE, AGENT_FEATURES, "human k ", repeat="k")


def human_table() -> str:
    from socialzoo.envs.observations import (
        AGENT_FEATURES,
        HUMAN_ROBOT_FEATURES,
        HUMAN_SELF_FEATURES,
        OTHERS_START,
        SELF_SIZE,
    )

    head = "| index | column | meaning |\n|---|---|---|\n"
    return head + "\n".join([
        _features_table(0, HUMAN_SELF_FEATURES, "own "),
        _features_table(SELF_SIZE, HUMAN_ROBOT_FEATURES, "robot "),
        _features_table(OTHERS_START, AGENT_FEATURES, "other human k ", repeat="k")])


def state_table() -> str:
    from socialzoo.envs.observations import ROBOT_FEATURES, ROBOT_SIZE
    from socialzoo.envs.parallel import STATE_HUMAN_FEATURES

    head = "| index | column | meaning |\n|---|---|---|\n"
    return head + _features_table(0, ROBOT_FEATURES, "robot ") + "\n" + "\n".join(
        f"| {ROBOT_SIZE} + 10j + {i} | human j `{name}` | {FEATURES.get(name, '')} |"
        for i, name in enumerate(STATE_HUMAN_FEATURES))


def options_table() -> str:
    from socialzoo.envs import EnvConfig

    default = EnvConfig()
    rows = ["| option | default | meaning |", "|---|---|---|"]
    for f in dataclasses.fields(EnvConfig):
        if f.name not in OPTIONS:
            log.warning("env card: EnvConfig.%s has no description in docs/hooks/env_card.py",
                        f.name)
        value = getattr(default, f.name)
        shown = f"{value:.6g}" if isinstance(value, float) else repr(value)
        rows.append(f"| `{f.name}` | `{shown}` | {OPTIONS.get(f.name, '')} |")
    return "\n".join(rows)


def spaces_table() -> str:
    import socialzoo

    rows = ["| configuration | agent | observation space | action space |", "|---|---|---|---|"]
    for label, options in (("default (N = 5)", {}), ("`action_type='discrete'`",
                                                     {"action_type": "discrete"}),
                           ("`robot_kinematics='unicycle'`", {"robot_kinematics": "unicycle"})):
        env = socialzoo.parallel_env(**options)
        for agent in ("robot", "human_0") if not options else ("robot",):
            rows.append(f"| {label} | `{agent}` | `{env.observation_space(agent)}` | "
                        f"`{env.action_space(agent)}` |")
        if not options:
            rows.append(f"| {label} | state | `{env.state_space}` | |")
    return "\n".join(rows)


TABLES = {"robot_observation": robot_table, "human_observation": human_table,
          "state": state_table, "options": options_table, "spaces": spaces_table}
_MARKER = re.compile(r"<!-- card:(\w+) -->")


def on_page_markdown(markdown: str, page, config, files) -> str:
    def table(match: re.Match) -> str:
        name = match.group(1)
        if name not in TABLES:
            log.warning("env card: unknown marker %r", name)
            return match.group(0)
        return TABLES[name]()

    return _MARKER.sub(table, markdown)
