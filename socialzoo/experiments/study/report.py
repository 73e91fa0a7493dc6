"""The study's report: tables of every test and training run, per-episode archives, the
findings, the figures, and the generated blocks of documents and model cards, from run
directories or from a committed report."""

from __future__ import annotations

import csv
import io
import json
import logging
import math
import os
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from socialzoo.experiments.study.figures import _Figures, _label
from socialzoo.experiments.study.plan import _csv_rows, _read_json

log = logging.getLogger(__name__)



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


def write_episode_archives(tests: Sequence[Mapping], out: Path,
                           keep: Sequence[Path] = ()) -> list[Path]:
    """Write every episode of the settings ``tests`` (rows of :func:`collect`) into
    ``out/<run>.csv.gz`` (one file per trained run or baseline policy; gzip without a
    timestamp, so the same episodes give the same bytes). Other archives in ``out`` are
    removed, except those in ``keep`` (a written report's, read back beside new runs).
    Returns the files written."""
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
    spared = {Path(k).resolve() for k in keep}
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
                      "`socialzoo/experiments/findings/` (its package docstring and "
                      "`checks.py`).\n\n" + findings_markdown(findings))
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



#: What makes two test rows the same test setting.
SETTING_KEY = ("policy", "checkpoint", "scenario", "human_model", "n_humans", "noise",
               "robot_visible")


def _load(runs_dirs: Sequence[str | os.PathLike]) -> tuple[list[dict], list[dict], list[dict],
                                                            bool, list[Path]]:
    """(tests, trains, episodes, from_runs, archives read) of the directories: run trees
    are collected (:func:`collect`), written reports read back (their tables and
    ``episodes/``). ValueError when a setting is both in a written report and a run tree
    (the report would count its episodes twice)."""
    committed = [Path(d) for d in runs_dirs if Path(d).is_dir() and is_committed_report(d)]
    trees = [d for d in runs_dirs if Path(d) not in committed]
    tests, trains = collect(trees) if trees else ([], [])
    episodes = []
    for row in tests:
        for raw in _raw_episodes(Path(row["run_dir"]) / "episodes.csv", row["trials"])[1]:
            episodes.append(parse_episode({"run_dir": row["run_dir"], **raw}))
    fresh = {tuple(row[k] for k in SETTING_KEY): row["run_dir"] for row in tests}
    archives: list[Path] = []
    for folder in committed:
        table = [_parse_table_row(r) for r in read_table(folder / "study_table.csv")]
        twice = sorted(f"{fresh[key]} (in {folder})" for key in
                       (tuple(row[k] for k in SETTING_KEY) for row in table) if key in fresh)
        if twice:
            raise ValueError(f"{len(twice)} test setting(s) are both in a run tree and in a "
                             f"written report (remove them from one): " + "; ".join(twice))
        tests += table
        if (folder / "training_table.csv").is_file():
            trains += read_table(folder / "training_table.csv")
        episodes += read_episode_archives(folder / EPISODE_ARCHIVE)
        archives += sorted((folder / EPISODE_ARCHIVE).glob("*.csv.gz"))
    return tests, trains, episodes, bool(trees), archives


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
    tests, trains, episodes, from_runs, read_archives = _load(runs_dirs)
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
                               out / EPISODE_ARCHIVE, keep=read_archives)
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
