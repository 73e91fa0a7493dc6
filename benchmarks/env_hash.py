"""Behaviour fingerprints of the environment: a hash per configuration of everything an
episode produces, to show that a refactoring changes nothing.

Configurations: every crowd model (ORCA, SFM, HSFM, HSFM with the original heading) ×
every scenario (CC, PT, HS, PeT, RC, CN, CCSO) × 1 and 5 humans, plus variants at HSFM /
CC / 5 humans (no humans, noise, an invisible robot, discrete actions, a unicycle robot,
randomised human attributes, a goal-frame observation with the shaped reward, an
obstacle-blind robot in CCSO, a mixed crowd). Each runs the ParallelEnv for 2 seeded
episodes of up to 30 robot steps under a fixed action sequence and hashes every
observation, reward, termination, truncation and the final infos' metrics (exact bytes).
Beside them: the batched core (``SocialNavCore`` with B = 3, the torchrl envs' engine)
and a shipped SARL's test episodes (its chosen actions and the robot's path, rounded to
1e-9 m so that a different BLAS summation order on another CPU does not count as a
change of behaviour, while any different decision does).

    python benchmarks/env_hash.py                      # print the fingerprints, compare
    python benchmarks/env_hash.py --write              # store them as the reference

The reference lives in ``tests/data/env_hashes.json``; ``tests/test_env_hash.py`` checks
it. A change that alters behaviour on purpose rewrites the reference in its own commit.

The exact bytes are those of one kind of host: the reference records the host it was made
on (:func:`host`), and the test compares only on a host with the same CPU features as
numpy sees them (numpy picks its loops for transcendental functions by the CPU; the first
reference, made on another session's host, differed from an AMD EPYC AVX2 host's in 5 of
67 configurations with numpy 2.3.5 or 2.4.6, numba 0.67 or 0.68, numba's native or generic
target alike). On another host, run ``--write`` before a change and compare after it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import platform
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "tests" / "data" / "env_hashes.json"
SHIPPED = ROOT / "checkpoints" / "sarl_hs_hsfm_n5_s0" / "best.pt"

MODELS = ("orca", "sfm", "hsfm", "hsfm_original")
SCENARIOS = ("cc", "pt", "hs", "pet", "rc", "cn", "ccso")
VARIANTS: dict[str, dict[str, Any]] = {
    "no_humans": {"n_humans": 0},
    "noise": {"noise": 0.1},
    "robot_invisible": {"robot_visible": False},
    "discrete": {"action_type": "discrete"},
    "unicycle": {"robot_kinematics": "unicycle"},
    "randomized": {"randomize_attributes": True},
    "goal_frame_progress": {"observation_frame": "goal", "progress_reward": 0.1},
    "ccso_blind": {"scenario": "ccso", "robot_sees_obstacles": False},
    "mixed_crowd": {"human_model": ["orca", "sfm", "hsfm", "sfm", "orca"]},
}
STEPS = 30
SEEDS = (1000, 1001)


def configurations() -> Iterator[tuple[str, dict[str, Any]]]:
    """(name, env options) of every fingerprinted configuration."""
    for model in MODELS:
        for scenario in SCENARIOS:
            for n in (1, 5):
                yield f"{model}/{scenario}/n{n}", {"human_model": model, "scenario": scenario,
                                                    "n_humans": n}
    for name, options in VARIANTS.items():
        yield f"variant/{name}", {"human_model": "hsfm", "scenario": "cc", "n_humans": 5,
                                  **options}


def _action(env, step: int) -> Any:
    if env.config.action_type == "discrete":
        return (7 * step + 3) % 81
    angle = 0.35 * step
    return np.array([math.cos(angle), math.sin(angle)], dtype=np.float32)


def _update_info(digest, info: dict) -> None:
    for key in sorted(info.get("socialzoo", {})):
        value = info["socialzoo"][key]
        digest.update(f"{key}={value!r};".encode())
    digest.update(str(info.get("outcome")).encode())


def parallel_fingerprint(options: dict[str, Any]) -> str:
    """sha256 (16 hex digits) of the ParallelEnv's episodes under ``options``."""
    import socialzoo

    env = socialzoo.parallel_env(**options)
    digest = hashlib.sha256()
    for seed in SEEDS:
        obs, _ = env.reset(seed=seed)
        for step in range(STEPS):
            for agent in sorted(obs):
                digest.update(agent.encode() + np.asarray(obs[agent]).tobytes())
            obs, rewards, terms, truncs, infos = env.step({"robot": _action(env, step)})
            for agent in sorted(rewards):
                digest.update(np.array([rewards[agent], terms[agent], truncs[agent]],
                                       dtype=np.float64).tobytes())
            if not env.agents:
                _update_info(digest, infos.get("robot", {}))
                break
    return digest.hexdigest()[:16]


