"""Shipping a trained policy: its ``best.pt``, validation curve and a model card.

:func:`ship` copies a finished ``train.py`` run's ``checkpoints/best.pt`` and
``validation.csv`` to a destination folder and writes ``MODEL_CARD.md`` from the run's
resolved ``config.yaml`` and ``summary.json``: the setting (policy, training scenario,
human model, crowd size, seed, env options), the schedule actually used (marked reduced
when the study's ``scale`` is below 1), the wall time, which episode ``best.pt`` is, the
validation curve and the final evaluation. ``python -m socialzoo.study ship RUN_DIR ...
--out checkpoints/<folder>`` ships many runs at once (one sub-folder each).
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from socialzoo.utils.io import atomic_write_text
from socialzoo.utils.run_dirs import recorded_commit, trained_seconds

POLICY_NAMES = {"cadrl": "CADRL", "sarl": "SARL", "lstm_rl": "LSTM-RL (actor-critic)",
                "lstm_rl_value": "LSTM-RL (value-based)"}
MODEL_NAMES = {"orca": "ORCA", "sfm": "SFM", "hsfm": "HSFM", "hsfm_original": "HSFM (original)"}
#: the reference schedule's episode counts (conf/train.yaml at scale 1)
REFERENCE = {"il_episodes": 3000, "rl_episodes": 10000}


def _load_run(run_dir: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    summary_path, config_path = run_dir / "summary.json", run_dir / "config.yaml"
    if not summary_path.is_file():
        raise FileNotFoundError(f"{run_dir} has no summary.json: the run has not finished")
    if not (run_dir / "checkpoints" / "best.pt").is_file():
        raise FileNotFoundError(f"{run_dir} has no checkpoints/best.pt")
    summary = json.loads(summary_path.read_text())
    if "final_evaluation" not in summary:
        raise ValueError(f"{summary_path} is not a train.py summary (no final_evaluation)")
    config = OmegaConf.to_container(OmegaConf.load(config_path)) \
        if config_path.is_file() else {}
    return summary, config or {}


def _validation_rows(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        return []
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _num(value: Any, digits: int = 2) -> str:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return "–"
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def _schedule(config: Mapping[str, Any], policy: str) -> str:
    il, train, ac = config.get("il") or {}, config.get("train") or {}, config.get("ac") or {}
    scale = float(config.get("scale", 1.0) or 1.0)
    il_eps, rl_eps = il.get("episodes", "?"), train.get("episodes", "?")
    head = (f"**reduced schedule (study scale {scale:g})**" if scale < 1.0
            else "**the reference schedule**")
    text = (f"{head}: {il_eps} imitation episodes (reference {REFERENCE['il_episodes']:,}), "
            f"{il.get('epochs', '?')} IL epochs at lr {il.get('lr', '?')}, {rl_eps} RL episodes "
            f"(reference {REFERENCE['rl_episodes']:,})")
    if policy == "lstm_rl":
        text += (f" of clipped PPO with GAE ({ac.get('episodes_per_batch', '?')} episodes per "
                 f"batch, {ac.get('epochs', '?')} epochs, minibatch "
                 f"{ac.get('minibatch_size', '?')}, Adam {ac.get('lr', '?')}, λ "
                 f"{ac.get('gae_lambda', '?')}, clip {ac.get('clip_epsilon', '?')})")
    else:
        text += (f" (ε {train.get('epsilon_start', '?')} → {train.get('epsilon_end', '?')} over "
                 f"{train.get('epsilon_decay', '?')}, SGD lr {train.get('lr', '?')} momentum "
                 f"{train.get('momentum', '?')}, {train.get('batches_per_episode', '?')} batches "
                 f"of {train.get('batch_size', '?')} per episode, target network every "
                 f"{train.get('target_update_interval', '?')} episodes)")
    return text


def model_card(run_dir: str | os.PathLike, shipped_as: str | os.PathLike) -> str:
    """The Markdown model card of the finished run ``run_dir``, shipped at ``shipped_as``."""
    run_dir = Path(run_dir)
    summary, config = _load_run(run_dir)
    policy = str(summary.get("policy") or (config.get("policy") or {}).get("name", "?"))
    scenario = str((config.get("scenario") or {}).get("name", "?"))
    model = str((config.get("human_model") or {}).get("name", "?"))
    n, seed = config.get("n_humans", "?"), config.get("seed", "?")
    env = config.get("env") or {}
    timings = summary.get("timings_s") or {}
    wall = trained_seconds(timings)
    final = summary.get("final_evaluation") or {}
    checkpoint = Path(shipped_as) / "best.pt"
    humans = f"{n} {MODEL_NAMES.get(model, model)} human" + ("" if n == 1 else "s")
    seen = {True: "visible", False: "invisible"}.get(env.get("robot_visible"), "?")
    best = summary.get("best_episode", "?")
    precision = (config.get("train") or {}).get("precision", "float32")
    best_text = ("the imitation-learning weights (no RL validation beat them)" if best == 0
                 else f"the weights of RL episode {best}")
    lines = [
        f"# {POLICY_NAMES.get(policy, policy)}, trained in {scenario.upper()} with {humans} "
        f"(seed {seed})", "",
        f"    python evaluate.py policy={policy} checkpoint={checkpoint.as_posix()} "
        "scenario=cc n_humans=15", "",
        f"* **Setting**: `policy={policy}`, scenario `{scenario}`, human model `{model}`, "
        f"{humans}, seed {seed}; robot {seen} to the humans, reward mode "
        f"`{env.get('reward_mode', '?')}`, human substep {env.get('human_dt', '?')} s"
        + ("" if precision == "float32" else
           f"; optimizer batches in {precision} (`+train.precision={precision}`), action "
           "selection in float32") + ".",
        f"* **Schedule**: {_schedule(config, policy)}.",
        f"* **Wall time**: {wall / 60:.1f} min of training (imitation and RL, summed over "
        f"resumed segments; CPU stolen by the host in the last segment: "
        f"{_num(100 * (timings.get('cpu_steal_fraction_this_session') or 0.0), 0)} %).",
        f"* **This file**: `best.pt` = {best_text}, best validation return "
        f"{_num(summary.get('best_validation_return'), 3)}; `validation.csv` = the greedy "
        "validations in the training env (episode 0: after imitation).",
        f"* **Final evaluation** of `best.pt` ({final.get('episodes', '?')} fresh training-env "
        f"episodes): success {_num(final.get('success'))}, collision "
        f"{_num(final.get('collision'))}, timeout {_num(final.get('timeout'))}, return "
        f"{_num(final.get('return'), 3)}, time to goal {_num(final.get('time_to_goal'), 1)} s.",
    ]
    rows = _validation_rows(run_dir / "validation.csv")
    if rows:
        lines += ["", "  | episode | success | collision | timeout | return | time to goal (s) |",
                  "  |---|---|---|---|---|---|"]
        lines += [f"  | {r.get('episode', '?')} | {_num(r.get('success'))} | "
                  f"{_num(r.get('collision'))} | {_num(r.get('timeout'))} | "
                  f"{_num(r.get('return'), 3)} | {_num(r.get('time_to_goal'), 1)} |"
                  for r in rows]
    commit = recorded_commit(run_dir, config)
    source = ("the run config's `study_commit`" if config.get("study_commit")
              else "the code version in the run's `identity.json`")
    code = f" at commit `{commit}` ({source})" if commit else ""
    lines += ["", f"Trained{code}; card generated by `python -m socialzoo.study ship` from "
              f"`{_run_label(run_dir)}`."]
    return "\n".join(lines) + "\n"


def _run_label(run_dir: Path) -> str:
    """How a card names its run: relative to the working directory when inside it, else
    from its ``runs/`` folder on (never a machine's absolute path)."""
    try:
        return run_dir.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        parts = run_dir.parts
        start = max((i for i, part in enumerate(parts) if part == "runs"), default=len(parts) - 1)
        return Path(*parts[start:]).as_posix()


SCENARIO_NAMES = {"pet": "PeT"}
#: Markers of a card's generated test table.
TABLE_START = "<!-- generated: test results"
TABLE_END = "<!-- end: test results -->"
_ORDER = {"cc": 0, "pt": 1, "pet": 2, "rc": 3, "cn": 4, "ccso": 5, "orca": 0, "sfm": 1,
          "hsfm": 2}


def test_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown test table of one policy from its test results ``rows`` (per-episode
    or per-setting, :func:`socialzoo.experiments.findings.pooled`): one line per setting (scenario,
    human model, crowd size, noise), success with its count, success-only metrics over the
    successful episodes. ValueError without rows."""
    from socialzoo.experiments.findings import pooled

    if not rows:
        raise ValueError("test_table needs the test results of at least one setting")
    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for row in rows:
        key = (str(row["scenario"]), str(row["human_model"]), int(float(row["n_humans"])),
               float(row["noise"]), str(row.get("robot_visible")) in ("True", "1", "1.0"))
        groups.setdefault(key, []).append(row)
    lines = ["  | scenario | humans | model | σ | success | collision | timeout | "
             "time to goal (s) | path (m) | return | space compliance |",
             "  |---|---|---|---|---|---|---|---|---|---|---|"]
    for key in sorted(groups, key=lambda k: (not k[4], _ORDER.get(k[0], 9), k[0], k[3],
                                             _ORDER.get(k[1], 9), k[1], k[2])):
        scenario, model, n, noise, visible = key
        group = groups[key]
        success = pooled(group, "success")
        cells = [SCENARIO_NAMES.get(scenario, scenario.upper()), str(n),
                 MODEL_NAMES.get(model, model) + ("" if visible else " (robot unseen)"),
                 f"{noise:g}",
                 f"{success.mean:.2f} ({round(success.mean * success.n)}/{success.n})"]
        for metric, digits in (("collision", 2), ("timeout", 2), ("time_to_goal", 1),
                               ("path_length", 1), ("discounted_return", 3),
                               ("space_compliance", 2)):
            cells.append(_num(pooled(group, metric).mean, digits))
        lines.append("  | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def with_test_table(card: str, table: str, source: str = "") -> str:
    """``card`` with its generated test-results block replaced by ``table`` (appended when
    the card has none)."""
    head = (f"{TABLE_START}{' from ' + source if source else ''} by `python -m "
            "socialzoo.study report ... --cards`; do not edit -->\n")
    block = (head + "* **Tests** (the study's protocol: robot visible, substep 0.01 s, trial k "
             "seeded 1000 + k; success-only metrics over the successful episodes):\n\n"
             + table + TABLE_END)
    i, j = card.find(TABLE_START), card.find(TABLE_END)
    if i >= 0 and j > i:
        return card[:i] + block + card[j + len(TABLE_END):]
    return card.rstrip("\n") + "\n\n" + block + "\n"


def ship(run_dir: str | os.PathLike, dest: str | os.PathLike) -> Path:
    """Copy ``best.pt`` and ``validation.csv`` of ``run_dir`` into ``dest`` and write its
    ``MODEL_CARD.md``; returns ``dest``. Raises FileNotFoundError for an unfinished run."""
    run_dir, dest = Path(run_dir), Path(dest)
    card = model_card(run_dir, dest)  # validates the run before anything is written
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(run_dir / "checkpoints" / "best.pt", dest / "best.pt")
    if (run_dir / "validation.csv").is_file():
        shutil.copyfile(run_dir / "validation.csv", dest / "validation.csv")
    previous = dest / "MODEL_CARD.md"
    if previous.is_file():  # keep the test table a report wrote into the card
        text = previous.read_text()
        i, j = text.find(TABLE_START), text.find(TABLE_END)
        if i >= 0 and j > i:
            card = card.rstrip("\n") + "\n\n" + text[i:j + len(TABLE_END)] + "\n"
    atomic_write_text(previous, card)
    return dest
