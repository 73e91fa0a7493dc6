"""OmegaConf resolvers of socialzoo's configs, registered on ``import socialzoo``.

* ``${sz.scaled:COUNT,${scale}}``: ``COUNT * scale`` rounded, at least 1 (the study's
  ``scale`` knob, conf/experiment/study_*.yaml);
* ``${sz.jobs:CORES_PER_JOB}``: how many such jobs fit this machine's cores (at least 1);
* ``${sz.run_hash:KIND}``: the short hash of a run's setting that default run-directory names
  end with (:func:`socialzoo.utils.run_dirs.config_name_hash`).
"""

from __future__ import annotations

import os

from omegaconf import OmegaConf


def scaled(count: int, scale: float) -> int:
    """``count * scale`` rounded, at least 1."""
    if isinstance(scale, bool) or not isinstance(scale, int | float) or not scale > 0:
        raise ValueError(f"scale must be a number > 0, got {scale!r}")
    return max(1, round(int(count) * float(scale)))


def parallel_jobs(cores_per_job: int) -> int:
    """Jobs of ``cores_per_job`` cores that fit the cores this process may use."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return max(1, cores // max(1, int(cores_per_job)))


def register_resolvers() -> None:
    """Register ``sz.scaled``, ``sz.jobs`` and ``sz.run_hash`` with OmegaConf (idempotent)."""
    from socialzoo.utils.run_dirs import config_name_hash

    for name, fn in (("sz.scaled", scaled), ("sz.jobs", parallel_jobs),
                     ("sz.run_hash", config_name_hash)):
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, fn)
