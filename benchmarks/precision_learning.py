"""Does training in bfloat16 learn what float32 learns? (``train.py +train.precision=bfloat16``)

Each trained SARL policy given (float32 runs and a bfloat16 run of the same setting) plays
the same greedy episodes in its training env (the final evaluation's protocol: the trained
run's env, the look-ahead querying the crowd's model, episodes seeded as seed 0's test
episodes, ``episode_seed(0, "test", k)``, k < ``--episodes``). Per policy it reports the
success rate with a Wilson 95 % interval, the mean discounted return and the time to goal
with Student-t 95 % intervals, and its run's validation curve (``validation.csv``). The
verdict, per float32 run: the bfloat16 policy's success and return lie within that run's
intervals (the issue's test of equal learning), and the paired return difference over the
same episodes with its interval.

    python benchmarks/precision_learning.py --float32 A/best.pt [B/best.pt ...]
        --bfloat16 C/checkpoints/best.pt [--episodes 500] [--json PATH]

Writes JSON (atomically) with the load average.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
from pathlib import Path

import numpy as np
import torch

from socialzoo.envs import EnvConfig
from socialzoo.experiments.plots import mean_band
from socialzoo.networks.checkpoint import load_checkpoint, network_from_checkpoint
from socialzoo.rl.collector import EpisodeCollector
from socialzoo.rl.episodes import episode_seed
from socialzoo.utils.io import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
METRICS = ("success", "return", "time_to_goal")
SETTING_KEYS = ("scenario", "human_model", "n_humans", "robot_visible", "human_dt")


def validation_curve(checkpoint: Path) -> list[dict[str, float]]:
    """The run's ``validation.csv`` (beside a shipped ``best.pt``, or in the run directory
    above ``checkpoints/``); [] when neither exists."""
    for folder in (checkpoint.parent, checkpoint.parent.parent):
        path = folder / "validation.csv"
        if path.is_file():
            with path.open(newline="") as handle:
                return [{k: float(v) for k, v in row.items() if v != ""}
                        for row in csv.DictReader(handle)]
    return []


def check_comparable(infos: list[dict], precisions: list[str]) -> None:
    """ValueError naming a checkpoint of another precision than given for it, or of
    another training setting (policy, scenario, crowd model, humans) than the first."""
    for info, wanted in zip(infos, precisions, strict=True):
        if info["precision"] != wanted:
            raise ValueError(f"{info['checkpoint']} was trained in {info['precision']}, "
                             f"given as {wanted}")
        if info["setting"] != infos[0]["setting"]:
            raise ValueError(f"{info['checkpoint']} is of {info['setting']}, "
                             f"{infos[0]['checkpoint']} of {infos[0]['setting']}: compare "
                             f"runs of one training setting")


def describe(checkpoint: Path, data: dict) -> dict:
    """A checkpoint's training precision, episode and training setting (``data``: its
    loaded contents)."""
    precision = ((data.get("config") or {}).get("train") or {}).get("precision", "float32")
    setting = {k: data["env"].get(k) for k in SETTING_KEYS} | {"policy": data.get("policy")}
    return {"checkpoint": str(checkpoint), "precision": precision,
            "episode": int(data["episode"]), "setting": setting}


def play(data: dict, seeds: list[int]) -> dict[str, np.ndarray]:
    """Per-episode success (0/1), discounted return and time to goal (successes only, s)
    of a loaded checkpoint's greedy episodes in its training env."""
    collector = EpisodeCollector(EnvConfig.from_kwargs(**data["env"]),
                                 network_from_checkpoint(data).eval(), seed=0,
                                 predictor="model")
    rows = collector.validate(seeds)
    success = [r["outcome"] == "success" for r in rows]
    return {"success": np.array(success, dtype=np.float64),
            "return": np.array([r["return"] for r in rows], dtype=np.float64),
            "time_to_goal": np.array([r["time_to_goal"] for r, s in zip(rows, success,
                                                                       strict=True) if s])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--float32", type=Path, nargs="+", required=True,
                        help="best.pt of float32 runs (the reference)")
    parser.add_argument("--bfloat16", type=Path, required=True,
                        help="best.pt of the bfloat16 run of the same setting")
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--json", type=Path,
                        default=ROOT / "benchmarks/results/precision_learning.json")
    args = parser.parse_args()
    if args.episodes < 2:
        parser.error(f"--episodes must be >= 2, got {args.episodes}")
    torch.set_num_threads(1)
    load = os.getloadavg()
    seeds = [episode_seed(0, "test", k) for k in range(args.episodes)]
    paths = [*args.float32, args.bfloat16]
    loaded = [load_checkpoint(path) for path in paths]
    infos = [describe(path, data) for path, data in zip(paths, loaded, strict=True)]
    check_comparable(infos, ["float32"] * len(args.float32) + ["bfloat16"])
    policies, returns = [], {}
    for path, info, data in zip(paths, infos, loaded, strict=True):
        values = play(data, seeds)
        returns[str(path)] = values["return"]
        row = {**info, "validation": validation_curve(path)}
        for metric in METRICS:
            mean, low, high = mean_band(values[metric], metric)
            row[metric] = {"mean": mean, "low": low, "high": high,
                           "count": int(values[metric].size)}
        policies.append(row)
        print(f"{path}: {info['precision']}, success {row['success']['mean']:.3f} "
              f"[{row['success']['low']:.3f}, {row['success']['high']:.3f}], return "
              f"{row['return']['mean']:.4f} [{row['return']['low']:.4f}, "
              f"{row['return']['high']:.4f}]", flush=True)
    bf16 = policies[-1]
    verdicts = []
    for ref in policies[:-1]:
        within = {m: ref[m]["low"] <= bf16[m]["mean"] <= ref[m]["high"]
                  for m in ("success", "return")}
        diff = returns[bf16["checkpoint"]] - returns[ref["checkpoint"]]
        mean, low, high = mean_band(diff, "return")
        verdicts.append({"reference": ref["checkpoint"], "within": within,
                         "equal_learning": all(within.values()),
                         "paired_return_difference": {"mean": mean, "low": low, "high": high}})
        print(f"against {ref['checkpoint']}: within its intervals {within}; paired return "
              f"difference {mean:+.4f} [{low:+.4f}, {high:+.4f}]")
    payload = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                           "torch": torch.__version__, "torch_threads": 1,
                           "load_average": load},
               "episodes": args.episodes, "seeds": "episode_seed(0, 'test', k)",
               "policies": policies, "verdicts": verdicts}
    atomic_write_text(args.json, json.dumps(payload, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
