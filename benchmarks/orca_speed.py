"""ORCA speed: our numba port against RVO2 (pyrvo) driven as the reference drives it.

Crowds as in ``sim_speed.py``: N in {5, 15, 25, 50, 100} humans evenly spread on a
circle of radius 7 m (small angular jitter; from N = 74 on neighbours start overlapping)
heading to the opposite side, one crowd; then B = 64 crowds of N = 5. Each cell advances
in chunks of 25 substeps (one 0.25 s robot step at dt = 0.01 s) after a JIT warm-up,
restarting the crowd every 20 simulated seconds, for ``--seconds`` of wall time.

Rows:
  * ``numba``: ``backend="numba"`` (the default; B >= 8 crowds split over the numba
    threads, ``threads`` says how many were available; ``numba-1thread`` forces one);
  * ``rvo2``: ``backend="rvo2"`` (pyrvo driven from Python: preferred velocities set,
    ``do_step``, positions and velocities read back, every substep);
  * ``pyrvo-do_step``: pyrvo's bare ``do_step`` alone (preferred velocities set once),
    the compiled library's own speed, for scale.

Targets (issue 3): N = 25, one crowd: >= 20,000 substeps/s; B = 64 x N = 5: >= 2 million
agent-substeps/s. Prints a table and writes ``benchmarks/results/orca_speed.json``.

    python benchmarks/orca_speed.py [--seconds 1.0] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numba
import numpy as np

from socialzoo.sim import CrowdState, make_model, pack_obstacles

SIZES = (5, 15, 25, 50, 100)
CELLS = [(n, 1) for n in SIZES] + [(5, 64)]
DT = 0.01
CHUNK = 25
RESTART_S = 20.0
TARGETS = {(25, 1): ("substeps_per_s", 20_000.0), (5, 64): ("agent_substeps_per_s", 2e6)}


def circle_crossing_init(n: int, batch: int = 1, radius: float = 7.0, seed: int = 0) -> dict:
    """N agents evenly spread on a circle (angular jitter) heading to the opposite side."""
    rng = np.random.default_rng(seed)
    angles = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.05, 0.05, (batch, n))
    ring = radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    return {"position": ring, "velocity": np.zeros((batch, n, 2)), "goal": -ring,
            "radius": np.full((batch, n), 0.3), "v_max": np.ones((batch, n))}


def model_rate(backend: str, n: int, batch: int, seconds: float) -> float:
    """Substeps per wall second of ``OrcaModel.advance`` in 25-substep chunks."""
    model = make_model("orca", {"backend": backend})
    obstacles = pack_obstacles(None)

    def fresh() -> CrowdState:
        state = CrowdState.from_init(circle_crossing_init(n, batch))
        model.prepare(state)
        return state

    model.advance(fresh(), CHUNK, DT, obstacles)  # JIT warm-up
    state = fresh()
    done = since_reset = 0
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds or done == 0:
        if since_reset * DT >= RESTART_S:
            state = fresh()
            since_reset = 0
        model.advance(state, CHUNK, DT, obstacles)
        done += CHUNK
        since_reset += CHUNK
    return done / elapsed


def bare_do_step_rate(n: int, batch: int, seconds: float) -> float:
    """Substeps per wall second of pyrvo's ``do_step`` alone (one simulator per crowd)."""
    import pyrvo

    def fresh() -> list:
        init = circle_crossing_init(n, batch)
        sims = []
        for b in range(batch):
            sim = pyrvo.RVOSimulator(DT, 10.0, 10, 5.0, 5.0, 0.31, 1.0)
            for p, g in zip(init["position"][b], init["goal"][b], strict=True):
                k = sim.add_agent(tuple(p), 10.0, 10, 5.0, 5.0, 0.31, 1.0, (0.0, 0.0))
                to_goal = (g - p) / np.linalg.norm(g - p)
                sim.set_agent_pref_velocity(k, tuple(to_goal))
            sim.process_obstacles()
            sims.append(sim)
        return sims

    sims = fresh()
    done = since_reset = 0
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds or done == 0:
        if since_reset * DT >= RESTART_S:
            sims = fresh()
            since_reset = 0
        for _ in range(CHUNK):
            for sim in sims:
                sim.do_step()
        done += CHUNK
        since_reset += CHUNK
    return done / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="timing per cell (s)")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"
                                             / "orca_speed.json"))
    args = parser.parse_args()
    threads = numba.get_num_threads()
    try:
        import pyrvo  # noqa: F401

        have_pyrvo = True
    except ImportError:
        have_pyrvo = False

    rows = []
    print(f"{'implementation':<16}{'N':>5}{'B':>5}{'threads':>8}{'substeps/s':>13}"
          f"{'agent-substeps/s':>18}{'target':>10}")

    def record(impl: str, n: int, batch: int, n_threads: int, rate: float) -> None:
        row = {"implementation": impl, "n_agents": n, "batch": batch, "threads": n_threads,
               "substeps_per_s": rate, "agent_substeps_per_s": rate * n * batch}
        mark = ""
        if impl.startswith("numba") and (n, batch) in TARGETS:
            key, goal = TARGETS[(n, batch)]
            row["target"] = {key: goal, "met": row[key] >= goal}
            mark = "met" if row[key] >= goal else "MISSED"
        rows.append(row)
        print(f"{impl:<16}{n:>5}{batch:>5}{n_threads:>8}{rate:>13,.0f}"
              f"{rate * n * batch:>18,.0f}{mark:>10}", flush=True)

    for n, batch in CELLS:
        record("numba", n, batch, threads, model_rate("numba", n, batch, args.seconds))
        if batch > 1 and threads > 1:
            numba.set_num_threads(1)
            try:
                record("numba-1thread", n, batch, 1,
                       model_rate("numba", n, batch, args.seconds))
            finally:
                numba.set_num_threads(threads)
        if have_pyrvo:
            record("rvo2", n, batch, 1, model_rate("rvo2", n, batch, args.seconds))
            record("pyrvo-do_step", n, batch, 1, bare_do_step_rate(n, batch, args.seconds))

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "numba_threads": threads, "dt": DT, "chunk_substeps": CHUNK,
            "seconds_per_cell": args.seconds,
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps({"meta": meta, "results": rows}, indent=2))
    tmp.replace(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
