"""The reference study as Hydra sweeps: planning, resumable running and the report.

    python -m socialzoo.study plan study_test [scale=0.1]       # every setting and its state
    python -m socialzoo.study run study_train scale=0.1         # train, completed runs skipped
    python -m socialzoo.study run study_test scale=0.1          # every test block
    python -m socialzoo.study report results/study/scale0.1 [runs/study/scale0.1/train]
    python -m socialzoo.study report docs/reproduction/scale0.05 --out ...   # regenerate

The study is defined by the experiment configs ``conf/experiment/study_*.yaml``: each is one
Hydra multirun (``train.py -m +experiment=study_train``, ``evaluate.py -m
+experiment=study_test_main``, ...) whose ``hydra.sweeper.params`` span one Cartesian block
of the study; ``study_test.yaml`` holds the test protocol shared by the test blocks and
lists them (``study.blocks``). ``run`` expands an experiment (with any overrides, sweeps
included) into its jobs exactly as Hydra's basic sweeper does, skips the jobs whose run
directory is complete, and launches the rest as ``train.py -m`` / ``evaluate.py -m``
multiruns (the fewest Cartesian sub-blocks that cover them) through the configured launcher
(local joblib by default, ``hydra/launcher=study_slurm`` or ``study_ray``). A partial run
resumes inside the job: evaluate.py runs only the missing trials, train.py continues from
``last.pt`` (the experiments set ``resume=true``). Test jobs whose checkpoint does not exist
yet are left out, so the tests of a partly trained study run what is there.

``report`` reads every evaluate run below the given directories (``summary.json``,
``config.yaml`` and ``episodes.csv``) into ``study_table.csv`` (one row per setting: the
setting, its training setting, mean / 95 % CI / count of every metric) and
``episodes/<run>.csv.gz`` (every episode, to be committed beside the table), checks the
paper's findings against the episodes (``findings.md``,
:mod:`socialzoo.experiments.findings`) and draws the study's figures into ``figures/``
(averaged as the study averages: success-only metrics over the successful episodes); train
runs found there go into ``training_table.csv`` and training-curve figures. A figure
without data is skipped with a logged note. Given a written
report instead of runs, it regenerates the findings, figures, model-card test tables
(``--cards``) and documents' generated blocks (``--docs``) from the committed tables and
episodes.

The configs' ``${sz.scaled:N,${scale}}`` (the ``scale`` knob) and ``${sz.jobs:K}`` come from
:mod:`socialzoo.experiments.resolvers`, registered on ``import socialzoo``.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import functools
import io
import json
import logging
import math
import os
import subprocess
import sys
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from socialzoo.experiments.study_time import (
    EVAL_RATES,
    TRAIN_RATES,
    JobCost,
    describe,
    load_rates,
    predict,
)

log = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parents[2]
CONF_DIR = ROOT / "conf"
EXPERIMENT_DIR = CONF_DIR / "experiment"
#: The experiment that stands for the test blocks it lists in ``study.blocks``.
TEST_INDEX = "study_test"
#: The study's baselines (untrained robot policies).
BASELINES = ("bp", "ssp", "orca")
#: Names in figure legends.
LABELS = {"cadrl": "CADRL", "lstm_rl": "LSTM-RL", "lstm_rl_value": "LSTM-RL (value)",
          "sarl": "SARL", "bp": "BP", "ssp": "SSP", "orca": "ORCA", "sfm": "SFM",
          "hsfm": "HSFM", "hsfm_original": "HSFM (original)", "cc": "CC", "pt": "PT",
          "hs": "HS", "pet": "PeT", "rc": "RC", "cn": "CN", "ccso": "CCSO"}


# --------------------------------------------------------------------------- experiments

def experiment_names() -> list[str]:
    """The study's experiments (``conf/experiment/study_*.yaml``)."""
    return sorted(p.stem for p in EXPERIMENT_DIR.glob("study_*.yaml"))


def primary_config(experiment: str) -> str:
    """The primary config an experiment extends: ``train`` or ``evaluate``."""
    names = experiment_names()
    if experiment not in names:
        raise ValueError(f"unknown experiment {experiment!r}; the study's experiments: {names}")
    return "train" if experiment.startswith("study_train") else "evaluate"


def script(experiment: str) -> Path:
    """The Hydra app an experiment runs with (``train.py`` / ``evaluate.py``)."""
    return ROOT / f"{primary_config(experiment)}.py"


def blocks(experiment: str, overrides: Sequence[str] = ()) -> list[str]:
    """The sweeps an experiment stands for: ``study.blocks`` of an index (study_test), or
    the experiment itself."""
    cfg = _compose(primary_config(experiment), [f"+experiment={experiment}",
                                                *_plain_overrides(overrides)])
    listed = OmegaConf.select(cfg, "study.blocks", default=None)
    if not listed or experiment != TEST_INDEX:  # the blocks inherit the list
        return [experiment]
    unknown = [b for b in listed if b not in experiment_names()]
    if unknown:
        raise ValueError(f"study.blocks names unknown experiments {unknown}")
    return list(listed)


def _parser():
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create()


def _plain_overrides(overrides: Sequence[str]) -> list[str]:
    """The overrides that are not sweeps (what ``compose`` accepts)."""
    parsed = _parser().parse_overrides(list(overrides))
    return [o.input_line for o in parsed if not o.is_sweep_override()]


@contextlib.contextmanager
def _hydra() -> Iterator[None]:
    """Hydra initialised on ``conf/`` (once: nested uses share it)."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        yield
        return
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        yield


def _compose(config_name: str, overrides: Sequence[str]) -> DictConfig:
    """The composed config with ``hydra`` (cached: callers must not modify it)."""
    return _compose_cached(config_name, tuple(overrides))


@functools.lru_cache(maxsize=256)
def _compose_cached(config_name: str, overrides: tuple[str, ...]) -> DictConfig:
    from hydra import compose

    with _hydra():
        return compose(config_name=config_name, overrides=list(overrides),
                       return_hydra_config=True)


def expand(experiment: str, overrides: Sequence[str] = ()) -> list[list[str]]:
    """The jobs of one experiment's multirun: one override list per job, in the order and
    form Hydra's basic sweeper gives them (``hydra.sweeper.params``, then the overrides)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    head = [f"+experiment={experiment}", *overrides]
    cfg = _compose(primary_config(experiment), [head[0], *_plain_overrides(overrides)])
    params = OmegaConf.to_container(cfg.hydra.sweeper.params) or {}
    lines = [f"{k}={v}" for k, v in params.items()] + head
    return BasicSweeper.split_arguments(_parser().parse_overrides(lines), None)[0]