def core_fingerprint() -> str:
    """sha256 (16 hex digits) of the batched core (B = 3, CCSO, SFM, discrete actions)."""
    from socialzoo.envs import EnvConfig, SocialNavCore

    core = SocialNavCore(EnvConfig(scenario="ccso", human_model="sfm", n_humans=3, noise=0.1,
                                   action_type="discrete"), batch_size=3)
    digest = hashlib.sha256()
    rng = np.random.default_rng(7)
    for b in range(3):
        core.reset(b, seed=2000 + b)
    for _ in range(STEPS):
        for part in (*core.robot_observation(), *core.observations()):
            digest.update(np.ascontiguousarray(part).tobytes())
        result = core.step(rng.integers(81, size=3))
        digest.update(np.asarray(result.reward).tobytes())
        for b in np.flatnonzero(core.needs_reset):
            core.reset(int(b))
    return digest.hexdigest()[:16]


def policy_fingerprint(trials: int = 2) -> str:
    """sha256 (16 hex digits) of a shipped SARL's test episodes (CC, 5 HSFM humans): the
    actions it chose and the robot's positions rounded to 1e-9 m."""
    from socialzoo.experiments.evaluation import EvalSetting, build

    setting = EvalSetting(policy="sarl", checkpoint=str(SHIPPED), trials=trials,
                          env={"scenario": "cc", "human_model": "hsfm", "n_humans": 5})
    env, policy = build(setting)
    digest = hashlib.sha256()
    for trial in range(trials):
        seed = setting.seed_offset + trial
        obs, _ = env.reset(seed=seed)
        policy.reset(env.config, seed=seed)
        while env.agents:
            action = np.asarray(policy.act(obs["robot"]), dtype=np.float64)
            digest.update(np.round(action, 9).tobytes())
            obs, *_ = env.step({"robot": action.astype(np.float32)})
        digest.update(np.round(env.episode_record.robot_position, 9).tobytes())
    return digest.hexdigest()[:16]


def fingerprints() -> dict[str, str]:
    """Every fingerprint, by configuration name."""
    out = {name: parallel_fingerprint(options) for name, options in configurations()}
    out["batched_core"] = core_fingerprint()
    out["sarl_hs_hsfm_n5_s0/cc_hsfm_n5"] = policy_fingerprint()
    return out


def host() -> dict[str, Any]:
    """The host the fingerprints are made on: its architecture and the CPU features numpy
    dispatches on (what decides the bytes), with the LLVM CPU name and the versions."""
    import numba
    from llvmlite import binding
    from numpy._core._multiarray_umath import __cpu_features__

    return {"machine": platform.machine(),
            "numpy_cpu_features": sorted(k for k, on in __cpu_features__.items() if on),
            "llvm_cpu": binding.get_host_cpu_name(), "numpy": np.__version__,
            "numba": numba.__version__}


def same_host(a: dict[str, Any] | None, b: dict[str, Any] | None) -> bool:
    """Whether fingerprints made on hosts ``a`` and ``b`` are comparable byte for byte."""
    keys = ("machine", "numpy_cpu_features")
    return bool(a and b) and all(a.get(k) == b.get(k) for k in keys)


def total(hashes: dict[str, str]) -> str:
    """One hash of all the fingerprints (16 hex digits)."""
    return hashlib.sha256(json.dumps(hashes, sort_keys=True).encode()).hexdigest()[:16]


def compare(current: dict[str, str], reference: dict[str, str]) -> list[str]:
    """The configurations whose fingerprint differs from (or is missing in) the other."""
    names = sorted(set(current) | set(reference))
    return [n for n in names if current.get(n) != reference.get(n)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="store as the reference")
    parser.add_argument("--reference", type=Path, default=REFERENCE)
    args = parser.parse_args()
    current = fingerprints()
    print(f"{len(current)} fingerprints, total {total(current)}")
    if args.write:
        args.reference.parent.mkdir(parents=True, exist_ok=True)
        stored = json.loads(args.reference.read_text()) if args.reference.is_file() else {}
        stored.update({"total": total(current), "hashes": current, "host": host()})
        args.reference.write_text(json.dumps(stored, indent=1, sort_keys=True) + "\n")
        print(f"wrote {args.reference}")
        return 0
    stored = json.loads(args.reference.read_text())
    reference = stored["hashes"]
    if not same_host(stored.get("host"), host()):
        print(f"note: the reference was made on another kind of host ({stored.get('host')}); "
              f"this one: {host()}")
    changed = compare(current, reference)
    for name in changed:
        print(f"  changed: {name}: {reference.get(name)} -> {current.get(name)}")
    print("unchanged" if not changed else f"{len(changed)} changed")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
