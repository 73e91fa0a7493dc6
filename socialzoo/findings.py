"""The reference study's eight headline findings, checked against a study's test table.

:func:`check_findings` reads the rows of :func:`socialzoo.study.collect` (one per test
setting: policy, training scenario and human model, test scenario, human model, crowd
size, noise and every metric's mean) and returns one :class:`Finding` per headline claim
of the study (``../shared/spec/``), each with the numbers it rests on and a verdict:

* ``reproduced``: every part of the claim holds in our numbers;
* ``partly``: some parts hold;
* ``not``: none holds;
* ``no data``: the table lacks the settings the claim is about.

Averages are plain means over settings (every setting has the same number of trials).
The test blocks are told apart by their settings: the *main* matrix is trained policies
tested in CC and PT without noise; baselines are BP, SSP and ORCA; the unseen scenarios
PeT, RC and CN; the obstacle test CCSO; the noise test noise > 0. The claims and how each
is read:

1. SARL has the highest mean success of the trained policies and its failures are
   timeouts (collisions ≤ 10 % of its failures).
2. The baselines' success falls with density (5 → 25 humans), and by test model SFM is
   hardest, then HSFM, then ORCA.
3. Training in HS generalises best and PT worst: SARL's mean success over the main matrix
   and the unseen scenarios, by training scenario.
4. HSFM-trained policies have the shortest time to goal and path length (main matrix).
5. SFM-trained policies have the best social metrics (highest space compliance) and are
   the most robust to density (smallest success drop 5 → 25 humans).
6. ORCA-trained policies have the worst social metrics (lowest space compliance and
   minimum distance).
7. SARL trained in CC keeps its success with static obstacles: CCSO success ≥ 0.95 and
   within 0.05 of CC (partly: ≥ 0.8).
8. SARL trained in HS stays successful with measurement noise up to σ = 30 %: success at
   the largest σ ≥ 0.9 (partly: ≥ 0.7).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

TRAINED = ("cadrl", "lstm_rl", "lstm_rl_value", "sarl")
BASELINES = ("bp", "ssp", "orca")
MODELS = ("orca", "sfm", "hsfm")
TRAIN_SCENARIOS = ("cc", "pt", "hs")
UNSEEN = ("pet", "rc", "cn")
VERDICTS = ("reproduced", "partly", "not", "no data")

Row = Mapping[str, Any]


@dataclass
class Finding:
    """One headline claim of the study and what our table says about it."""

    number: int
    claim: str
    verdict: str
    evidence: str
    numbers: dict[str, Any] = field(default_factory=dict)


def _mean(rows: Iterable[Row], metric: str) -> float:
    values = [float(r[metric]) for r in rows
              if r.get(metric) is not None and math.isfinite(float(r[metric]))]
    return sum(values) / len(values) if values else math.nan


def _by(rows: Iterable[Row], key: str, metric: str) -> dict[str, float]:
    groups: dict[str, list[Row]] = defaultdict(list)
    for r in rows:
        groups[str(r[key])].append(r)
    return {k: _mean(v, metric) for k, v in sorted(groups.items())}


def _verdict(parts: Sequence[bool]) -> str:
    if all(parts):
        return "reproduced"
    return "partly" if any(parts) else "not"


def _fmt(values: Mapping[str, float], digits: int = 2) -> str:
    return ", ".join(f"{k} {v:.{digits}f}" for k, v in values.items())


def _select(rows: Sequence[Row], **where: Callable[[Any], bool]) -> list[Row]:
    return [r for r in rows if all(test(r.get(key)) for key, test in where.items())]


def _main(rows: Sequence[Row]) -> list[Row]:
    """Trained policies tested in CC / PT without noise (the main matrix)."""
    return _select(rows, policy=lambda p: p in TRAINED, scenario=lambda s: s in ("cc", "pt"),
                   noise=lambda x: float(x) == 0.0)


def _density_drop(rows: Sequence[Row], key: str) -> dict[str, float]:
    """Success at the smallest crowd minus success at the largest, per ``key`` value."""
    sizes = sorted({int(r["n_humans"]) for r in rows})
    if len(sizes) < 2:
        return {}
    low = _by([r for r in rows if int(r["n_humans"]) == sizes[0]], key, "success")
    high = _by([r for r in rows if int(r["n_humans"]) == sizes[-1]], key, "success")
    return {k: low[k] - high[k] for k in low if k in high}


def _no_data(number: int, claim: str, what: str) -> Finding:
    return Finding(number, claim, "no data", f"the table has no {what}")


def finding_1(rows: Sequence[Row]) -> Finding:
    claim = "SARL is the best trained policy; its failures are timeouts, not collisions"
    main = _main(rows)
    success = _by(main, "policy", "success")
    if "sarl" not in success or len(success) < 2:
        return _no_data(1, claim, "main-matrix settings of SARL and another trained policy")
    sarl = [r for r in main if r["policy"] == "sarl"]
    fail = 1.0 - _mean(sarl, "success")
    collision = _mean(sarl, "collision")
    best = max(success, key=success.get)
    timeouts_only = fail <= 1e-9 or collision <= 0.1 * fail
    return Finding(1, claim, _verdict([best == "sarl", timeouts_only]),
                   f"mean success: {_fmt(success, 3)}; SARL failure rate {fail:.3f}, of which "
                   f"collisions {collision:.3f}",
                   {"success": success, "sarl_failure": fail, "sarl_collision": collision})


def finding_2(rows: Sequence[Row]) -> Finding:
    claim = ("baselines' success falls with density; SFM is the hardest test model, then "
             "HSFM, then ORCA")
    base = _select(rows, policy=lambda p: p in BASELINES, noise=lambda x: float(x) == 0.0,
                   scenario=lambda s: s in ("cc", "pt"))
    if not base:
        return _no_data(2, claim, "baseline settings")
    drop = _density_drop(base, "policy")
    by_model = _by(base, "human_model", "success")
    falls = bool(drop) and all(d > 0 for d in drop.values())
    order = all(m in by_model for m in MODELS) and \
        by_model["sfm"] < by_model["hsfm"] < by_model["orca"]
    return Finding(2, claim, _verdict([falls, order]),
                   f"success drop from the smallest to the largest crowd: {_fmt(drop)}; "
                   f"mean success by test model: {_fmt(by_model)}",
                   {"density_drop": drop, "success_by_test_model": by_model})


def finding_3(rows: Sequence[Row]) -> Finding:
    claim = "training in HS generalises best, training in PT worst (SARL)"
    sarl = _select(rows, policy=lambda p: p == "sarl", noise=lambda x: float(x) == 0.0,
                   scenario=lambda s: s in ("cc", "pt", *UNSEEN))
    by_train = _by([r for r in sarl if r.get("train_scenario")], "train_scenario", "success")
    if not all(s in by_train for s in TRAIN_SCENARIOS):
        return _no_data(3, claim, "SARL settings of all three training scenarios")
    spl = _by([r for r in sarl if r.get("train_scenario")], "train_scenario", "spl")
    hs_best = by_train["hs"] >= max(by_train["cc"], by_train["pt"])
    pt_worst = by_train["pt"] <= min(by_train["cc"], by_train["hs"])
    return Finding(3, claim, _verdict([hs_best, pt_worst]),
                   f"SARL mean success by training scenario (CC, PT and unseen tests): "
                   f"{_fmt(by_train, 3)}; SPL: {_fmt(spl, 3)}",
                   {"success_by_train_scenario": by_train, "spl_by_train_scenario": spl})


def _by_training_model(rows: Sequence[Row], number: int, claim: str,
                       parts: Sequence[tuple[str, str, Callable, str]],
                       extra: tuple[str, Callable[[list[Row]], dict[str, float]],
                                    Callable[[dict[str, float]], str], int] | None = None
                       ) -> Finding:
    """A claim about policies grouped by training model (main matrix): each part is
    (metric, label, pick (``min``/``max``), the model it should pick); ``extra`` adds a
    computed quantity (name, compute, pick, digits) judged the same way."""
    main = [r for r in _main(rows) if r.get("train_human_model")]
    groups = {metric: _by(main, "train_human_model", metric) for metric, *_ in parts}
    if not all(m in groups[parts[0][0]] for m in MODELS):
        return _no_data(number, claim, "trained policies of all three training models")
    checks = [pick(groups[metric], key=groups[metric].get) == model
              for metric, _, pick, model in parts]
    evidence = [f"{label} by training model: {_fmt(groups[metric])}"
                for metric, label, _, _ in parts]
    numbers: dict[str, Any] = dict(groups)
    if extra is not None:
        name, compute, judge, digits = extra
        values = compute(main)
        checks.append(judge(values))
        evidence.append(f"{name}: {_fmt(values, digits)}")
        numbers[name.split(" (")[0].replace(" ", "_")] = values
    return Finding(number, claim, _verdict(checks), "; ".join(evidence), numbers)


def finding_4(rows: Sequence[Row]) -> Finding:
    return _by_training_model(
        rows, 4, "HSFM-trained policies reach the goal fastest, on the shortest paths",
        [("time_to_goal", "time to goal (s)", min, "hsfm"),
         ("path_length", "path length (m)", min, "hsfm")])


def finding_5(rows: Sequence[Row]) -> Finding:
    def sfm_most_robust(drop: dict[str, float]) -> bool:
        return bool(drop) and min(drop, key=drop.get) == "sfm"

    return _by_training_model(
        rows, 5, "SFM-trained policies have the best social metrics and density robustness",
        [("space_compliance", "space compliance", max, "sfm")],
        ("density drop (success, smallest to largest crowd)",
         lambda main: _density_drop(main, "train_human_model"), sfm_most_robust, 3))


def finding_6(rows: Sequence[Row]) -> Finding:
    return _by_training_model(
        rows, 6, "ORCA-trained policies have the worst social metrics",
        [("space_compliance", "space compliance", min, "orca"),
         ("min_distance", "minimum distance (m)", min, "orca")])


def finding_7(rows: Sequence[Row]) -> Finding:
    claim = "policies are robust to static obstacles (SARL trained in CC, tested in CCSO)"
    sarl = _select(rows, policy=lambda p: p == "sarl", train_scenario=lambda s: s == "cc",
                   noise=lambda x: float(x) == 0.0)
    ccso = [r for r in sarl if r["scenario"] == "ccso"]
    cc = [r for r in sarl if r["scenario"] == "cc"
          and {int(r["n_humans"])} & {int(o["n_humans"]) for o in ccso}
          and r["human_model"] in {o["human_model"] for o in ccso}]
    if not ccso or not cc:
        return _no_data(7, claim, "CC-trained SARL settings in both CC and CCSO")
    with_obstacles, without = _mean(ccso, "success"), _mean(cc, "success")
    full = with_obstacles >= 0.95 and with_obstacles >= without - 0.05
    verdict = "reproduced" if full else ("partly" if with_obstacles >= 0.8 else "not")
    return Finding(7, claim, verdict,
                   f"SARL (trained in CC) success in CCSO {with_obstacles:.3f}, in CC "
                   f"{without:.3f}; time to goal {_mean(ccso, 'time_to_goal'):.1f} s vs "
                   f"{_mean(cc, 'time_to_goal'):.1f} s",
                   {"success_ccso": with_obstacles, "success_cc": without})


def finding_8(rows: Sequence[Row]) -> Finding:
    claim = "policies are robust to measurement noise up to 30 % (SARL trained in HS)"
    sarl = _select(rows, policy=lambda p: p == "sarl", train_scenario=lambda s: s == "hs",
                   scenario=lambda s: s in ("cc", "pt"))
    noisy = [r for r in sarl if float(r["noise"]) > 0.0]
    if not noisy:
        return _no_data(8, claim, "noisy tests of HS-trained SARL")
    sigmas = sorted({float(r["noise"]) for r in noisy})
    crowd = {int(r["n_humans"]) for r in noisy}
    by_sigma = {f"{s:g}": _mean([r for r in sarl if float(r["noise"]) == s
                                 and int(r["n_humans"]) in crowd], "success")
                for s in [0.0, *sigmas]}
    at_max = by_sigma[f"{sigmas[-1]:g}"]
    verdict = "reproduced" if at_max >= 0.9 else ("partly" if at_max >= 0.7 else "not")
    return Finding(8, claim, verdict, f"SARL (trained in HS) success by σ: {_fmt(by_sigma, 3)}",
                   {"success_by_noise": by_sigma})


CHECKS = (finding_1, finding_2, finding_3, finding_4, finding_5, finding_6, finding_7,
          finding_8)


def check_findings(rows: Sequence[Row]) -> list[Finding]:
    """The eight findings, in the study's order, against the test table ``rows``."""
    return [check(rows) for check in CHECKS]


def findings_markdown(findings: Sequence[Finding]) -> str:
    """A Markdown table of the findings (claim, verdict, our numbers)."""
    lines = ["| # | the study's finding | ours | numbers |", "|---|---|---|---|"]
    for f in findings:
        lines.append(f"| {f.number} | {f.claim} | **{f.verdict}** | {f.evidence} |")
    return "\n".join(lines) + "\n"
