"""A finding and its parts: comparisons within the tolerances, verdicts, and the reading of
a finding as text and Markdown."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from socialzoo.experiments.findings.pooling import (
    DIGITS,
    HIGHER_IS_BETTER,
    LABELS,
    NAMES,
    TOL_REL,
    TOL_UNIT,
    UNIT_METRICS,
    Stat,
)


@dataclass(frozen=True)
class Part:
    """One property a finding states and what our numbers say: ``holds`` is None when the
    population has no episodes for it."""

    text: str
    holds: bool | None
    detail: str


@dataclass
class Finding:
    """One claim of the study and what our results say about it."""

    number: int
    claim: str
    verdict: str
    evidence: str
    numbers: dict[str, Any] = field(default_factory=dict)
    parts: list[Part] = field(default_factory=list)
    population: str = ""
    beside: str = ""
    seeds: str = ""


def tolerance(metric: str, a: float, b: float) -> float:
    """The tie tolerance of comparing ``a`` and ``b`` on ``metric``."""
    if metric in UNIT_METRICS or metric == "ratio":
        return TOL_UNIT
    return TOL_REL * max(abs(a), abs(b))


def not_worse(metric: str, x: float, y: float) -> bool:
    """``x`` is not beaten by ``y`` on ``metric`` by more than the tolerance."""
    tol = tolerance(metric, x, y)
    if metric in HIGHER_IS_BETTER or metric == "ratio":
        return x >= y - tol
    return x <= y + tol


def _at_most(x: float, y: float) -> bool:
    """``x <= y`` up to the [0, 1] tolerance (success rates and their changes)."""
    return x <= y + TOL_UNIT


def _label(name: str) -> str:
    return LABELS.get(name, name)


def _digits(metric: str) -> int:
    return DIGITS.get(metric, 3)


def _stats_text(stats: Mapping[str, Stat], metric: str) -> str:
    return ", ".join(f"{_label(k)} {s.text(_digits(metric))}" for k, s in stats.items())


def _groups_text(metric: str, stats: Mapping[str, Stat]) -> str:
    return f"{NAMES.get(metric, metric)}: {_stats_text(stats, metric)}"


def rank_part(text: str, stats: Mapping[str, Stat], metric: str, who: str,
              best: bool = True) -> Part:
    """``who`` is the best (``best``) or the worst of ``stats`` on ``metric``, up to the
    tolerance."""
    have = {k: s for k, s in stats.items() if s.n}
    if who not in have or len(have) < 2:
        return Part(text, None, _groups_text(metric, stats))
    x = have[who].mean
    others = [s.mean for k, s in have.items() if k != who]
    holds = all(not_worse(metric, x, y) if best else not_worse(metric, y, x)
                for y in others)
    return Part(text, holds, _groups_text(metric, stats))


def _verdict(parts: Sequence[Part]) -> str:
    known = [p.holds for p in parts if p.holds is not None]
    if not known:
        return "no data"
    if all(known):
        return "reproduced"
    return "partly" if any(known) else "not"


def _finding(number: int, claim: str, population: str, parts: Sequence[Part],
             numbers: dict[str, Any], beside: str = "") -> Finding:
    evidence = "; ".join(f"{p.text}: {_mark(p.holds)} ({p.detail})" for p in parts)
    return Finding(number, claim, _verdict(parts), evidence, numbers, list(parts),
                   population, beside)


def _mark(holds: bool | None) -> str:
    return {True: "holds", False: "does not hold", None: "no data"}[holds]


def _no_data(number: int, claim: str, what: str) -> Finding:
    return Finding(number, claim, "no data", f"the results have no {what}",
                   population=what)


def _numbers(**groups: Mapping[str, Stat]) -> dict[str, Any]:
    return {name: {k: s.as_dict() for k, s in stats.items()} for name, stats in groups.items()}


def _fmt_values(values: Mapping[str, float], digits: int = 3) -> str:
    return ", ".join(f"{_label(k)} {v:+.{digits}f}" for k, v in values.items())


def reading(finding: Finding) -> str:
    """The finding's reading in one line: verdict, parts that hold, parts that do not."""
    known = [p for p in finding.parts if p.holds is not None]
    held = [p for p in known if p.holds]
    failed = [p.text for p in known if not p.holds]
    missing = [p.text for p in finding.parts if p.holds is None]
    line = f"**{finding.verdict}**"
    if known:
        line += f", {len(held)} of {len(known)} parts hold"
    if failed:
        line += "; not: " + "; ".join(failed)
    if missing:
        line += "; no data: " + "; ".join(missing)
    if finding.verdict == "no data":
        line += f" ({finding.evidence})"
    return line


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def findings_markdown(findings: Sequence[Finding]) -> str:
    """A Markdown summary table (one line per finding), then every finding's parts."""
    lines = ["| # | the paper's finding | ours |", "|---|---|---|"]
    lines += [f"| {f.number} | {_cell(f.claim)} | {_cell(reading(f))} |" for f in findings]
    for f in findings:
        lines += ["", f"## {f.number}. {f.claim}: {f.verdict}", ""]
        if f.population:
            lines += [f"Population: {f.population}.", ""]
        for p in f.parts:
            mark = {True: "holds", False: "**does not hold**", None: "no data"}[p.holds]
            lines.append(f"- {p.text}: {mark}. {p.detail}")
        if f.verdict == "no data" and not f.parts:
            lines.append(f"- {f.evidence}")
        if f.beside:
            lines += ["", f"Beside: {f.beside}"]
        if f.seeds:
            lines += ["", f"Over training seeds: {f.seeds}"]
    return "\n".join(lines) + "\n"

