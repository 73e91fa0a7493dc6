"""Environment speed: robot steps per second through the PettingZoo ParallelEnv.

For every registered motion model x scenario (CC, PT) x N in {5, 15, 25} humans, the
robot takes uniformly random actions from its action space and the crowd is scripted;
only ``step`` calls are timed (resets are not). Each step is paired with the raw
simulator, ``model.advance(state, 25, 0.01, obstacles, robot=...)``, run on a copy of the
same crowd and robot it started from, i.e. the very substeps that step ran, timed right
beside it; so the ratio column is the cost the env adds on top of the simulation, and load
on a shared machine slows both sides alike.

Then the batched torchrl form (:class:`socialzoo.envs.torchrl_env.SocialNavBatchEnv`,
B = 64 CC episodes of N = 5, auto-reset through ``step_and_maybe_reset``) per model.

Issue targets: at N = 25 a robot step costs <= 1.3 x its raw substeps; at N = 5 a robot
step takes <= 100 us; batched B = 64, N = 5: >= 20,000 robot steps/s. Prints a table and
writes ``benchmarks/results/env_speed.json`` (atomically). Every cell is timed ``--repeats``
times and the quietest repeat (least env time) is kept, with its ratio: other load only
ever slows a timing down, and it slows the env's Python bookkeeping more than the compiled
substeps. The median ratio over the repeats goes to the JSON too.
``--profile`` adds a cProfile of N = 5 and N = 25 ParallelEnv steps.

    python benchmarks/env_speed.py [--seconds 0.5] [--repeats 3] [--models sfm hsfm]
        [--scenarios cc pt] [--sizes 5 15 25] [--no-batched] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import time
from pathlib import Path

import numpy as np
import torch

import socialzoo
from socialzoo.envs.torchrl_env import SocialNavBatchEnv
from socialzoo.sim import MODELS, RobotState

SCENARIOS = ("cc", "pt")
SIZES = (5, 15, 25)
MODEL_ORDER = ("sfm", "hsfm", "hsfm_original", "orca")
RATIO_TARGET = 1.3  # robot step / raw substeps at N = 25
STEP_TARGET_US = 100.0  # robot step at N = 5
BATCHED_TARGET = 20_000.0  # robot steps/s, B = 64, N = 5


def make_env(model: str, scenario: str, n: int):
    return socialzoo.parallel_env(scenario=scenario, human_model=model, n_humans=n)


def random_actions(count: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (count, 2)).astype(np.float32)


def paired_step_seconds(model: str, scenario: str, n: int, seconds: float
                        ) -> tuple[float, float, int]:
    """Mean wall time (s) of one ParallelEnv.step with random robot actions, mean wall
    time (s) of the raw simulator running the very substeps of those steps, and the
    number of episodes it took.

    Before every env step the crowd and robot are copied; after it, the raw simulator
    (``model.advance``) advances the copy by the step's substeps with the velocity the
    robot held, so both timings cover the same states and run side by side under the same
    machine load. The two alternate in order (env first, then raw first) so neither gains
    from the other's warm caches. Only those two calls are timed.
    """
    env = make_env(model, scenario, n)
    core, cfg = env.core, env.config
    sim, actions = core.model, random_actions(4096)
    env.reset(seed=0)
    for k in range(5):  # JIT / cache warm-up
        env.step({"robot": actions[k]})
    env.reset(seed=1)
    env_spent = raw_spent = 0.0
    steps, episodes = 0, 1
    while env_spent < seconds:
        state, r = core.state.copy(), core.robot
        robot = RobotState(r.position.copy(), r.velocity.copy(), r.radius.copy(),
                           r.visible.copy())
        action = {"robot": actions[steps % len(actions)]}
        obstacles = core.obstacles[0]
        raw_first = steps % 2 == 1
        if raw_first:  # the robot's velocity this step, as the env will compute it
            robot.velocity[0] = _held_velocity(action["robot"], cfg.robot_v_max)
            raw_spent += _timed(sim.advance, state, cfg.substeps, cfg.human_dt, obstacles,
                                robot=robot)
        env_spent += _timed(env.step, action)
        if not raw_first:
            robot.velocity[:] = core.robot.velocity
            raw_spent += _timed(sim.advance, state, cfg.substeps, cfg.human_dt, obstacles,
                                robot=robot)
        steps += 1
        if not env.agents:
            env.reset()
            episodes += 1
    return env_spent / steps, raw_spent / steps, episodes


def _held_velocity(action: np.ndarray, v_max: float) -> np.ndarray:
    """The velocity (m/s) a holonomic robot holds for ``action``: its norm clipped."""
    velocity = action.astype(np.float64)
    speed = float(np.hypot(*velocity))
    return velocity * (v_max / speed) if speed > v_max else velocity


def _timed(fn, *args, **kwargs) -> float:
    """Wall time (s) of one call."""
    start = time.perf_counter()
    fn(*args, **kwargs)
    return time.perf_counter() - start


def batched_steps_per_second(model: str, batch: int, n: int, seconds: float) -> float:
    """Robot steps per second (B x env steps) of the batched torchrl env, CC crowds."""
    env = SocialNavBatchEnv(batch_size=batch, seed=0, scenario="cc", human_model=model,
                            n_humans=n)
    gen = torch.Generator().manual_seed(0)
    actions = torch.rand((64, batch, 2), generator=gen) * 2.0 - 1.0
    td = env.reset()
    for k in range(3):  # warm-up
        td.set("action", actions[k])
        _, td = env.step_and_maybe_reset(td)
    steps, k = 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        td.set("action", actions[k % len(actions)])
        _, td = env.step_and_maybe_reset(td)
        steps += 1
        k += 1
    return steps * batch / (time.perf_counter() - start)


def profile_steps(model: str, scenario: str, n: int, steps: int = 2000, top: int = 18) -> str:
    """cProfile of ``steps`` env steps (tottime order) as text."""
    env = make_env(model, scenario, n)
    actions = random_actions(steps)
    env.reset(seed=0)
    env.step({"robot": actions[0]})
    env.reset(seed=1)
    profiler = cProfile.Profile()
    profiler.enable()
    for k in range(steps):
        env.step({"robot": actions[k]})
        if not env.agents:
            env.reset()
    profiler.disable()
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(top)
    return out.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=0.5, help="timing per cell (s)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="timings per cell, the best one is kept")
    parser.add_argument("--models", nargs="*",
                        default=[m for m in MODEL_ORDER if m in MODELS]
                        + sorted(set(MODELS) - set(MODEL_ORDER)))
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--sizes", nargs="*", type=int, default=list(SIZES),
                        help="crowd sizes N")
    parser.add_argument("--no-batched", action="store_true",
                        help="skip the batched torchrl timings")
    parser.add_argument("--profile", action="store_true",
                        help="also cProfile N=5 and N=25 steps of the first model on CC")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "env_speed.json"))
    args = parser.parse_args()

    header = (f"{'model':<15}{'scen':<6}{'N':>4}{'steps/s':>10}{'us/step':>10}"
              f"{'raw us':>9}{'ratio':>8}{'median':>8}{'episodes':>10}  target")
    print(header)
    print("-" * len(header))
    rows = []
    for model in args.models:
        for scenario in args.scenarios:
            for n in args.sizes:
                timings = [paired_step_seconds(model, scenario, n, args.seconds)
                           for _ in range(args.repeats)]
                step_s, raw_s, episodes = min(timings)  # the quietest repeat
                ratio = step_s / raw_s
                ratio_median = float(np.median([env_s / raw for env_s, raw, _ in timings]))
                target = ""
                if n == 25:
                    target = f"ratio<={RATIO_TARGET}: {'ok' if ratio <= RATIO_TARGET else 'MISS'}"
                elif n == 5:
                    ok = step_s * 1e6 <= STEP_TARGET_US
                    target = f"<={STEP_TARGET_US:g} us: {'ok' if ok else 'MISS'}"
                rows.append({
                    "model": model, "scenario": scenario, "n_humans": n,
                    "robot_steps_per_s": 1.0 / step_s, "us_per_robot_step": step_s * 1e6,
                    "raw_substeps_us_per_robot_step": raw_s * 1e6, "ratio": ratio,
                    "ratio_median_of_repeats": ratio_median,
                    "episodes": episodes, "target": target,
                })
                print(f"{model:<15}{scenario:<6}{n:>4}{1.0 / step_s:>10,.0f}{step_s * 1e6:>10.1f}"
                      f"{raw_s * 1e6:>9.1f}{ratio:>8.2f}{ratio_median:>8.2f}{episodes:>10}"
                      f"  {target}", flush=True)

    print(f"\n{'batched (torchrl)':<15}{'B':>6}{'N':>4}{'robot steps/s':>15}  target")
    batched = []
    for model in [] if args.no_batched else args.models:
        rate = max(batched_steps_per_second(model, 64, 5, args.seconds)
                   for _ in range(args.repeats))
        ok = "ok" if rate >= BATCHED_TARGET else "MISS"
        batched.append({"model": model, "scenario": "cc", "batch": 64, "n_humans": 5,
                        "robot_steps_per_s": rate, "target": f">={BATCHED_TARGET:,.0f}: {ok}"})
        print(f"{model:<15}{64:>6}{5:>4}{rate:>15,.0f}  >={BATCHED_TARGET:,.0f}: {ok}",
              flush=True)

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    probe = make_env(args.models[0], "cc", 5).config if args.models else None
    meta = {
        "machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
        "python": platform.python_version(), "seconds_per_cell": args.seconds,
        "repeats_per_cell": args.repeats,
        "robot_step": probe.robot_step if probe else None,
        "human_dt": probe.human_dt if probe else None,
        "substeps_per_robot_step": probe.substeps if probe else None,
        "targets": {"ratio_at_n25": RATIO_TARGET, "us_per_step_at_n5": STEP_TARGET_US,
                    "batched_b64_n5_steps_per_s": BATCHED_TARGET},
    }
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps({"meta": meta, "results": rows, "batched": batched}, indent=2))
    tmp.replace(out)
    print(f"wrote {out}")

    if args.profile and args.models:
        for n in (5, 25):
            print(f"\n=== cProfile: {args.models[0]}, cc, N={n}, 2000 steps ===")
            print(profile_steps(args.models[0], "cc", n))


if __name__ == "__main__":
    main()
