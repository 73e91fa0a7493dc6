"""Crowd-simulator speed: substeps per second for every registered motion model.

For each model and N in {5, 15, 25, 50, 100} humans on a circle-crossing init, one
crowd is advanced in chunks of 25 substeps (one 0.25 s robot step at dt = 0.01 s), after
a JIT warm-up; then B = 64 independent crowds of N = 5 are advanced together, on one
thread and on two (``socialzoo.sim.set_sim_threads``). Each cell reports the best of
``--repeats`` runs, since other work on the machine only ever slows a run down.
Prints a table and writes ``benchmarks/results/sim_speed.json``.

    python benchmarks/sim_speed.py [--seconds 1.0] [--models sfm hsfm] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from socialzoo.sim import MODELS, CrowdState, make_model, pack_obstacles, set_sim_threads

SIZES = (5, 15, 25, 50, 100)
DT = 0.01
CHUNK = 25


def circle_crossing_init(n: int, batch: int = 1, radius: float = 7.0, seed: int = 0) -> dict:
    """N agents evenly spread on a circle (with a little jitter) heading to the opposite side."""
    rng = np.random.default_rng(seed)
    angles = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.05, 0.05, (batch, n))
    ring = radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    return {
        "position": ring,
        "velocity": np.zeros((batch, n, 2)),
        "goal": -ring,
        "radius": np.full((batch, n), 0.3),
        "v_max": np.ones((batch, n)),
    }


def substeps_per_second(model_name: str, n: int, batch: int, seconds: float,
                        params: dict | None = None) -> float:
    """Measured substeps per wall second for a fresh circle-crossing crowd (after warm-up)."""
    model = make_model(model_name, params)
    obstacles = pack_obstacles(None)

    def fresh() -> CrowdState:
        state = CrowdState.from_init(circle_crossing_init(n, batch))
        model.prepare(state)
        return state

    state = fresh()
    model.advance(state, CHUNK, DT, obstacles)  # JIT warm-up
    state = fresh()
    done = 0
    since_reset = 0
    start = time.perf_counter()
    elapsed = 0.0
    while elapsed < seconds:
        if since_reset * DT >= 20.0:  # keep the crowd in its interesting phase
            state = fresh()
            since_reset = 0
        model.advance(state, CHUNK, DT, obstacles)
        done += CHUNK
        since_reset += CHUNK
        elapsed = time.perf_counter() - start
    return done / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="timing per cell (s)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="split each cell's time into this many runs, report the best")
    parser.add_argument("--models", nargs="*", default=sorted(MODELS))
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "sim_speed.json"))
    args = parser.parse_args()

    rows = []
    print(f"{'model':<15}{'N':>5}{'B':>5}{'thr':>4}{'substeps/s':>14}{'us/substep':>12}"
          f"{'sim s/wall s':>14}{'agent-substeps/s':>18}")
    for name in args.models:
        cells = [(n, 1, 1) for n in SIZES] + [(5, 64, 1), (5, 64, 2)]
        for n, batch, threads in cells:
            set_sim_threads(threads)
            rate = max(substeps_per_second(name, n, batch, args.seconds / args.repeats)
                       for _ in range(args.repeats))
            row = {
                "model": name, "n_agents": n, "batch": batch, "threads": threads,
                "substeps_per_s": rate,
                "us_per_substep": 1e6 / rate, "sim_seconds_per_wall_second": rate * DT,
                "agent_substeps_per_s": rate * n * batch,
            }
            rows.append(row)
            print(f"{name:<15}{n:>5}{batch:>5}{threads:>4}{rate:>14,.0f}{1e6 / rate:>12.2f}"
                  f"{rate * DT:>14,.1f}{rate * n * batch:>18,.0f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "dt": DT, "chunk_substeps": CHUNK, "load_average": os.getloadavg(),
            "statistic": f"best of {args.repeats} runs"}
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps({"meta": meta, "results": rows}, indent=2))
    tmp.replace(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
