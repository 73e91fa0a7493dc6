"""Every run behind docs/realism.md: leave-one-scene-out calibrations (each scoring its
left-out scene with the defaults and the fit), the all-scene fits shipped as
conf/human_model/<model>_ethucy.yaml, the baselines and, with ``--scene-mode``, the models
with everyone simulated.

    python benchmarks/realism_runs.py --data DIR --out /tmp/realism
    python -m socialzoo.realism report --results /tmp/realism --out docs/realism.md

Each run is one ``python -m socialzoo.realism`` command writing one JSON file into
``--out``; runs whose file exists are skipped (the script resumes). ``--jobs`` runs go
in parallel (each one single-threaded).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from socialzoo.realism.data import TEST_SCENES

MODELS = ("sfm", "hsfm", "orca")
BASELINES = ("constant_velocity", "straight_line", "replay")
#: Objective evaluations per fit (13 to 15 per fitted parameter).
BUDGETS = {"sfm": 55, "hsfm": 65, "orca": 45}


#: Parameters the realism runs hold fixed: ORCA walks at the agent's own preferred speed
#: v0, as the force models do (the spec default, "unit", caps it at 1 m/s).
FIXED = {"sfm": (), "hsfm": (), "orca": ("pref_speed=v_max",)}


def commands(data: str, out: Path, windows_per_scene: int, seed: int,
             scene_mode: bool = False) -> list[tuple[Path, list[str]]]:
    """(output file, command) of every run, the calibrations first. The models' default
    scores are the fits' test-scene evaluations (each fold scores its left-out scene with
    the defaults and with the fit)."""
    cli = [sys.executable, "-m", "socialzoo.realism"]
    runs = []
    for model in MODELS:
        for scene in TEST_SCENES + ("none",):
            name = "all" if scene == "none" else scene
            target = out / f"fit_{model}_{name}.json"
            cmd = cli + ["calibrate", "--data", data, "--model", model, "--test-scene", scene,
                         "--budget", str(BUDGETS[model]),
                         "--windows-per-scene", str(windows_per_scene), "--seed", str(seed),
                         "--out", str(target)]
            if FIXED[model]:
                cmd += ["--set", *FIXED[model]]
            if scene == "none":
                cmd += ["--config", str(out / f"{model}_ethucy.yaml")]
            runs.append((target, cmd))
    for model in BASELINES:
        target = out / f"eval_{model}.json"
        runs.append((target, cli + ["evaluate", "--data", data, "--model", model,
                                    "--out", str(target)]))
    if scene_mode:
        for model in MODELS:
            target = out / f"scene_{model}.json"
            runs.append((target, cli + ["evaluate", "--data", data, "--model", model,
                                        "--mode", "scene", "--set", *FIXED[model],
                                        "--out", str(target)]))
    return runs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--windows-per-scene", type=int, default=120)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--scene-mode", action="store_true",
                        help="also evaluate the models with everyone simulated")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    todo = [(t, c) for t, c in commands(args.data, out, args.windows_per_scene, args.seed,
                                         args.scene_mode)
            if not t.exists()]
    fits = [r for r in todo if r[0].name.startswith("fit_")]
    rest = [r for r in todo if not r[0].name.startswith("fit_")]

    def run(item: tuple[Path, list[str]]) -> int:
        target, cmd = item
        with open(target.with_suffix(".log"), "w") as log:
            code = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
        print(f"{'ok' if code == 0 else f'FAILED ({code})'}: {target.name}", flush=True)
        return code

    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        codes = list(pool.map(run, fits))
        codes += list(pool.map(run, rest))
    return int(any(codes))


if __name__ == "__main__":
    sys.exit(main())
