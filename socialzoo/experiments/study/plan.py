"""What each job of an experiment is and where it stands: its config, run directory and
state (missing, partial, complete, conflicting), and the plan with its predicted time."""

from __future__ import annotations

import contextlib
import functools
import json
import logging
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from socialzoo.experiments.study.hydra_configs import (
    CONF_DIR,
    _compose,
    _hydra,
    _parser,
    blocks,
    expand,
    primary_config,
)
from socialzoo.experiments.study_time import (
    JobCost,
)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Job:
    """One job of a study sweep and the state of its run directory.

    ``status``: ``done`` (complete: its summary states this job's identity hash and enough
    rows), ``partial`` (resumable), ``todo`` (not started), ``no_checkpoint`` (a test of a
    policy not trained yet), ``conflict`` (the directory holds another setting,
    :mod:`socialzoo.utils.run_dirs`: not run, which would mix two settings; ``detail`` names
    the differing fields) or ``stale`` (a test, written before identity records, whose
    checkpoint is newer than its episodes; delete the run directory to test the new one).
    ``done`` / ``total``: episodes (train) or trials (test) finished and wanted.
    """

    experiment: str
    overrides: tuple[str, ...]
    run_dir: Path
    status: str
    done: int
    total: int
    checkpoint: str | None = None
    detail: str = ""
    policy: str = ""
    n_humans: int = 0
    parallel: int = 1  # the block's jobs at once (study.jobs)

    def cost(self) -> JobCost:
        """What the job has left, for :func:`socialzoo.experiments.study_time.predict`."""
        kind = "train" if primary_config(self.experiment) == "train" else "test"
        remaining = 0 if self.status in ("done", "conflict", "stale") else self.total - self.done
        return JobCost(kind, self.policy, self.n_humans, max(0, remaining), self.parallel)


def _is_group(key: str) -> bool:
    return "/" in key or (CONF_DIR / key).is_dir()


def job_configs(experiment: str, jobs: Sequence[Sequence[str]]) -> list[DictConfig]:
    """The config of each job, enough to resolve its run directory and state: the composed
    config without ``hydra`` except ``hydra.sweep``. Jobs that differ only in value
    overrides share one composition (Hydra's own override semantics are then applied to a
    copy; overrides of other ``hydra.*`` keys are left out), which makes planning 810 jobs
    take seconds instead of minutes."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl

    parser = _parser()
    primary = primary_config(experiment)
    cache: dict[tuple[str, ...], dict] = {}
    configs: list[DictConfig] = []
    for job in jobs:
        parsed = parser.parse_overrides(list(job))
        groups = tuple(o.input_line for o in parsed if _is_group(o.key_or_group))
        values = [o for o in parsed if not _is_group(o.key_or_group)
                  and (not o.key_or_group.startswith("hydra.")
                       or o.key_or_group.startswith("hydra.sweep."))]
        if groups not in cache:
            full = _compose(primary, list(groups))
            slim = OmegaConf.to_container(full, resolve=False)
            slim["hydra"] = {"sweep": slim["hydra"]["sweep"]}
            cache[groups] = slim
        cfg = OmegaConf.create(cache[groups])  # a copy
        ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
        configs.append(cfg)
    return configs


def run_dir_of(cfg: DictConfig) -> Path:
    """A multirun job's output directory: ``hydra.sweep.dir / hydra.sweep.subdir``."""
    return Path(str(cfg.hydra.sweep.dir)) / str(cfg.hydra.sweep.subdir)


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _csv_rows(path: Path) -> int:
    try:
        with path.open() as handle:
            return max(0, sum(1 for _ in handle) - 1)
    except OSError:
        return 0


def job_state(primary: str, cfg: DictConfig, run_dir: Path) -> tuple[str, int, int, str | None]:
    """(status, done, total, checkpoint) of a job from its run directory."""
    status, done, total, checkpoint, _ = job_state_detail(primary, cfg, run_dir)
    return status, done, total, checkpoint


def _job_identity(primary: str, cfg: DictConfig):
    if primary == "train":
        from socialzoo.rl.settings import settings_from_config

        return settings_from_config(cfg).identity()
    from socialzoo.experiments.evaluation import setting_from_config

    return setting_from_config(cfg).identity()