class SpawnableJobs(Callback):
    """Hydra callback (the study's experiments set it): lets a job start processes with the
    "spawn" method when it runs in a joblib (loky) worker.

    A loky worker's default start method is "loky", which a spawned child inherits as its
    own and cannot find ("cannot find context for 'loky'"): train.py's collector process
    and evaluate.py's worker pool would die. Outside loky workers nothing changes.
    """

    def on_job_start(self, config: Any = None, **kwargs: Any) -> None:
        import multiprocessing

        if multiprocessing.get_start_method(allow_none=True) == "loky":
            multiprocessing.set_start_method("spawn", force=True)


# --------------------------------------------------------------------------- planning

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
        from socialzoo.rl.trainer import settings_from_config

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


# --------------------------------------------------------------------------- report

#: Setting columns of ``study_table.csv`` (then mean, ci95 and count of every metric).
TABLE_COLUMNS = ("run_dir", "policy", "train_run", "train_scenario", "train_human_model",
                 "scenario", "human_model", "n_humans", "noise", "robot_visible", "trials",
                 "episodes", "complete", "scale", "checkpoint")
TRAINING_COLUMNS = ("run_dir", "policy", "scenario", "human_model", "n_humans", "seed",
                    "scale", "episodes", "il_episodes", "best_validation_return",
                    "best_episode", "final_episodes", "final_success", "final_collision",
                    "final_timeout", "final_return", "wall_s")


@dataclass
class Report:
    """What :func:`report` wrote: the tables, the figures and the notes on skipped ones."""

    table: Path
    rows: list[dict[str, Any]]
    figures: list[Path] = field(default_factory=list)
    training_table: Path | None = None
    notes: list[str] = field(default_factory=list)
    findings: Path | None = None
    cards: list[Path] = field(default_factory=list)


def _first_row(path: Path) -> dict[str, str]:
    try:
        with path.open(newline="") as handle:
            return next(csv.DictReader(handle), {}) or {}
    except OSError:
        return {}


def _load_yaml(path: Path) -> dict:
    try:
        return OmegaConf.to_container(OmegaConf.load(path)) or {}
    except Exception:  # missing or malformed: the run is reported without its config
        return {}


def collect(runs_dirs: Sequence[str | os.PathLike]) -> tuple[list[dict], list[dict]]:
    """(evaluate rows, train rows): one row per run directory below ``runs_dirs``.

    An evaluate run is a directory with a ``summary.json`` holding a ``setting``; a train
    run one whose ``summary.json`` holds a ``final_evaluation``. The same setting found
    twice keeps the run with more episodes.
    """
    from socialzoo.metrics import METRIC_NAMES

    tests: dict[tuple, dict] = {}
    trains = []
    refused = []
    for base in runs_dirs:
        base = Path(base)
        if not base.is_dir():
            raise FileNotFoundError(f"runs directory {base} does not exist")
        for path in sorted(base.rglob("summary.json")):
            summary = _read_json(path)
            if not summary:
                continue
            run_dir = path.parent
            config = _load_yaml(run_dir / "config.yaml")
            problems = summary_problems(run_dir, summary, config)
            if problems:
                refused.append(f"{run_dir}: " + "; ".join(problems))
                continue
            if "setting" in summary:
                row = _test_row(run_dir, summary, config, METRIC_NAMES)
                key = tuple(row[k] for k in ("policy", "checkpoint", "scenario",
                                             "human_model", "n_humans", "noise",
                                             "robot_visible"))
                if key in tests and tests[key]["episodes"] >= row["episodes"]:
                    log.info("%s repeats the setting of %s: kept the latter", run_dir,
                             tests[key]["run_dir"])
                    continue
                tests[key] = row
            elif "final_evaluation" in summary:
                trains.append(_train_row(run_dir, summary, config))
    if refused:
        raise ValueError(f"{len(refused)} summary.json file(s) disagree with their run "
                         f"directory (rerun those runs to finish them, or remove them):\n"
                         + "\n".join(refused))
    order = ("policy", "train_scenario", "train_human_model", "scenario", "human_model",
             "n_humans", "noise", "run_dir")
    rows = sorted(tests.values(), key=lambda r: tuple(str(r[k]) if k not in
                                                      ("n_humans", "noise") else r[k]
                                                      for k in order))
    return rows, sorted(trains, key=lambda r: r["run_dir"])


def _trial_rows(path: Path, trials: int) -> int:
    """Rows of an evaluate ``episodes.csv`` with trial < ``trials``."""
    try:
        with path.open(newline="") as handle:
            return sum(1 for row in csv.DictReader(handle)
                       if str(row.get("trial", "")).isdigit() and int(row["trial"]) < trials)
    except OSError:
        return 0


def summary_problems(run_dir: Path, summary: Mapping, config: Mapping) -> list[str]:
    """Why a run's ``summary.json`` does not describe its directory (empty when it does):
    it names another identity or extent than ``identity.json``, or counts other rows than
    ``episodes.csv`` holds, or (written before identity records) covers fewer trials /
    episodes than its ``config.yaml`` asks for."""
    from socialzoo.utils.run_dirs import check_summary

    if "setting" in summary:
        trials = int((summary.get("setting") or {}).get("trials", 0) or 0)
        rows = _trial_rows(run_dir / "episodes.csv", trials)
        problems = check_summary(run_dir, summary, rows)
        if "rows" not in summary and int(summary.get("episodes", -1)) != rows:
            problems.append(f"summary.json counts {summary.get('episodes')} episodes, "
                            f"episodes.csv holds {rows} of its {trials} trials")
        wanted = config.get("trials")
        if isinstance(wanted, int) and wanted != trials:
            problems.append(f"config.yaml asks for {wanted} trials, summary.json covers "
                            f"{trials}")
        return problems
    if "final_evaluation" in summary and "episodes" in summary:
        rows = _csv_rows(run_dir / "episodes.csv")
        problems = check_summary(run_dir, summary, rows) if "rows" in summary else []
        wanted = (config.get("train") or {}).get("episodes") if "mappo" not in config else None
        if isinstance(wanted, int) and isinstance(summary["episodes"], int) \
                and summary["episodes"] < wanted:
            problems.append(f"config.yaml asks for {wanted} episodes, summary.json covers "
                            f"{summary['episodes']}")
        return problems
    return []


