"""Speed of the realism protocol: one full evaluation of a model on every window of every
ETH/UCY scene (replayed neighbours, 0.01 s substeps, all windows of a recording one batch).

Per recording: windows, wall and CPU seconds of ``predict`` (after a JIT warm-up on a
few windows), windows per CPU second. Prints a table; ``--out`` writes JSON.

    python benchmarks/realism_speed.py --data DIR --model sfm hsfm orca
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from socialzoo.realism.data import load_scenes
from socialzoo.realism.protocol import make_windows, predict


def time_model(model: str, scenes: dict) -> dict:
    """Wall and CPU seconds of predicting every window of ``scenes`` with ``model``."""
    first = make_windows(next(iter(scenes.values()))[0])
    predict(model, first.subset(slice(0, 4)))  # JIT warm-up (numba cache)
    rows = []
    for scene, recordings in scenes.items():
        for rec in recordings:
            windows = make_windows(rec)
            wall, cpu = time.perf_counter(), time.process_time()
            predict(model, windows)
            rows.append({"scene": scene, "recording": rec.name, "windows": len(windows),
                         "wall_s": time.perf_counter() - wall,
                         "cpu_s": time.process_time() - cpu})
    total = {k: sum(r[k] for r in rows) for k in ("windows", "wall_s", "cpu_s")}
    return {"model": model, "recordings": rows, "total": total}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--model", nargs="+", default=["sfm", "hsfm", "orca"])
    parser.add_argument("--out", help="write the timings as JSON here")
    args = parser.parse_args()
    scenes = load_scenes(args.data)
    results = {"machine": platform.processor() or platform.machine(), "models": []}
    print(f"{'model':<20}{'windows':>9}{'wall s':>9}{'CPU s':>9}{'windows/CPU s':>15}")
    for model in args.model:
        res = time_model(model, scenes)
        t = res["total"]
        print(f"{model:<20}{t['windows']:>9d}{t['wall_s']:>9.1f}{t['cpu_s']:>9.1f}"
              f"{t['windows'] / t['cpu_s']:>15.0f}")
        results["models"].append(res)
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
