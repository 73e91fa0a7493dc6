"""The study's tables: one row per test setting and per training run collected from run
directories (checked against their summaries), ``study_table.csv`` / ``training_table.csv``
and the per-episode archives (``episodes/<run>.csv.gz``) a report is regenerated from."""

from __future__ import annotations

import csv
import io
import logging
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from socialzoo.experiments.study.plan import _csv_rows, _read_json
from socialzoo.utils.run_dirs import recorded_commit, run_name, trained_seconds

log = logging.getLogger(__name__)



#: Setting columns of ``study_table.csv`` (then mean, ci95 and count of every metric).
TABLE_COLUMNS = ("run_dir", "policy", "train_run", "train_scenario", "train_human_model",
                 "scenario", "human_model", "n_humans", "noise", "robot_visible", "trials",
                 "episodes", "complete", "scale", "checkpoint", "look_ahead", "study_commit",
                 "wall_s", "timed_episodes", "started_utc", "finished_utc", "cpu_s")
TRAINING_COLUMNS = ("run_dir", "policy", "scenario", "human_model", "n_humans", "seed",
                    "scale", "episodes", "il_episodes", "best_validation_return",
                    "best_episode", "final_episodes", "final_success", "final_collision",
                    "final_timeout", "final_return", "wall_s")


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
           "train_run": run_name(checkpoint),
           "train_scenario": first.get("train_scenario", ""),
           "train_human_model": first.get("train_human_model", ""),
           "scenario": setting["scenario"], "human_model": setting["human_model"],
           "n_humans": int(setting["n_humans"]), "noise": float(setting["noise"]),
           "robot_visible": bool(setting["robot_visible"]), "trials": trials,
           "episodes": episodes, "complete": episodes >= trials,
           "scale": config.get("scale", ""), "checkpoint": checkpoint,
           "look_ahead": _look_ahead(setting, config),
           "study_commit": recorded_commit(run_dir, config),
           **_timing_columns(run_dir)}
    stats = summary.get("metrics") or {}
    for name in metrics:
        entry = stats.get(name) or {}
        for suffix, key in (("", "mean"), ("_ci95", "ci95"), ("_count", "count")):
            value = entry.get(key)
            row[name + suffix] = math.nan if value is None else value
    return row


def _timing_columns(run_dir: Path) -> dict[str, Any]:
    """The setting's measured wall time (:mod:`socialzoo.utils.timing`): seconds summed over
    the processes that ran it, the episodes they timed (fewer than ``episodes`` when part
    ran before timings were recorded), first start and last write (UTC), and the CPU
    seconds they used (empty where a segment predates CPU records); all empty when the run
    has no record."""
    from socialzoo.utils.timing import read_timing

    timing = read_timing(run_dir)
    if not timing:
        return {"wall_s": "", "timed_episodes": "", "started_utc": "", "finished_utc": "",
                "cpu_s": ""}
    cpu = timing.get("cpu_s")
    return {"wall_s": round(timing["wall_s"], 3), "timed_episodes": timing["units"],
            "started_utc": timing["started_utc"], "finished_utc": timing["finished_utc"],
            "cpu_s": "" if cpu is None else round(cpu, 3)}


def _look_ahead(setting: Mapping, config: Mapping) -> str:
    """A value policy's look-ahead ("model" / "constant_velocity") as the summary records
    it, else as its config states it; "" when neither does (a policy without one, or a
    result written before the summaries recorded it)."""
    if setting.get("look_ahead"):
        return str(setting["look_ahead"])
    params = (config.get("policy") or {}).get("params") or {}
    return str(params.get("predictor") or "")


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
            "wall_s": trained_seconds(timings)}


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

#: The folder of a report holding its per-episode results, one ``<run>.csv.gz`` per trained
#: run (or baseline policy): every test episode the report rests on, as ``episodes.csv``
#: wrote it, with the run directory of its setting.
EPISODE_ARCHIVE = "episodes"
_STRING_COLUMNS = ("run_dir", "policy", "checkpoint", "train_scenario", "train_human_model",
                   "scenario", "human_model", "outcome", "setting_hash")
_INT_COLUMNS = ("n_humans", "trial", "seed", "steps")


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


def write_episode_archives(tests: Sequence[Mapping], out: Path, keep: Sequence[Path] = (),
                           drop: Iterable[str] = ()) -> list[Path]:
    """Write every episode of the settings ``tests`` (rows of :func:`collect`) into
    ``out/<run>.csv.gz`` (one file per trained run or baseline policy; gzip without a
    timestamp, so the same episodes give the same bytes), after the episodes of the archives
    ``keep`` (a written report's, read back beside new runs) of the same run, less those of
    the settings (run dirs) in ``drop``. Other archives in ``out`` are removed, except
    those in ``keep``. Returns the files written."""
    import gzip

    from socialzoo.utils.io import atomic_write_bytes

    dropped = set(drop)
    groups: dict[str, tuple[list[str], list[dict[str, str]]]] = {}
    names = {run_name(str(t["checkpoint"])) or str(t["policy"]) for t in tests}
    kept_archives = [Path(k) for k in keep]
    for path in kept_archives:
        name = path.name[:-len(".csv.gz")]
        if name not in names and path.parent.resolve() == out.resolve():
            # unchanged in place: a dropped setting's replacement has the same checkpoint,
            # so the same run name, which is in ``names``
            continue
        with gzip.open(path, "rt", newline="") as handle:
            reader = csv.DictReader(handle)
            rows = [r for r in reader if r["run_dir"] not in dropped]
            have, kept = groups.setdefault(name, (["run_dir"], []))
            have += [c for c in (reader.fieldnames or []) if c not in have]
            kept += rows
    for test in tests:
        columns, rows = _raw_episodes(Path(test["run_dir"]) / "episodes.csv",
                                      int(test["trials"]))
        name = run_name(str(test["checkpoint"])) or str(test["policy"])
        have, kept = groups.setdefault(name, (["run_dir"], []))
        have += [c for c in columns if c not in have]
        kept += [{"run_dir": str(test["run_dir"]), **r} for r in rows]
    written = []
    for name, (columns, rows) in sorted(groups.items()):
        if not rows:
            continue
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
    emptied = {out / f"{name}.csv.gz" for name, (_, rows) in groups.items() if not rows}
    spared = {k.resolve() for k in kept_archives if out / k.name not in emptied}
    for stale in sorted(out.glob("*.csv.gz")) if out.is_dir() else []:
        if stale not in written and stale.resolve() not in spared:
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
