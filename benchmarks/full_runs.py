"""Where a finished training run's wall time went: its optimizer batches against the rest.

A value-based run (CADRL, SARL) records the seconds of its phases in ``summary.json``
(``timings_s``: imitation collection and training, and per RL episode the wait for the
collector, the optimizer batches and the rest) and of its last session start to end. A run
trained in one session is timed end to end (its final evaluation included); a resumed
run's total is its phases summed. Its batches are timed inside the run, on
the host as it was then, so the ratio of the whole run to its batches says how well the
pipeline hides everything else (collection, validation rounds, checkpoints, imitation)
behind the batches, whatever the host's speed: the compute-floor issue asks for a full run
within 1.15x its batches.

    python benchmarks/full_runs.py RUN_DIR... [--note RUN=TEXT ...]
        [--json docs/performance/full_runs.json]

RUN_DIR is a finished ``train.py`` run (``summary.json``, ``config.yaml``); ``--note`` says
what ran beside a run (its name is the run directory's). An existing JSON is updated: its
runs not named keep their entry.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

from socialzoo.utils.io import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
PHASES = ("il_collect", "il_train", "rl_wait", "rl_update", "rl_other")


def run_entry(run_dir: Path) -> dict:
    """A finished value-based run's phases (min), batches and ratios; ValueError naming the
    run when it is not one (no summary, unfinished, or an actor-critic run without the
    phases)."""
    summary_path = run_dir / "summary.json"
    if not summary_path.is_file():
        raise ValueError(f"{run_dir}: no summary.json (not a finished train.py run)")
    summary = json.loads(summary_path.read_text())
    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    timings = summary.get("timings_s") or {}
    missing = [p for p in PHASES if p not in timings]
    if missing:
        raise ValueError(f"{run_dir}: summary.json's timings_s lacks {missing} "
                         "(only value-based runs record them)")
    train = config["train"]
    if summary.get("episodes") != train["episodes"]:
        raise ValueError(f"{run_dir}: {summary.get('episodes')} of {train['episodes']} RL "
                         "episodes done")
    batches = int(train["episodes"]) * int(train["batches_per_episode"])
    phases = {p: float(timings[p]) for p in PHASES}
    # one segment: the session's own total (start to summary: the final evaluation too) is
    # at least the phases; a resumed run's last session holds only part of them
    session = float(timings.get("total_this_session") or 0.0)
    one_segment = session >= sum(phases.values())
    total = session if one_segment else sum(phases.values())
    rl = phases["rl_wait"] + phases["rl_update"] + phases["rl_other"]
    identity_path = run_dir / "identity.json"
    code = json.loads(identity_path.read_text()).get("code_version", "") \
        if identity_path.is_file() else ""
    return {"policy": summary.get("policy"), "code_version": code,
            "episodes": int(train["episodes"]), "batches": batches,
            "minutes": {p: round(v / 60, 2) for p, v in phases.items()},
            "total_min": round(total / 60, 2), "one_segment": one_segment,
            "ms_per_batch": round(1000 * phases["rl_update"] / batches, 4),
            "run_over_batches": round(total / phases["rl_update"], 4),
            "rl_over_batches": round(rl / phases["rl_update"], 4),
            "cpu_steal_fraction_last_segment":
                timings.get("cpu_steal_fraction_this_session")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished train.py run directories")
    parser.add_argument("--note", action="append", default=[], metavar="RUN=TEXT",
                        help="what ran beside the run RUN (its directory's name)")
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/full_runs.json")
    args = parser.parse_args(argv)
    notes = {}
    for item in args.note:
        name, sep, text = item.partition("=")
        if not sep or not text:
            parser.error(f"--note wants RUN=TEXT, got {item!r}")
        notes[name] = text
    unknown = set(notes) - {r.name for r in args.runs}
    if unknown:
        parser.error(f"--note names runs not given: {sorted(unknown)}")
    payload = json.loads(args.json.read_text()) if args.json.is_file() else {}
    runs = payload.get("runs", {})
    for run_dir in args.runs:
        try:
            entry = run_entry(run_dir)
        except ValueError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        if run_dir.name in notes:
            entry["beside"] = notes[run_dir.name]
        elif "beside" in runs.get(run_dir.name, {}):
            entry["beside"] = runs[run_dir.name]["beside"]
        runs[run_dir.name] = entry
        print(f"{run_dir.name}: {entry['total_min']:.1f} min, batches "
              f"{entry['minutes']['rl_update']:.1f} min ({entry['ms_per_batch']:.2f} ms each), "
              f"run / batches {entry['run_over_batches']:.3f}")
    payload = {"benchmark": "full_runs", "runs": dict(sorted(runs.items()))}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.json, json.dumps(payload, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