def _conflict(primary: str, cfg: DictConfig, run_dir: Path, markers: Sequence[str]) -> str:
    """Why ``run_dir`` holds another setting than the job's ("" when it does not)."""
    from socialzoo.utils.run_dirs import (
        CONFIG_SECTIONS,
        config_diff,
        holds_results,
        load_config,
        read_identity,
    )

    if not holds_results(run_dir, markers):
        return ""
    try:
        stored = read_identity(run_dir)
    except ValueError as error:
        return str(error)
    if stored is not None:
        return "; ".join(stored.diff(_job_identity(primary, cfg)))
    try:
        config = load_config(run_dir)
    except ValueError as error:
        return str(error)
    if config is None:
        return "results without identity.json or config.yaml"
    sections, ignore, _ = CONFIG_SECTIONS[primary]
    current = {k: OmegaConf.to_container(cfg[k], resolve=True) if OmegaConf.is_config(cfg[k])
               else cfg[k] for k in sections if k in cfg}
    return "; ".join(config_diff(config, current, sections, ignore))


def job_state_detail(primary: str, cfg: DictConfig,
                     run_dir: Path) -> tuple[str, int, int, str | None, str]:
    """(status, done, total, checkpoint, detail) of a job from its run directory. A
    directory holding another setting is a ``conflict`` (``detail`` names the differing
    fields); a summary counts as done only when it states the job's identity hash (or,
    written before identity records, when the directory's config.yaml is the job's)."""
    if primary == "train":
        total = int(cfg.train.episodes)
        done = _csv_rows(run_dir / "episodes.csv")
        conflict = _conflict(primary, cfg, run_dir, ("checkpoints/last.pt",
                                                     "checkpoints/best.pt", "episodes.csv",
                                                     "summary.json"))
        if conflict:
            return "conflict", done, total, None, conflict
        summary = _read_json(run_dir / "summary.json")
        if summary and summary.get("episodes", -1) >= total \
                and (run_dir / "checkpoints" / "best.pt").exists() \
                and summary.get("identity") in (None, _job_identity(primary, cfg).hash):
            return "done", int(summary["episodes"]), total, None, ""
        started = (run_dir / "checkpoints" / "last.pt").exists()
        return ("partial" if started else "todo"), done, total, None, ""
    total = int(cfg.trials)
    checkpoint = None if cfg.checkpoint is None else str(cfg.checkpoint)
    episodes = run_dir / "episodes.csv"
    if checkpoint is not None and not Path(checkpoint).exists():
        return "no_checkpoint", 0, total, checkpoint, ""
    legacy = not (run_dir / "identity.json").exists()
    if legacy and checkpoint is not None and episodes.exists() \
            and Path(checkpoint).stat().st_mtime > episodes.stat().st_mtime:
        return "stale", _csv_rows(episodes), total, checkpoint, ""
    conflict = _conflict(primary, cfg, run_dir, ("episodes.csv", "summary.json"))
    if conflict:
        return "conflict", _csv_rows(episodes), total, checkpoint, conflict
    summary = _read_json(run_dir / "summary.json")
    if summary and summary.get("episodes", -1) >= total \
            and summary.get("identity") in ((None,) if legacy else ()) + (
                _job_identity(primary, cfg).hash,):
        return "done", int(summary["episodes"]), total, checkpoint, ""
    done = min(total, _csv_rows(episodes))
    return ("partial" if done else "todo"), done, total, checkpoint, ""


@contextlib.contextmanager
def _cached_interpolation_parses() -> Iterator[None]:
    """Parse each interpolation string once while many near-identical job configs resolve
    (OmegaConf re-parses every string on every access, the bulk of planning time)."""
    import omegaconf.base

    original = omegaconf.base.parse
    omegaconf.base.parse = functools.lru_cache(maxsize=4096)(original)
    try:
        yield
    finally:
        omegaconf.base.parse = original


def plan(experiment: str, overrides: Sequence[str] = ()) -> list[Job]:
    """Every job of an experiment (all blocks of ``study_test``) with its state."""
    out = []
    with _hydra():
        names = blocks(experiment, overrides)
    for block in names:
        primary = primary_config(block)
        with _hydra():
            jobs = expand(block, overrides)
        with _hydra(), _cached_interpolation_parses():
            for job, cfg in zip(jobs, job_configs(block, jobs), strict=True):
                run_dir = run_dir_of(cfg)
                status, done, total, checkpoint, detail = job_state_detail(primary, cfg,
                                                                           run_dir)
                out.append(Job(block, tuple(job), run_dir, status, done, total,
                               None if checkpoint is None else str(checkpoint), detail,
                               policy=str(cfg.policy.name), n_humans=int(cfg.n_humans),
                               parallel=_parallel(cfg)))
    return out


def _parallel(cfg: DictConfig) -> int:
    """The jobs a block runs at once (``study.jobs``, 1 when unset or not a count)."""
    jobs = OmegaConf.select(cfg, "study.jobs", default=1)
    return jobs if isinstance(jobs, int) and not isinstance(jobs, bool) and jobs >= 1 else 1