def _test_row(run_dir: Path, summary: dict, config: dict, metrics: Sequence[str]) -> dict:
    setting = summary["setting"]
    first = _first_row(run_dir / "episodes.csv")
    checkpoint = setting.get("checkpoint") or ""
    trials = int(setting.get("trials", config.get("trials", 0)) or 0)
    episodes = int(summary.get("episodes", 0))
    row = {"run_dir": str(run_dir), "policy": setting["policy"],
           "train_run": Path(checkpoint).parent.parent.name if checkpoint else "",
           "train_scenario": first.get("train_scenario", ""),
           "train_human_model": first.get("train_human_model", ""),
           "scenario": setting["scenario"], "human_model": setting["human_model"],
           "n_humans": int(setting["n_humans"]), "noise": float(setting["noise"]),
           "robot_visible": bool(setting["robot_visible"]), "trials": trials,
           "episodes": episodes, "complete": episodes >= trials,
           "scale": config.get("scale", ""), "checkpoint": checkpoint}
    stats = summary.get("metrics") or {}
    for name in metrics:
        entry = stats.get(name) or {}
        for suffix, key in (("", "mean"), ("_ci95", "ci95"), ("_count", "count")):
            value = entry.get(key)
            row[name + suffix] = math.nan if value is None else value
    return row


def _train_row(run_dir: Path, summary: dict, config: dict) -> dict:
    final = summary.get("final_evaluation") or {}
    timings = summary.get("timings_s") or {}
    return {"run_dir": str(run_dir), "policy": summary.get("policy", ""),
            "scenario": (config.get("scenario") or {}).get("name", ""),
            "human_model": (config.get("human_model") or {}).get("name", ""),
            "n_humans": config.get("n_humans", ""), "seed": config.get("seed", ""),
            "scale": config.get("scale", ""), "episodes": summary.get("episodes", ""),
            "il_episodes": (config.get("il") or {}).get("episodes", ""),
            "best_validation_return": summary.get("best_validation_return"),
            "best_episode": summary.get("best_episode"),
            "final_episodes": final.get("episodes", 0),
            **{f"final_{k}": final.get(k) for k in ("success", "collision", "timeout",
                                                     "return")},
            # cumulative over resumed sessions (total_this_session is only the last one)
            "wall_s": sum(v for k, v in timings.items()
                          if k != "total_this_session" and isinstance(v, int | float))}


def _write_table(path: Path, columns: Sequence[str], rows: Iterable[Mapping]) -> None:
    from socialzoo.utils.io import atomic_write_text

    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if v is None or (isinstance(v, float) and math.isnan(v))
                             else v) for k, v in row.items()})
    atomic_write_text(path, buffer.getvalue())


def read_table(path: str | os.PathLike) -> list[dict[str, str]]:
    """The rows of a ``study_table.csv`` (strings)."""
    with Path(path).open(newline="") as handle:
        return list(csv.DictReader(handle))


# ----- figures

def _label(name: str) -> str:
    return LABELS.get(name, name.upper() if len(name) <= 4 else name)


def _relabel(rows: Iterable[Mapping], label: Callable[[Mapping], str]) -> list[dict]:
    """Copies of ``rows`` whose ``policy`` (the curve key of the plots) is ``label(row)``."""
    return [{**r, "policy": label(r)} for r in rows]


def cross_model_ratios(rows: Sequence[Mapping], metrics: Sequence[str]
                       ) -> dict[str, dict[str, list[tuple[int, float]]]]:
    """The study's normalised cross-model curves: for each metric and each "X-on-Y" (trained
    in X, tested in Y != X), ``[(n_humans, mean(X tested in Y) / mean(X tested in X))]``.

    Means follow the study's averaging (success-only metrics over successful episodes); the
    rows should be one policy family in one test scenario (the study: SARL-HS in CC).
    """
    import numpy as np

    from socialzoo.experiments.plots import _group, metric_values

    groups = _group(rows, "train_human_model", "human_model", "n_humans")
    curves: dict[str, dict[str, list[tuple[int, float]]]] = {m: {} for m in metrics}
    for (train, test, n), group in groups.items():
        if train == test or (train, train, n) not in groups:
            continue
        reference = groups[(train, train, n)]
        for metric in metrics:
            num, den = metric_values(group, metric), metric_values(reference, metric)
            if num.size and den.size and np.mean(den) != 0:
                curves[metric].setdefault(f"{_label(train)}-on-{_label(test)}", []).append(
                    (int(n), float(np.mean(num) / np.mean(den))))
    for by_label in curves.values():
        for points in by_label.values():
            points.sort()
    return {m: c for m, c in curves.items() if c}


