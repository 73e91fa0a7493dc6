"""Launching what a plan leaves: the fewest Cartesian blocks covering the jobs still to
run, each as one ``train.py -m`` / ``evaluate.py -m`` multirun through the configured
launcher."""

from __future__ import annotations

import logging
import subprocess
import sys
from collections import defaultdict
from collections.abc import Sequence

from socialzoo.experiments.study.hydra_configs import blocks, script
from socialzoo.experiments.study.plan import Job, plan

log = logging.getLogger(__name__)


def cover(jobs: Sequence[Sequence[str]]) -> list[list[str]]:
    """The fewest-ish Cartesian blocks that cover exactly the given jobs (each a list of
    ``key=value`` overrides over the same keys, as :func:`expand` gives them); each block
    is one multirun's overrides (``key=v1,v2``)."""
    if not jobs:
        return []
    keys = [line.split("=", 1)[0] for line in jobs[0]]
    boxes: list[list[list[str]]] = []
    for job in jobs:
        parts = [line.split("=", 1) for line in job]
        if [k for k, _ in parts] != keys:
            raise ValueError(f"jobs over different keys: {keys} and {[k for k, _ in parts]}")
        boxes.append([[v] for _, v in parts])
    for axis in reversed(range(len(keys))):  # merge boxes equal but for one axis
        merged: dict[tuple, list[list[str]]] = {}
        for box in boxes:
            rest = tuple(tuple(v) for i, v in enumerate(box) if i != axis)
            if rest in merged:
                merged[rest][axis] += [v for v in box[axis] if v not in merged[rest][axis]]
            else:
                merged[rest] = [list(v) for v in box]
        boxes = list(merged.values())
    return [[f"{k}={','.join(v)}" for k, v in zip(keys, box, strict=True)] for box in boxes]


def _block_commands(block: str, jobs: Sequence[Job]) -> list[list[str]]:
    counts: dict[str, int] = defaultdict(int)
    for job in jobs:
        counts[job.status] += 1
    log.info("%s: %d jobs (%s)", block, len(jobs),
             ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    for job in jobs:
        if job.status == "no_checkpoint":
            log.warning("%s: skipping %s: checkpoint %s does not exist (train it first)",
                        block, job.run_dir, job.checkpoint)
        elif job.status == "conflict":
            log.warning("%s: skipping %s: it holds another setting (%s); delete it or point "
                        "the study elsewhere", block, job.run_dir, job.detail)
        elif job.status == "stale":
            log.warning("%s: skipping %s: its checkpoint %s is newer than its episodes; "
                        "delete the directory to test the new checkpoint", block,
                        job.run_dir, job.checkpoint)
    todo = [list(j.overrides) for j in jobs if j.status in ("todo", "partial")]
    return [[sys.executable, str(script(block)), "-m", *box] for box in cover(todo)]


def run(experiment: str, overrides: Sequence[str] = (), dry_run: bool = False,
        keep_going: bool = False) -> list[list[str]]:
    """Run an experiment (every block of ``study_test``), skipping completed jobs; returns
    the commands run (or, with ``dry_run``, that would run). Blocks are planned one at a
    time, so a setting shared by two blocks runs once."""
    executed = []
    failures = []
    for block in blocks(experiment, overrides):
        for cmd in _block_commands(block, plan(block, overrides)):
            executed.append(cmd)
            if dry_run:
                continue
            log.info("%s", " ".join(cmd[1:]))
            result = subprocess.run(cmd, check=False)
            if result.returncode != 0:
                message = f"{block}: {' '.join(cmd[1:])} exited with {result.returncode}"
                if not keep_going:
                    raise RuntimeError(message)
                log.error("%s", message)
                failures.append(message)
    if failures:
        raise RuntimeError(f"{len(failures)} multirun(s) failed:\n" + "\n".join(failures))
    return executed