class _Figures:
    """Draws the study's figures from episode rows; every figure is written atomically."""

    def __init__(self, episodes: list[dict], out: Path, pdf: bool) -> None:
        self.rows = episodes
        self.out = out
        self.pdf = pdf
        self.paths: list[Path] = []
        self.notes: list[str] = []

    # -- helpers
    def note(self, name: str, why: str) -> None:
        message = f"figure {name} skipped: {why}"
        log.info("%s", message)
        self.notes.append(message)

    def save(self, fig, name: str) -> None:
        import matplotlib.pyplot as plt

        from socialzoo.utils.io import atomic_write_bytes

        formats = ("png", "pdf") if self.pdf else ("png",)
        for fmt in formats:
            buffer = io.BytesIO()
            fig.savefig(buffer, format=fmt, dpi=110, bbox_inches="tight")
            path = self.out / f"{name}.{fmt}"
            atomic_write_bytes(path, buffer.getvalue())
            self.paths.append(path)
        plt.close(fig)

    def select(self, *, trained: bool | None = None, policy: Sequence[str] | None = None,
               scenario: Sequence[str] | None = None, model: Sequence[str] | None = None,
               train_scenario: Sequence[str] | None = None,
               train_model: Sequence[str] | None = None, noise: float | None = 0.0,
               n_humans: int | None = None) -> list[dict]:
        out = []
        for r in self.rows:
            is_trained = bool(r["checkpoint"])
            if trained is not None and is_trained != trained:
                continue
            if not r["robot_visible"]:
                continue
            if policy is not None and r["policy"] not in policy:
                continue
            if scenario is not None and r["scenario"] not in scenario:
                continue
            if model is not None and r["human_model"] not in model:
                continue
            if train_scenario is not None and r["train_scenario"] not in train_scenario:
                continue
            if train_model is not None and r["train_human_model"] not in train_model:
                continue
            if noise is not None and r["noise"] != noise:
                continue
            if n_humans is not None and r["n_humans"] != n_humans:
                continue
            out.append(r)
        return out

    def curves(self, name: str, rows: list[dict], x_key: str, x_label: str, title: str,
               min_x: int = 1) -> None:
        from socialzoo.experiments.plots import _curve_grid

        if not rows:
            self.note(name, "no runs of this kind")
            return
        if len({r[x_key] for r in rows}) < min_x:
            self.note(name, f"fewer than {min_x} values of {x_key}")
            return
        self.save(_curve_grid(rows, x_key, x_label, title), name)

    # -- the study's figures
    def draw_all(self) -> None:
        cc_pt = ("cc", "pt")
        trained = self.select(trained=True, scenario=cc_pt)
        self.curves("policies_density",
                    _relabel(trained, lambda r: _label(r["policy"])), "n_humans",
                    "number of humans", "Trained policies (all training and test settings)")
        sarl = self.select(trained=True, policy=("sarl",), scenario=cc_pt)
        self.curves("training_scenarios",
                    _relabel(sarl, lambda r: f"SARL-{_label(r['train_scenario'])}"),
                    "n_humans", "number of humans", "SARL by training scenario")
        sarl_hs = self.select(trained=True, policy=("sarl",), scenario=cc_pt,
                              train_scenario=("hs",))
        self.curves("training_models",
                    _relabel(sarl_hs, lambda r: f"SARL-HS-{_label(r['train_human_model'])}"),
                    "n_humans", "number of humans", "SARL-HS by training human model")
        baselines = self.select(trained=False, policy=BASELINES, scenario=cc_pt)
        both = _relabel(baselines, lambda r: _label(r["policy"])) + \
            _relabel(sarl, lambda r: "SARL")
        if baselines:
            self.curves("baselines_vs_sarl", both, "n_humans", "number of humans",
                        "Baselines and SARL")
            self.panels_by_model("baselines_vs_sarl_by_model", both,
                                 ("success", "average_acceleration"))
        else:
            self.note("baselines_vs_sarl", "no baseline runs")
        for scen in cc_pt:
            for model in ("orca", "sfm", "hsfm"):
                setting = self.select(scenario=(scen,), model=(model,))
                self.curves(f"density_{scen}_{model}",
                            _relabel(setting, lambda r: _label(r["policy"])), "n_humans",
                            "number of humans",
                            f"{_label(scen)} scenario, {_label(model)} humans")
        cross = [r for r in sarl if r["train_scenario"] in cc_pt]
        if not any(r["train_scenario"] != r["scenario"] for r in cross):
            cross = []  # the same-scenario curves alone are no cross-scenario test
        self.curves("cross_scenario",
                    _relabel(cross, lambda r: f"{_label(r['train_scenario'])}-on-"
                                              f"{_label(r['scenario'])}"),
                    "n_humans", "number of humans", "SARL across scenarios (train-on-test)")
        for scen in ("pet", "rc", "cn"):
            unseen = self.select(trained=True, policy=("sarl",), scenario=(scen,),
                                 model=("hsfm",))
            self.curves(f"unseen_{scen}",
                        _relabel(unseen, lambda r: f"SARL-{_label(r['train_scenario'])}"),
                        "n_humans", "number of humans",
                        f"Unseen scenario {_label(scen)} (HSFM humans), by training scenario")
        obstacles = self.select(trained=True, policy=("sarl",), scenario=("cc", "ccso"),
                                model=("hsfm",), train_scenario=("cc",),
                                train_model=("hsfm",))
        if {r["scenario"] for r in obstacles} == {"cc", "ccso"}:
            self.curves("obstacles", _relabel(obstacles, lambda r: _label(r["scenario"])),
                        "n_humans", "number of humans",
                        "SARL-CC-HSFM without (CC) and with (CCSO) static obstacles")
        else:
            self.note("obstacles", "needs SARL-CC-HSFM tested in both CC and CCSO")
        noisy = self.select(trained=True, policy=("sarl",), scenario=cc_pt, model=("hsfm",),
                            train_scenario=("hs",), noise=None, n_humans=15)
        self.curves("noise",
                    _relabel(noisy, lambda r: f"SARL-HS-{_label(r['train_human_model'])}"),
                    "noise", "noise σ (fraction)",
                    "SARL-HS with noisy measurements, 15 HSFM humans", min_x=2)
        self.cross_model("cross_model_normalised",
                         self.select(trained=True, policy=("sarl",), scenario=("cc",),
                                     train_scenario=("hs",)))
        self.cross_model_boxes("cross_model_boxes", sarl_hs)

    def panels_by_model(self, name: str, rows: list[dict], metrics: Sequence[str]) -> None:
        import matplotlib.pyplot as plt
        import numpy as np

        from socialzoo.experiments.plots import FIGURE_METRICS, _group, _mean_ci, metric_values

        models = [m for m in ("orca", "sfm", "hsfm") if any(r["human_model"] == m
                                                            for r in rows)]
        if not models:
            self.note(name, "no runs")
            return
        fig, axes = plt.subplots(len(metrics), len(models), squeeze=False,
                                 figsize=(4.2 * len(models), 3.2 * len(metrics)))
        for j, model in enumerate(models):
            for i, metric in enumerate(metrics):
                ax = axes[i, j]
                sub = [r for r in rows if r["human_model"] == model]
                for (label,), group in _group(sub, "policy").items():
                    by_n = _group(group, "n_humans")
                    xs = np.array([k[0] for k in by_n], dtype=float)
                    stats = np.array([_mean_ci(metric_values(v, metric))
                                      for v in by_n.values()])
                    ax.plot(xs, stats[:, 0], marker="o", label=label)
                    ax.fill_between(xs, stats[:, 0] - stats[:, 1], stats[:, 0] + stats[:, 1],
                                    alpha=0.2)
                ax.set_title(f"{_label(model)} humans")
                ax.set_xlabel("number of humans")
                ax.set_ylabel(FIGURE_METRICS.get(metric, metric))
                ax.grid(alpha=0.3)
        axes[0, 0].legend()
        fig.tight_layout()
        self.save(fig, name)

    def cross_model(self, name: str, rows: list[dict]) -> None:
        """Metric of SARL-HS-X tested in model Y over the same policy tested in X (CC)."""
        import matplotlib.pyplot as plt

        from socialzoo.experiments.plots import FIGURE_METRICS

        metrics = ("space_compliance", "average_acceleration")
        curves = cross_model_ratios(rows, metrics)
        if not curves:
            self.note(name, "needs SARL-HS policies tested in CC in their own and another "
                            "human model")
            return
        fig, axes = plt.subplots(1, len(metrics), figsize=(5.5 * len(metrics), 4),
                                 squeeze=False)
        for ax, metric in zip(axes[0], metrics, strict=True):
            for label, points in sorted(curves.get(metric, {}).items()):
                ax.plot([p[0] for p in points], [p[1] for p in points], marker="o",
                        label=label)
            ax.axhline(1.0, color="grey", lw=0.8, ls="--")
            ax.set_xlabel("number of humans")
            ax.set_ylabel(f"{FIGURE_METRICS.get(metric, metric)} / same-model")
            ax.grid(alpha=0.3)
            if curves.get(metric):
                ax.legend(fontsize=8)
        fig.suptitle("SARL-HS tested in another human model (CC), normalised by the same "
                     "policy tested in its training model")
        fig.tight_layout()
        self.save(fig, name)

    def cross_model_boxes(self, name: str, rows: list[dict]) -> None:
        """Box plots of SARL-HS per testing (top) and per training (bottom) human model."""
        import matplotlib.pyplot as plt
        import numpy as np

        from socialzoo.experiments.plots import metric_values

        metrics = ("path_length", "time_to_goal", "space_compliance", "average_acceleration",
                   "average_jerk")
        if not rows:
            self.note(name, "no SARL-HS runs")
            return
        fig, axes = plt.subplots(2, len(metrics), figsize=(3.4 * len(metrics), 6.5))
        for i, (key, label) in enumerate((("human_model", "testing model"),
                                          ("train_human_model", "training model"))):
            models = [m for m in ("orca", "sfm", "hsfm") if any(r[key] == m for r in rows)]
            for j, metric in enumerate(metrics):
                data = [metric_values([r for r in rows if r[key] == m], metric)
                        for m in models]
                ax = axes[i, j]
                ax.boxplot([d if d.size else np.array([np.nan]) for d in data],
                           tick_labels=[_label(m) for m in models], showmeans=True)
                ax.set_xlabel(label)
                ax.set_title(metric.replace("_", " "), fontsize=9)
                ax.grid(alpha=0.3)
        fig.tight_layout()
        self.save(fig, name)

    def training_curves(self, trains: list[dict]) -> None:
        """Moving average of the training return per run, one figure per scenario."""
        import matplotlib.pyplot as plt
        import numpy as np

        by_scenario: dict[str, list[dict]] = defaultdict(list)
        for row in trains:
            by_scenario[str(row["scenario"])].append(row)
        for scen, runs in sorted(by_scenario.items()):
            fig, ax = plt.subplots(figsize=(7, 4))
            drawn = 0
            for row in runs:
                returns = _column(Path(row["run_dir"]) / "episodes.csv", "return")
                if returns.size == 0:
                    continue
                window = max(1, min(500, round(0.05 * returns.size)))
                smooth = np.convolve(returns, np.ones(window) / window, mode="valid")
                ax.plot(np.arange(window, returns.size + 1), smooth,
                        label=f"{_label(row['policy'])}-{_label(str(row['human_model']))}")
                drawn += 1
            if not drawn:
                plt.close(fig)
                self.note(f"training_{scen}", "no training episodes")
                continue
            ax.set_xlabel("training episode")
            ax.set_ylabel("discounted return (moving average, 5 % of the run)")
            ax.set_title(f"Training in {_label(scen)}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            self.save(fig, f"training_{scen}")


#: The folder of a report holding its per-episode results, one ``<run>.csv.gz`` per trained
#: run (or baseline policy): every test episode the report rests on, as ``episodes.csv``
#: wrote it, with the run directory of its setting.
EPISODE_ARCHIVE = "episodes"
_STRING_COLUMNS = ("run_dir", "policy", "checkpoint", "train_scenario", "train_human_model",
                   "scenario", "human_model", "outcome", "setting_hash")
_INT_COLUMNS = ("n_humans", "trial", "seed", "steps")


def run_name(checkpoint: str) -> str:
    """The trained run a checkpoint belongs to: ``<run>/checkpoints/best.pt`` (a train run)
    or ``<run>/best.pt`` (a shipped policy); ``""`` for none."""
    if not checkpoint:
        return ""
    parent = Path(checkpoint).parent
    return parent.parent.name if parent.name == "checkpoints" else parent.name


def parse_episode(raw: Mapping[str, str]) -> dict[str, Any]:
    """An episode row of strings (``episodes.csv``, an archive) with its numbers parsed:
    empty cells are NaN, ``robot_visible`` a bool."""
    row: dict[str, Any] = {}
    for key, value in raw.items():
        if key in _STRING_COLUMNS:
            row[key] = value
        elif key == "robot_visible":
            row[key] = value == "True"
        elif key in _INT_COLUMNS:
            row[key] = int(value)
        else:
            try:
                row[key] = float(value) if value != "" else math.nan
            except ValueError:
                row[key] = value
    return row


def _raw_episodes(path: Path, trials: int) -> tuple[list[str], list[dict[str, str]]]:
    """(columns, rows as strings) of an ``episodes.csv``, trials below ``trials`` only."""
    try:
        with path.open(newline="") as handle:
            reader = csv.DictReader(handle)
            rows = [r for r in reader if int(r["trial"]) < trials]
            return list(reader.fieldnames or []), rows
    except OSError:
        return [], []


def write_episode_archives(tests: Sequence[Mapping], out: Path) -> list[Path]:
    """Write every episode of the settings ``tests`` (rows of :func:`collect`) into
    ``out/<run>.csv.gz`` (one file per trained run or baseline policy; gzip without a
    timestamp, so the same episodes give the same bytes). Returns the files written."""
    import gzip

    from socialzoo.utils.io import atomic_write_bytes

    groups: dict[str, tuple[list[str], list[dict[str, str]]]] = {}
    for test in tests:
        columns, rows = _raw_episodes(Path(test["run_dir"]) / "episodes.csv",
                                      int(test["trials"]))
        name = run_name(str(test["checkpoint"])) or str(test["policy"])
        have, kept = groups.setdefault(name, (["run_dir"], []))
        have += [c for c in columns if c not in have]
        kept += [{"run_dir": str(test["run_dir"]), **r} for r in rows]
    written = []
    for name, (columns, rows) in sorted(groups.items()):
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns, restval="", lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        packed = io.BytesIO()
        with gzip.GzipFile(filename="", mode="wb", fileobj=packed, mtime=0) as handle:
            handle.write(buffer.getvalue().encode())
        path = out / f"{name}.csv.gz"
        atomic_write_bytes(path, packed.getvalue())
        written.append(path)
    for stale in sorted(out.glob("*.csv.gz")) if out.is_dir() else []:
        if stale not in written:
            stale.unlink()
    return written


def read_episode_archives(folder: str | os.PathLike) -> list[dict[str, Any]]:
    """Every episode of the ``*.csv.gz`` archives in ``folder``, numbers parsed."""
    import gzip

    rows = []
    for path in sorted(Path(folder).glob("*.csv.gz")):
        with gzip.open(path, "rt", newline="") as handle:
            rows += [parse_episode(r) for r in csv.DictReader(handle)]
    return rows


def is_committed_report(folder: str | os.PathLike) -> bool:
    """Whether ``folder`` is a written report (``study_table.csv``, optionally
    ``episodes/``) rather than a tree of run directories."""
    folder = Path(folder)
    return (folder / "study_table.csv").is_file() and \
        next(folder.rglob("summary.json"), None) is None


def _parse_table_row(row: Mapping[str, str]) -> dict[str, Any]:
    """A ``study_table.csv`` row with the fields the figures and findings compare typed."""
    out: dict[str, Any] = dict(row)
    out["n_humans"] = int(row["n_humans"])
    out["noise"] = float(row["noise"])
    out["robot_visible"] = row["robot_visible"] == "True"
    out["trials"] = int(row["trials"])
    return out


def _findings_source(episodes: Sequence[Mapping], tests: Sequence[Mapping]) -> str:
    if episodes:
        return (f"{len(episodes):,} test episodes (the per-episode results in "
                f"`{EPISODE_ARCHIVE}/`) of {len(tests):,} test settings")
    return (f"the {len(tests):,} test settings of `study_table.csv` (each setting's mean, "
            "count and t half-width: the pooling over episodes is exact); the per-episode "
            "results are not committed")


def _write_findings(out: Path, rows: Sequence[Mapping], source: str) -> Path:
    """``findings.md`` and ``findings.json``: the study's findings checked against ``rows``
    (per-episode or per-setting; :mod:`socialzoo.experiments.findings`)."""
    import dataclasses

    from socialzoo.experiments.findings import check_findings, findings_markdown
    from socialzoo.utils.io import atomic_write_text

    findings = check_findings(rows)
    path = out / "findings.md"
    atomic_write_text(path, "# The paper's findings against these results\n\n"
                      f"Generated by `python -m socialzoo.study report` from {source}. How each "
                      "finding is read (the paper's sentences, the settings, the metrics, the "
                      "decision rules and their tolerances) is documented in "
                      "`socialzoo/findings.py`.\n\n" + findings_markdown(findings))
    payload = [dataclasses.asdict(f) for f in findings]
    atomic_write_text(out / "findings.json", json.dumps(payload, indent=2, allow_nan=True))
    return path


def run_summary(tests: Sequence[Mapping], trains: Sequence[Mapping],
                episodes: Sequence[Mapping]) -> str:
    """What a report rests on, in one paragraph: settings, trials, episodes, training runs
    and their summed wall time (from the tables)."""
    trained = {str(r["checkpoint"]) for r in tests if r["checkpoint"]}
    baselines = sorted({str(r["policy"]) for r in tests if not r["checkpoint"]})
    trials = sorted({int(r["trials"]) for r in tests})
    complete = sum(str(r["complete"]) == "True" for r in tests)
    count = len(episodes) if episodes else sum(int(float(r["episodes"] or 0)) for r in tests)
    lines = [f"- Tests: {len(tests):,} settings ({complete:,} complete) of {len(trained)} "
             f"trained policies and {len(baselines)} baselines "
             f"({', '.join(_label(b) for b in baselines) or 'none'}), "
             f"{'/'.join(map(str, trials)) or '0'} trials per setting, {count:,} episodes"
             + (" (per-episode results committed)." if episodes else
                " (per-episode results not committed).")]
    if trains:
        walls = [float(r["wall_s"]) for r in trains if str(r.get("wall_s", "")) != ""]
        rl = sorted({str(r["episodes"]) for r in trains})
        il = sorted({str(r["il_episodes"]) for r in trains})
        lines.append(f"- Training: {len(trains)} runs, {'/'.join(il)} imitation and "
                     f"{'/'.join(rl)} RL episodes each; the runs' own timings add up to "
                     f"{sum(walls) / 60:.1f} min ({min(walls) / 60:.1f}–"
                     f"{max(walls) / 60:.1f} min per run).")
    return "\n".join(lines) + "\n"


def generated_blocks(tests: Sequence[Mapping], trains: Sequence[Mapping],
                     episodes: Sequence[Mapping]) -> dict[str, str]:
    """The report's generated Markdown blocks, by name: ``findings`` (one line per
    finding) and ``run`` (:func:`run_summary`)."""
    from socialzoo.experiments.findings import check_findings, findings_markdown

    findings = check_findings(episodes or tests)
    table = findings_markdown(findings).split("\n\n", 1)[0] + "\n"
    return {"findings": table, "run": run_summary(tests, trains, episodes)}


def replace_block(text: str, name: str, body: str, source: str = "") -> str:
    """``text`` with the block ``<!-- generated: NAME ... -->`` .. ``<!-- end: NAME -->``
    replaced by ``body``; ValueError if ``text`` has no such block."""
    start = f"<!-- generated: {name}"
    end = f"<!-- end: {name} -->"
    i = text.find(start)
    j = text.find(end, i)
    if i < 0 or j < 0:
        raise ValueError(f"no generated block {name!r} ({start} ... {end})")
    head = text[:i] + f"{start}{' ' + source if source else ''} -->\n"
    return head + body + text[j:]


def update_documents(paths: Sequence[str | os.PathLike], blocks: Mapping[str, str],
                     source: str = "") -> list[Path]:
    """Rewrite the generated blocks (:func:`generated_blocks`) that each Markdown file in
    ``paths`` holds; a file must hold at least one."""
    from socialzoo.utils.io import atomic_write_text

    done = []
    for path in map(Path, paths):
        text = original = path.read_text()
        found = [n for n in blocks if f"<!-- generated: {n}" in text]
        if not found:
            raise ValueError(f"{path} has no generated block ({', '.join(blocks)})")
        for name in found:
            text = replace_block(text, name, blocks[name], source)
        if text != original:
            atomic_write_text(path, text)
        done.append(path)
    return done


def update_cards(folder: str | os.PathLike, rows: Sequence[Mapping],
                 source: str = "") -> list[Path]:
    """Write the test table of every model card ``folder/<run>/MODEL_CARD.md`` whose run
    has test results in ``rows`` (per-episode or per-setting;
    :func:`socialzoo.experiments.model_card.test_table`). Returns the cards written."""
    from socialzoo.experiments.model_card import test_table, with_test_table
    from socialzoo.utils.io import atomic_write_text

    by_run: dict[str, list[Mapping]] = defaultdict(list)
    for row in rows:
        name = run_name(str(row.get("checkpoint") or ""))
        if name:
            by_run[name].append(row)
    written = []
    for card in sorted(Path(folder).glob("*/MODEL_CARD.md")):
        if card.parent.name not in by_run:
            continue
        text = with_test_table(card.read_text(), test_table(by_run[card.parent.name]),
                               source)
        atomic_write_text(card, text)
        written.append(card)
    return written


def _column(path: Path, name: str):
    import numpy as np

    values = []
    try:
        with path.open(newline="") as handle:
            for row in csv.DictReader(handle):
                try:
                    values.append(float(row.get(name, "")))
                except ValueError:
                    continue
    except OSError:
        pass
    return np.asarray(values, dtype=float)


def _load(runs_dirs: Sequence[str | os.PathLike]) -> tuple[list[dict], list[dict], list[dict],
                                                            bool]:
    """(tests, trains, episodes, from_runs) of the directories: run trees are collected
    (:func:`collect`), written reports read back (their tables and ``episodes/``)."""
    committed = [Path(d) for d in runs_dirs if Path(d).is_dir() and is_committed_report(d)]
    trees = [d for d in runs_dirs if Path(d) not in committed]
    tests, trains = collect(trees) if trees else ([], [])
    episodes = []
    for row in tests:
        for raw in _raw_episodes(Path(row["run_dir"]) / "episodes.csv", row["trials"])[1]:
            episodes.append(parse_episode({"run_dir": row["run_dir"], **raw}))
    for folder in committed:
        tests += [_parse_table_row(r) for r in read_table(folder / "study_table.csv")]
        if (folder / "training_table.csv").is_file():
            trains += read_table(folder / "training_table.csv")
        episodes += read_episode_archives(folder / EPISODE_ARCHIVE)
    return tests, trains, episodes, bool(trees)


def report(runs_dirs: str | os.PathLike | Sequence[str | os.PathLike],
           out_dir: str | os.PathLike | None = None, pdf: bool = False,
           figures: bool = True, cards: Sequence[str | os.PathLike] = (),
           documents: Sequence[str | os.PathLike] = (),
           training_tables: Sequence[str | os.PathLike] = ()) -> Report:
    """Collect every run below ``runs_dirs`` into ``study_table.csv`` and the per-episode
    archives (``episodes/<run>.csv.gz``), check the study's findings against the episodes
    (``findings.md`` / ``findings.json``) and draw the figures.

    A directory that is itself a written report (``study_table.csv`` and no runs below it,
    e.g. a committed ``docs/reproduction/<scale>/``) is read back instead: its tables and
    episode archives regenerate the findings, the figures (when the episodes are there), the
    cards and the documents.

    Args:
        runs_dirs: one or more directories searched recursively (evaluate and train runs),
            or written reports.
        out_dir: where the tables and ``figures/`` go (default ``<first dir>/report``).
        pdf: also write each figure as PDF.
        figures: draw the figures (off: tables, findings, cards and documents only).
        cards: folders of shipped policies (``<run>/MODEL_CARD.md``) whose cards get the
            test table of their run (:func:`update_cards`).
        documents: Markdown files whose generated blocks are rewritten
            (:func:`update_documents`).
        training_tables: ``training_table.csv`` files of earlier reports whose training
            runs join the report (test blocks rerun against shipped policies, whose
            training runs are not kept).
    """
    from socialzoo.metrics import METRIC_NAMES

    if isinstance(runs_dirs, str | os.PathLike):
        runs_dirs = [runs_dirs]
    if not runs_dirs:
        raise ValueError("report needs at least one runs directory")
    tests, trains, episodes, from_runs = _load(runs_dirs)
    for path in training_tables:
        if not Path(path).is_file():
            raise FileNotFoundError(f"training table {path} does not exist")
        trains += read_table(path)
    if not tests and not trains:
        raise ValueError(f"no evaluate or train runs (summary.json) below "
                         f"{[str(d) for d in runs_dirs]}")
    out = Path(out_dir) if out_dir is not None else Path(runs_dirs[0]) / "report"
    columns = [*TABLE_COLUMNS] + [f"{m}{s}" for m in METRIC_NAMES
                                  for s in ("", "_ci95", "_count")]
    if not from_runs:  # a written report keeps its table's columns
        columns = list(tests[0]) if tests else columns
    table = out / "study_table.csv"
    _write_table(table, columns, tests)
    result = Report(table=table, rows=tests)
    if from_runs:
        write_episode_archives([t for t in tests if Path(t["run_dir"]).is_dir()],
                               out / EPISODE_ARCHIVE)
    if tests:
        result.findings = _write_findings(out, episodes or tests,
                                          _findings_source(episodes, tests))
    if trains:
        result.training_table = out / "training_table.csv"
        _write_table(result.training_table, TRAINING_COLUMNS, trains)
    source = ", ".join(Path(d).as_posix() for d in runs_dirs)
    for folder in cards:
        result.cards += update_cards(folder, episodes or tests, source)
    if documents:
        update_documents(documents, generated_blocks(tests, trains, episodes),
                         f"from {source} by `python -m socialzoo.study report`; do not edit")
    drawn = _Figures(episodes, out / "figures", pdf)
    if not figures:
        drawn.note("all figures", "not asked for")
    elif episodes:
        drawn.draw_all()
    else:
        drawn.note("all test figures", "no per-episode results")
    if figures and trains and from_runs:
        drawn.training_curves(trains)
    result.figures, result.notes = drawn.paths, drawn.notes
    log.info("%d test settings, %d episodes, %d train runs -> %s (%d figure files, %d "
             "skipped)", len(tests), len(episodes), len(trains), out, len(drawn.paths),
             len(drawn.notes))
    return result


def ship_runs(runs: Sequence[str | os.PathLike], out: str | os.PathLike) -> list[Path]:
    """Ship every finished train run in ``runs`` (run directories, or folders holding
    them) to ``out/<run name>/`` (:func:`socialzoo.experiments.model_card.ship`); unfinished
    runs are skipped with a log line. Returns the folders written."""
    from socialzoo.experiments.model_card import ship

    found: list[Path] = []
    for entry in map(Path, runs):
        if not entry.is_dir():
            raise FileNotFoundError(f"run directory {entry} does not exist")
        found += [entry] if (entry / "config.yaml").is_file() else \
            sorted(p for p in entry.iterdir() if (p / "config.yaml").is_file())
    shipped = []
    for run_dir in found:
        try:
            shipped.append(ship(run_dir, Path(out) / run_dir.name))
        except FileNotFoundError as error:
            log.info("skipped: %s", error)
    return shipped


# --------------------------------------------------------------------------- CLI

def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m socialzoo.study",
                                     description="The reference study as Hydra sweeps.")
    sub = parser.add_subparsers(dest="command", required=True)
    p_plan = sub.add_parser("plan", help="list an experiment's jobs and their state")
    p_run = sub.add_parser("run", help="run an experiment, skipping completed jobs")
    for p in (p_plan, p_run):
        p.add_argument("experiment", help=f"one of {experiment_names()}")
        p.add_argument("overrides", nargs="*", help="Hydra overrides (sweeps allowed)")
    p_plan.add_argument("--eval-rates", default=str(EVAL_RATES), metavar="JSON",
                        help="test-episode rates of this host (benchmarks/eval_speed.py)")
    p_plan.add_argument("--train-rates", default=str(TRAIN_RATES), metavar="JSON",
                        help="training rates of this host (benchmarks/train_speed.py)")
    p_run.add_argument("--dry-run", action="store_true", help="print the commands only")
    p_run.add_argument("--keep-going", action="store_true",
                       help="run the other multiruns when one fails")
    p_report = sub.add_parser("report", help="tables and figures from the runs")
    p_report.add_argument("runs_dirs", nargs="+", help="directories with evaluate/train runs")
    p_report.add_argument("--out", default=None, help="output dir (default FIRST_DIR/report)")
    p_report.add_argument("--pdf", action="store_true", help="also write PDF figures")
    p_report.add_argument("--no-figures", action="store_true",
                          help="tables, findings, cards and documents only")
    p_report.add_argument("--cards", nargs="+", default=[], metavar="FOLDER",
                          help="folders of shipped policies whose MODEL_CARD.md get the "
                               "test table of their run")
    p_report.add_argument("--docs", nargs="+", default=[], metavar="FILE",
                          help="Markdown files whose generated blocks are rewritten")
    p_report.add_argument("--training-table", nargs="+", default=[], metavar="CSV",
                          dest="training_tables",
                          help="training_table.csv of an earlier report: its training "
                               "runs join this one (tests rerun against shipped policies)")
    p_ship = sub.add_parser("ship", help="copy finished runs' best.pt with a model card each")
    p_ship.add_argument("runs", nargs="+", help="train run directories (or folders of them)")
    p_ship.add_argument("--out", required=True, help="destination, one sub-folder per run")
    args, extra = parser.parse_known_args(argv)
    if extra and (args.command in ("report", "ship") or any(e.startswith("-") for e in extra)):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    if extra:  # overrides after an option: `run --dry-run EXP a=1 --keep-going b=2`
        args.overrides = [*args.overrides, *extra]
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        if args.command == "plan":
            jobs = plan(args.experiment, args.overrides)
            for job in jobs:
                print(f"{job.status:13s} {job.done:>6d}/{job.total:<6d} {job.run_dir}"
                      + (f"  ({job.detail})" if job.detail else ""))
            counts: dict[str, int] = defaultdict(int)
            for job in jobs:
                counts[job.status] += 1
            print(f"{len(jobs)} jobs: " + ", ".join(f"{n} {s}" for s, n in sorted(
                counts.items())))
            eval_speed, train_speed, sources = load_rates(args.eval_rates, args.train_rates)
            print(describe(predict([job.cost() for job in jobs], eval_speed, train_speed),
                           sources))
        elif args.command == "run":
            cmds = run(args.experiment, args.overrides, dry_run=args.dry_run,
                       keep_going=args.keep_going)
            if args.dry_run:
                for cmd in cmds:
                    print(" ".join(cmd))
            elif not cmds:
                print("nothing to run: every job is complete")
        elif args.command == "ship":
            for path in ship_runs(args.runs, args.out):
                print(path)
        else:
            result = report(args.runs_dirs, args.out, pdf=args.pdf,
                            figures=not args.no_figures, cards=args.cards,
                            documents=args.docs, training_tables=args.training_tables)
            print(result.table)
            if result.training_table is not None:
                print(result.training_table)
            if result.findings is not None:
                print(result.findings)
            for path in [*result.cards, *result.figures]:
                print(path)
    except (ValueError, FileNotFoundError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
