"""The paper's findings, one check each (:data:`CHECKS`).

1. **SARL is the best policy** (main matrix, by policy). Paper: "SARL policies present the
   highest success rate and they are much less sensitive to an increase in the crowd
   density [...] all episode failures are due to exceeding the maximum time limit, not to
   collisions. [...] SARL features the lowest mean time to goal while maintaining a space
   compliance comparable to that of the other policies. The number of humans does not
   affect the performance of SARL in terms of SPL, while it does for the other policies.
   [...] SARL policies show the lowest acceleration and jerk norms, while maintaining the
   highest minimum distance to humans" and "SARL policies are the ones yielding the best
   [discounted return]". Parts: highest success; smallest success drop 5 → 25 humans;
   every policy's failures are timeouts; lowest time to goal; space compliance within
   ROBUST of every other policy's; SPL change 5 → 25 within ROBUST and the smallest;
   lowest acceleration; lowest jerk; highest minimum distance; highest return.
2. **Baselines** (BP, SSP, ORCA in CC and PT, all test models; SARL and the trained
   policies on the main matrix). Paper: "baseline policies report a significant lower
   success rate, especially when the number of humans is increased"; "the space compliance
   and minimum distance to humans of all baseline policies are considerably lower with
   respect to the trained policies"; "for the baseline policies the SFM seems to be the
   most challenging testing model, followed by the HSFM and then by ORCA". Parts: every
   baseline's success falls 5 → 25 humans; success by test model SFM ≤ HSFM ≤ ORCA; every
   baseline's success below SARL's; every baseline's space compliance and minimum distance
   below every trained policy's (two parts).
3. **Training scenario** (SARL on the main matrix, by training scenario). Paper: "The hybrid
   scenario yields the best performance in terms of time to goal. It also achieves a 100%
   success rate, as the CC scenario. [...] HS and CC have very similar performance in terms
   of SPL, while PT is slightly worse [...] the hybrid scenario yields the navigation
   policies with the lowest acceleration and jerk and the largest space compliance" and
   "the hybrid scenario is the one yielding [...] highest return". Parts: HS lowest time to
   goal; HS and CC success ≥ NEAR_ALL; HS and CC SPL within ROBUST and PT's the lowest;
   HS lowest acceleration; HS lowest jerk; HS highest space compliance; HS highest return.
4. **HSFM-trained policies navigate best** (SARL-HS, by training model; the same parts on
   all trained policies of the main matrix are printed beside). Paper: "shorter path
   lengths and time to goal are observed for policies trained in HSFM"; "The HSFM is the
   motion model yielding the policy with highest return". Parts: HSFM shortest path;
   HSFM lowest time to goal; HSFM highest return.
5. **SFM-trained policies are the most social** (SARL-HS by training model; all policies
   beside). Paper: "training in SFM leads to a higher space compliance, with lower
   acceleration and jerk, and more robustness with respect to the number of humans in the
   scene". Parts: SFM highest space compliance; lowest acceleration; lowest jerk; smallest
   success drop 5 → 25 humans.
6. **ORCA-trained policies are the least social** (SARL-HS by training model; all policies
   beside). Paper: "Navigation policies trained in ORCA result in trajectories with the
   worst space compliance, acceleration and jerk" and "training in ORCA returns policies
   that are less socially compliant, showing higher acceleration and jerk"; the minimum
   distance is the paper's fourth social metric. Parts: ORCA lowest space compliance;
   lowest minimum distance; highest acceleration; highest jerk. (The paper's "especially
   in crowded environments" is a shape of the curves and is not checked.)
7. **Static obstacles** (SARL trained in CC with HSFM humans, tested in CC and CCSO with
   HSFM humans at the same crowd sizes). Paper: "When testing in CCSO, the navigation
   policy shows a 100% success rate [...] the time to goal and speed slightly get worse
   [...] in terms of social metrics the performance does not deteriorate significantly".
   Parts: CCSO success ≥ NEAR_ALL; CCSO time to goal at most SLIGHT above CC's; speed at
   most SLIGHT below; space compliance within ROBUST of CC's; minimum distance,
   acceleration and jerk within SLIGHT of CC's (worse side only; three parts).
8. **Measurement noise** (SARL trained in HS, CC and PT, 15 HSFM humans; the reference is
   σ = 0 on exactly those settings). Paper: "the policies achieve a very high success rate
   also with significant noise. The space compliance is essentially insensitive to noise
   [...] the overall performance remains more than acceptable even for extremely high
   noise levels (up to 30%)". Parts: success ≥ VERY_HIGH at every σ; success at the
   largest σ within ROBUST of σ = 0; space compliance within ROBUST of σ = 0 at every σ.
   ("The other metrics drop as noise increases" describes a degradation and is not
   checked.)
9. **Cross-scenario** (SARL trained in CC tested in PT, "CC-on-PT", against trained in PT
   tested in CC, "PT-on-CC"; all training and test models). Paper: "training on CC leads
   to policies with perfect success rate, low time to goal and high SPL, training on PT
   yields poorer performance on the CC scenario in terms of navigation metrics. On the
   other hand, training on PT yields better performance according to all social metrics".
   Parts: CC-on-PT success, time to goal and SPL better; PT-on-CC space compliance,
   minimum distance, acceleration and jerk better (seven parts).
10. **Unseen scenarios** (SARL of the 9 training settings tested in PeT, RC and CN with
    HSFM humans, by training scenario). Paper: "training in HS yields policies with better
    performance in terms of navigation efficiency (higher success rate, speed and SPL,
    lower time to goal) in the previously unseen scenarios [...] Policies trained only in
    CC or in PT [...] achieve a lower success rate with respect to that obtained during
    tests in CC and PT [...] PT confirms to be a less suitable environment for training".
    Parts: HS highest success, speed and SPL, lowest time to goal; PT lowest success; CC-
    and PT-trained SARL succeed less in the unseen scenarios than on the main matrix.
11. **Cross-model generalisation** (SARL-HS tested in CC; "X-on-Y" = trained in X, tested
    in Y, over the same policy tested in X, pooled over crowd sizes). Paper: "policies
    trained in a force-based motion model and tested in ORCA [...] demonstrate higher space
    compliance [...] (a ratio greater than one) [...] the SFM-on-ORCA and HSFM-on-ORCA
    ratios are less than one [acceleration] [...] the ORCA-trained policy shows higher
    acceleration when tested in SFM or HSFM". Parts: SFM- and HSFM-on-ORCA space
    compliance ratio ≥ 1; their acceleration ratio ≤ 1; ORCA-on-SFM and ORCA-on-HSFM
    acceleration ratio ≥ 1 (ties within TOL_UNIT of 1 count).
12. **The training model matters more than the test model** (SARL-HS on the main matrix).
    Paper: "the boxplots of the first row are very similar, indicating that the testing
    human motion model has a limited impact [...] much larger differences are observed in
    the second row, suggesting that the training human motion model affects more
    significantly the performance" and "the choice is more critical during training than
    testing". Parts, one per metric of the figure (path length, time to goal, space
    compliance, acceleration, jerk): the spread (max − min) of the means by training model
    exceeds the spread by test model by more than the tolerance.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from collections.abc import Callable, Mapping, Sequence
from typing import Any

# the package's own helpers (underscored: not part of its public API)
from socialzoo.experiments.findings.parts import (
    Finding,
    Part,
    _at_most,
    _digits,
    _finding,
    _fmt_values,
    _groups_text,
    _label,
    _mark,
    _no_data,
    _numbers,
    _verdict,
    not_worse,
    rank_part,
    tolerance,
)
from socialzoo.experiments.findings.pooling import (
    BASELINES,
    CELL,
    COLLISION_SHARE,
    HIGHER_IS_BETTER,
    MODELS,
    NAMES,
    NEAR_ALL,
    ROBUST,
    SLIGHT,
    TOL_UNIT,
    TRAIN_SCENARIOS,
    TRAINED,
    UNIT_METRICS,
    UNSEEN,
    VERY_HIGH,
    Row,
    Stat,
    _in,
    _key,
    _n,
    _noise,
    _noiseless,
    _select,
    _visible,
    by,
    density_change,
    first_seeds,
    main_matrix,
    matched,
    pooled,
    sarl_hs,
    train_seed,
    training_settings,
)


def finding_1(rows: Sequence[Row]) -> Finding:
    claim = ("SARL is the best policy (success, density, time to goal, SPL, acceleration, "
             "jerk, minimum distance, return); every policy's failures are timeouts")
    main = matched(main_matrix(rows), "policy", CELL)
    policies = {_key(r, "policy") for r in main}
    if "sarl" not in policies or len(policies) < 2:
        return _no_data(1, claim, "main-matrix settings that SARL and another trained "
                                  "policy share")
    stat = {m: by(main, "policy", m) for m in
            ("success", "collision", "timeout", "time_to_goal", "space_compliance",
             "average_acceleration", "average_jerk", "min_distance", "discounted_return")}
    drop = density_change(main, "policy", "success")
    spl_change = density_change(main, "policy", "spl")
    parts = [rank_part("SARL has the highest success", stat["success"], "success", "sarl")]
    parts.append(Part(
        "SARL's success is the least sensitive to density (drop from the smallest to the "
        "largest crowd)",
        None if "sarl" not in drop else all(_at_most(drop["sarl"], d)
                                            for d in drop.values()),
        f"success drop: {_fmt_values(drop)}"))
    timeouts = {}
    details = []
    for policy, success in stat["success"].items():
        failure = 1.0 - success.mean
        collision = stat["collision"][policy].mean
        timeouts[policy] = failure <= 1e-12 or collision <= COLLISION_SHARE * failure
        details.append(f"{_label(policy)} failures {failure:.3f} of {success.n}, "
                       f"collisions {collision:.3f}")
    parts.append(Part("every policy's failures are timeouts (collisions ≤ 10 % of failures)",
                      all(timeouts.values()), "; ".join(details)))
    parts.append(rank_part("SARL has the lowest time to goal", stat["time_to_goal"],
                           "time_to_goal", "sarl"))
    sc = {k: s for k, s in stat["space_compliance"].items() if s.n}
    parts.append(Part(
        "SARL's space compliance is comparable to the others' (within 0.05)",
        None if "sarl" not in sc else all(abs(sc["sarl"].mean - s.mean) <= ROBUST
                                          for s in sc.values()),
        _groups_text("space_compliance", stat["space_compliance"])))
    parts.append(Part(
        "the number of humans does not affect SARL's SPL (change ≤ 0.05), and affects it "
        "least",
        None if "sarl" not in spl_change else (
            abs(spl_change["sarl"]) <= ROBUST
            and all(abs(spl_change["sarl"]) <= abs(c) + TOL_UNIT for c in spl_change.values())),
        f"SPL drop: {_fmt_values(spl_change)}"))
    parts += [rank_part("SARL has the lowest acceleration", stat["average_acceleration"],
                        "average_acceleration", "sarl"),
              rank_part("SARL has the lowest jerk", stat["average_jerk"], "average_jerk",
                        "sarl"),
              rank_part("SARL keeps the largest minimum distance", stat["min_distance"],
                        "min_distance", "sarl"),
              rank_part("SARL has the highest return", stat["discounted_return"],
                        "discounted_return", "sarl")]
    numbers = _numbers(**stat)
    numbers.update(success_drop=drop, spl_drop=spl_change, failures_are_timeouts=timeouts)
    return _finding(1, claim, _population(main, "main matrix (trained policies, 9 training x "
                                                "6 test settings)", matched_on=True),
                    parts, numbers)


def _population(rows: Sequence[Row], what: str, matched_on: bool = False) -> str:
    settings = {tuple(_key(r, k) for k in ("policy", "train_scenario", "train_human_model",
                                            "scenario", "human_model", "n_humans", "noise"))
                for r in rows}
    episodes = pooled(rows, "success").n
    text = f"{what}: {len(settings)} settings, {episodes} episodes"
    if matched_on:
        text += ("; matched, every group on the same settings, trained in "
                 f"{training_settings(rows)}")
    return text


def finding_2(rows: Sequence[Row]) -> Finding:
    claim = ("baselines succeed less than SARL, fall with density, are less social than the "
             "trained policies; SFM is the hardest test model, then HSFM, then ORCA")
    base = _select(_noiseless(rows), policy=_in(*BASELINES), scenario=_in("cc", "pt"),
                   human_model=_in(*MODELS))
    if not base:
        return _no_data(2, claim, "baseline settings in CC or PT")
    main = main_matrix(rows)
    drop = density_change(base, "policy", "success")
    by_model = by(base, "human_model", "success")
    parts = [Part("every baseline's success falls with density (by more than 0.02)",
                  all(d > TOL_UNIT for d in drop.values()) if drop else None,
                  f"success drop: {_fmt_values(drop)}")]
    have = {k: s.mean for k, s in by_model.items() if s.n}
    parts.append(Part(
        "success by test model: SFM lowest, then HSFM, then ORCA",
        None if not all(m in have for m in MODELS) else (
            _at_most(have["sfm"], have["hsfm"])
            and _at_most(have["hsfm"], have["orca"])),
        _groups_text("success", by_model)))
    success = by(base + _select(main, policy=_in("sarl")), "policy", "success")
    parts.append(rank_part("every baseline's success is below SARL's", success, "success",
                           "sarl"))
    stats: dict[str, dict[str, Stat]] = {"success": success}
    for metric, text in (("space_compliance", "space compliance"),
                         ("min_distance", "minimum distance")):
        groups = by(base + main, "policy", metric)
        stats[metric] = groups
        b = [s.mean for k, s in groups.items() if k in BASELINES and s.n]
        t = [s.mean for k, s in groups.items() if k in TRAINED and s.n]
        parts.append(Part(f"every baseline's {text} is below every trained policy's",
                          None if not (b and t) else all(not_worse(metric, y, x)
                                                         for x in b for y in t),
                          _groups_text(metric, groups)))
    numbers = _numbers(success_by_test_model=by_model, **stats)
    numbers["success_drop"] = drop
    return _finding(2, claim, _population(base, "baselines BP, SSP, ORCA in CC and PT"),
                    parts, numbers)


def finding_3(rows: Sequence[Row]) -> Finding:
    claim = ("training in HS gives SARL the best time to goal, acceleration, jerk, space "
             "compliance and return; HS and CC reach 100 % success; PT has the lowest SPL")
    sarl = matched(_select(main_matrix(rows), policy=_in("sarl")), "train_scenario",
                   [k for k in CELL if k != "train_scenario"])
    if {_key(r, "train_scenario") for r in sarl} != set(TRAIN_SCENARIOS):
        return _no_data(3, claim, "main-matrix SARL settings of all three training scenarios "
                                  "with a training model in common")
    metrics = ("success", "time_to_goal", "spl", "average_acceleration", "average_jerk",
               "space_compliance", "discounted_return")
    stat = {m: by(sarl, "train_scenario", m) for m in metrics}
    s, spl = stat["success"], stat["spl"]
    parts = [rank_part("HS has the lowest time to goal", stat["time_to_goal"], "time_to_goal",
                       "hs"),
             Part("HS and CC reach 100 % success (≥ 0.98)",
                  s["hs"].mean >= NEAR_ALL and s["cc"].mean >= NEAR_ALL,
                  _groups_text("success", s)),
             Part("HS and CC have similar SPL (within 0.05), PT the lowest",
                  None if not all(spl[k].n for k in TRAIN_SCENARIOS) else (
                      abs(spl["hs"].mean - spl["cc"].mean) <= ROBUST
                      and rank_part("", spl, "spl", "pt", best=False).holds is True),
                  _groups_text("spl", spl)),
             rank_part("HS has the lowest acceleration", stat["average_acceleration"],
                       "average_acceleration", "hs"),
             rank_part("HS has the lowest jerk", stat["average_jerk"], "average_jerk", "hs"),
             rank_part("HS has the largest space compliance", stat["space_compliance"],
                       "space_compliance", "hs"),
             rank_part("HS has the highest return", stat["discounted_return"],
                       "discounted_return", "hs")]
    return _finding(3, claim, _population(sarl, "SARL on the main matrix, by training "
                                                "scenario", matched_on=True),
                    parts, _numbers(**stat))


def _training_model_finding(rows: Sequence[Row], number: int, claim: str,
                            spec: Sequence[tuple[str, str, str, bool]],
                            robust_model: str | None = None,
                            runs: Sequence[Row] | None = None) -> Finding:
    """A claim about SARL-HS grouped by training model; ``spec`` is (text, metric, model,
    best); ``robust_model``: also check that it has the smallest success drop with density.
    The same parts on all trained policies of the main matrix are printed beside, and, when
    ``runs`` (the rows of every training seed) hold more than one run of a training model,
    the parts' seed spread (:func:`_seed_spread`)."""

    def parts_of(population: Sequence[Row]) -> tuple[list[Part], dict[str, Any]]:
        stats = {m: by(population, "train_human_model", m) for _, m, _, _ in spec}
        parts = [rank_part(text, stats[m], m, model, best) for text, m, model, best in spec]
        numbers = _numbers(**stats)
        if robust_model is not None:
            drop = density_change(population, "train_human_model", "success")
            parts.append(Part(
                f"{_label(robust_model)}-trained policies are the most robust to density "
                "(smallest success drop)",
                None if robust_model not in drop else all(
                    _at_most(drop[robust_model], d) for d in drop.values()),
                f"success drop: {_fmt_values(drop)}"))
            numbers["success_drop"] = drop
        return parts, numbers

    population = sarl_hs(rows)
    if {_key(r, "train_human_model") for r in population} != set(MODELS):
        return _no_data(number, claim, "SARL-HS settings of all three training models")
    parts, numbers = parts_of(population)
    everyone = matched(main_matrix(rows), "train_human_model",
                       ["policy"] + [k for k in CELL if k != "train_human_model"])
    wide_parts, wide_numbers = parts_of(everyone)
    numbers["all_trained_policies"] = wide_numbers
    held = sum(p.holds is True for p in wide_parts)
    beside = (f"all trained policies of the main matrix "
              f"({_population(everyone, 'all', matched_on=True)}): "
              f"{_verdict(wide_parts)}, {held} of {len(wide_parts)} parts hold; "
              + "; ".join(f"{p.text}: {_mark(p.holds)} ({p.detail})" for p in wide_parts))
    finding = _finding(number, claim, _population(population, "SARL-HS on the main matrix, "
                                                              "by training model"),
                       parts, numbers, beside)
    if runs is not None:
        finding.seeds, spread = _seed_spread(sarl_hs(runs), parts_of,
                                             [m for _, m, _, _ in spec],
                                             robust_model is not None)
        if spread:
            numbers["seeds"] = spread
    return finding


def _run_label(row: Row) -> str:
    return f"{_label(_key(row, 'train_human_model'))} s{train_seed(row)}"


def _seed_spread(population: Sequence[Row],
                 parts_of: Callable[[Sequence[Row]], tuple[list[Part], dict[str, Any]]],
                 metrics: Sequence[str], density: bool) -> tuple[str, dict[str, Any]]:
    """How a training-model finding reads over training seeds (SARL-HS, every run):
    each part checked on every choice of one run per training model (does the rank rest
    on one run's luck?) and on all runs pooled, with each run's value. ``("", {})`` while
    every training model has one run. Runs are compared on the test settings all of them
    have."""
    seeds: dict[str, set[int]] = defaultdict(set)
    for row in population:
        seeds[_key(row, "train_human_model")].add(train_seed(row))
    if all(len(s) < 2 for s in seeds.values()):
        return "", {}
    population = matched(population, _run_label, ("scenario", "human_model", "n_humans"))
    runs: dict[tuple[str, int], list[Row]] = defaultdict(list)
    for row in population:
        runs[(_key(row, "train_human_model"), train_seed(row))].append(row)
    models = sorted(seeds)
    choices = list(itertools.product(*(sorted(seeds[m]) for m in models)))
    pooled_parts, _ = parts_of(population)
    held = [0] * len(pooled_parts)
    for choice in choices:
        chosen = [r for model, seed in zip(models, choice, strict=True)
                  for r in runs[(model, seed)]]
        for i, part in enumerate(parts_of(chosen)[0]):
            held[i] += part.holds is True
    values = {m: {k: s.mean for k, s in by(population, _run_label, m).items()}
              for m in metrics}
    if density:
        values["success_drop"] = density_change(population, _run_label, "success")
    texts = []
    for part, count, (metric, per_run) in zip(pooled_parts, held, values.items(),
                                              strict=True):
        sign = "+" if metric == "success_drop" else ""
        shown = ", ".join(f"{k} {v:{sign}.{_digits(metric)}f}" for k, v in per_run.items())
        texts.append(f"{part.text}: holds in {count} of {len(choices)} choices of one run "
                     f"per training model, {_mark(part.holds)} with the runs pooled "
                     f"({NAMES.get(metric, metric.replace('_', ' '))} per run: {shown})")
    runs_text = "; ".join(f"{_label(m)} {', '.join(str(s) for s in sorted(seeds[m]))}"
                          for m in models)
    episodes = pooled(population, "success").n
    text = (f"training seeds per training model: {runs_text} ({len(runs)} runs, "
            f"{episodes} episodes, on the test settings every run has).\n\n"
            + "\n".join(f"- {t}" for t in texts))
    spread = {"seeds": {m: sorted(seeds[m]) for m in models}, "choices": len(choices),
              "held_in": dict(zip((p.text for p in pooled_parts), held, strict=True)),
              "pooled_holds": {p.text: p.holds for p in pooled_parts}, "per_run": values}
    return text, spread


def finding_4(rows: Sequence[Row], runs: Sequence[Row] | None = None) -> Finding:
    return _training_model_finding(
        rows, 4, "HSFM-trained policies have the shortest paths, the lowest time to goal and "
                 "the highest return",
        [("HSFM-trained have the shortest path", "path_length", "hsfm", True),
         ("HSFM-trained have the lowest time to goal", "time_to_goal", "hsfm", True),
         ("HSFM-trained have the highest return", "discounted_return", "hsfm", True)],
        runs=runs)


def finding_5(rows: Sequence[Row], runs: Sequence[Row] | None = None) -> Finding:
    return _training_model_finding(
        rows, 5, "SFM-trained policies have the highest space compliance, the lowest "
                 "acceleration and jerk and the most robustness to density",
        [("SFM-trained have the highest space compliance", "space_compliance", "sfm", True),
         ("SFM-trained have the lowest acceleration", "average_acceleration", "sfm", True),
         ("SFM-trained have the lowest jerk", "average_jerk", "sfm", True)],
        robust_model="sfm", runs=runs)


def finding_6(rows: Sequence[Row], runs: Sequence[Row] | None = None) -> Finding:
    return _training_model_finding(
        rows, 6, "ORCA-trained policies have the worst space compliance, minimum distance, "
                 "acceleration and jerk",
        [("ORCA-trained have the lowest space compliance", "space_compliance", "orca", False),
         ("ORCA-trained keep the smallest minimum distance", "min_distance", "orca", False),
         ("ORCA-trained have the highest acceleration", "average_acceleration", "orca",
          False),
         ("ORCA-trained have the highest jerk", "average_jerk", "orca", False)],
        runs=runs)


def _within(metric: str, value: Stat, reference: Stat, worse_by: float) -> bool | None:
    """``value`` is worse than ``reference`` on ``metric`` by at most ``worse_by`` (absolute
    for [0, 1] metrics, relative otherwise); None without data."""
    if not (value.n and reference.n):
        return None
    higher = metric in HIGHER_IS_BETTER
    bound = worse_by if metric in UNIT_METRICS else worse_by * abs(reference.mean)
    return value.mean >= reference.mean - bound if higher else \
        value.mean <= reference.mean + bound


def finding_7(rows: Sequence[Row]) -> Finding:
    claim = ("SARL trained in CC (HSFM) keeps 100 % success with static obstacles (CCSO); "
             "time to goal and speed slightly worse; social metrics do not deteriorate")
    sarl = _select(_noiseless(rows), policy=_in("sarl"), train_scenario=_in("cc"),
                   train_human_model=_in("hsfm"), human_model=_in("hsfm"))
    ccso = [r for r in sarl if _key(r, "scenario") == "ccso"]
    sizes = {_n(r) for r in ccso}
    cc = [r for r in sarl if _key(r, "scenario") == "cc" and _n(r) in sizes]
    if not ccso or not cc:
        return _no_data(7, claim, "SARL-CC-HSFM settings in both CC and CCSO (HSFM humans)")
    metrics = ("success", "time_to_goal", "average_speed", "space_compliance", "min_distance",
               "average_acceleration", "average_jerk")
    stat = {m: {"cc": pooled(cc, m), "ccso": pooled(ccso, m)} for m in metrics}

    def part(text: str, metric: str, bound: float) -> Part:
        return Part(text, _within(metric, stat[metric]["ccso"], stat[metric]["cc"], bound),
                    _groups_text(metric, stat[metric]))

    parts = [Part("CCSO success is 100 % (≥ 0.98)",
                  stat["success"]["ccso"].mean >= NEAR_ALL,
                  _groups_text("success", stat["success"])),
             part("CCSO time to goal is at most 20 % longer", "time_to_goal", SLIGHT),
             part("CCSO speed is at most 20 % lower", "average_speed", SLIGHT),
             part("CCSO space compliance within 0.05 of CC's", "space_compliance", ROBUST),
             part("CCSO minimum distance at most 20 % smaller", "min_distance", SLIGHT),
             part("CCSO acceleration at most 20 % higher", "average_acceleration", SLIGHT),
             part("CCSO jerk at most 20 % higher", "average_jerk", SLIGHT)]
    return _finding(7, claim, _population(cc + ccso, "SARL-CC-HSFM in CC and CCSO, HSFM "
                                                     "humans"), parts, _numbers(**stat))


def finding_8(rows: Sequence[Row]) -> Finding:
    claim = ("SARL trained in HS keeps a very high success and an unchanged space compliance "
             "under measurement noise up to σ = 30 %")
    sarl = _select([r for r in rows if _visible(r)], policy=_in("sarl"),
                   train_scenario=_in("hs"), train_human_model=_in(*MODELS),
                   scenario=_in("cc", "pt"), human_model=_in("hsfm"))
    noisy = [r for r in sarl if _noise(r) > 0.0]
    if not noisy:
        return _no_data(8, claim, "noisy tests of HS-trained SARL")
    crowd = {_n(r) for r in noisy}
    same = {(_key(r, "train_human_model"), _key(r, "scenario")) for r in noisy}
    tested = [r for r in sarl if _n(r) in crowd
              and (_key(r, "train_human_model"), _key(r, "scenario")) in same]
    reference = [r for r in tested if _noise(r) == 0.0]
    if not reference:
        return _no_data(8, claim, "σ = 0 tests of the noisy settings")
    sigma = lambda r: f"{_noise(r):g}"  # noqa: E731
    success = by(tested, sigma, "success")
    sc = by(tested, sigma, "space_compliance")
    largest = f"{max(_noise(r) for r in noisy):g}"
    noisy_keys = [k for k in success if k != "0"]
    parts = [Part("success ≥ 0.9 at every σ", all(success[k].mean >= VERY_HIGH
                                                  for k in noisy_keys),
                  _groups_text("success", success)),
             Part(f"success at σ = {largest} within 0.05 of σ = 0",
                  success["0"].mean - success[largest].mean <= ROBUST,
                  f"σ 0: {success['0'].text()}, σ {largest}: {success[largest].text()}"),
             Part("space compliance within 0.05 of σ = 0 at every σ",
                  None if not sc["0"].n else all(abs(sc[k].mean - sc["0"].mean) <= ROBUST
                                                 for k in noisy_keys if sc[k].n),
                  _groups_text("space_compliance", sc))]
    return _finding(8, claim, _population(tested, f"SARL-HS, CC and PT, {sorted(crowd)} HSFM "
                                                  "humans, by σ (σ = 0 on the same settings)"),
                    parts, _numbers(success_by_noise=success, space_compliance_by_noise=sc))


def finding_9(rows: Sequence[Row]) -> Finding:
    claim = ("cross-scenario: CC-on-PT navigates better (success, time to goal, SPL), "
             "PT-on-CC is more social (space compliance, minimum distance, acceleration, jerk)")
    sarl = _select(main_matrix(rows), policy=_in("sarl"))
    label = lambda r: f"{_key(r, 'train_scenario')}-on-{_key(r, 'scenario')}"  # noqa: E731
    cross = matched([r for r in sarl if label(r) in ("cc-on-pt", "pt-on-cc")], label,
                    ("train_human_model", "human_model", "n_humans"))
    if {label(r) for r in cross} != {"cc-on-pt", "pt-on-cc"}:
        return _no_data(9, claim, "SARL trained in CC tested in PT and trained in PT tested "
                                  "in CC")
    spec = [("CC-on-PT succeeds more", "success", "cc-on-pt"),
            ("CC-on-PT has the lower time to goal", "time_to_goal", "cc-on-pt"),
            ("CC-on-PT has the higher SPL", "spl", "cc-on-pt"),
            ("PT-on-CC has the higher space compliance", "space_compliance", "pt-on-cc"),
            ("PT-on-CC keeps the larger minimum distance", "min_distance", "pt-on-cc"),
            ("PT-on-CC has the lower acceleration", "average_acceleration", "pt-on-cc"),
            ("PT-on-CC has the lower jerk", "average_jerk", "pt-on-cc")]
    stats = {m: by(cross, label, m) for _, m, _ in spec}
    parts = [rank_part(text, stats[m], m, who) for text, m, who in spec]
    return _finding(9, claim, _population(cross, "SARL, CC-on-PT and PT-on-CC",
                                          matched_on=True), parts,
                    _numbers(**stats))


def finding_10(rows: Sequence[Row]) -> Finding:
    claim = ("unseen scenarios (PeT, RC, CN): HS-trained SARL navigates best, PT-trained is "
             "least suitable, CC/PT-trained succeed less than in CC/PT")
    unseen = matched(_select(_noiseless(rows), policy=_in("sarl"), scenario=_in(*UNSEEN),
                             human_model=_in("hsfm"), train_scenario=_in(*TRAIN_SCENARIOS)),
                     "train_scenario", [k for k in CELL if k != "train_scenario"])
    if {_key(r, "train_scenario") for r in unseen} != set(TRAIN_SCENARIOS):
        return _no_data(10, claim, "unseen-scenario tests of SARL of all three training "
                                   "scenarios with a training model in common")
    spec = [("HS-trained succeed most", "success", "hs", True),
            ("HS-trained are fastest", "average_speed", "hs", True),
            ("HS-trained have the highest SPL", "spl", "hs", True),
            ("HS-trained have the lowest time to goal", "time_to_goal", "hs", True),
            ("PT-trained succeed least", "success", "pt", False)]
    stats = {m: by(unseen, "train_scenario", m) for _, m, _, _ in spec}
    parts = [rank_part(text, stats[m], m, who, best) for text, m, who, best in spec]
    trained_as = {(_key(r, "train_scenario"), _key(r, "train_human_model")) for r in unseen}
    main = by([r for r in _select(main_matrix(rows), policy=_in("sarl"))
               if (_key(r, "train_scenario"), _key(r, "train_human_model")) in trained_as],
              "train_scenario", "success")
    lower = [_at_most(stats["success"][k].mean, main[k].mean)
             for k in ("cc", "pt") if k in main and main[k].n]
    parts.append(Part("CC- and PT-trained succeed less in the unseen scenarios than on the "
                      "main matrix", all(lower) if len(lower) == 2 else None,
                      f"main matrix {_groups_text('success', main)}"))
    return _finding(10, claim, _population(unseen, "SARL in PeT, RC and CN, HSFM humans, by "
                                                   "training scenario", matched_on=True),
                    parts, _numbers(**stats, success_main_matrix=main))


def cross_model_ratios(rows: Sequence[Row], metric: str) -> dict[str, float]:
    """``{"X-on-Y": pooled metric of the policy trained in X tested in Y / tested in X}``
    over ``rows`` (one policy family in one scenario, all crowd sizes pooled)."""
    groups: dict[tuple[str, str], list[Row]] = defaultdict(list)
    for r in rows:
        groups[(_key(r, "train_human_model"), _key(r, "human_model"))].append(r)
    ratios = {}
    for (train, test), group in sorted(groups.items()):
        if train == test or (train, train) not in groups:
            continue
        num, den = pooled(group, metric), pooled(groups[(train, train)], metric)
        if num.n and den.n and den.mean != 0:
            ratios[f"{train}-on-{test}"] = num.mean / den.mean
    return ratios


def finding_11(rows: Sequence[Row]) -> Finding:
    claim = ("cross-model (SARL-HS in CC): SFM/HSFM-trained tested in ORCA have higher space "
             "compliance and lower acceleration; ORCA-trained tested in SFM/HSFM accelerate "
             "more")
    cc = [r for r in sarl_hs(rows) if _key(r, "scenario") == "cc"]
    sc = cross_model_ratios(cc, "space_compliance")
    acc = cross_model_ratios(cc, "average_acceleration")
    into_orca, from_orca = ("sfm-on-orca", "hsfm-on-orca"), ("orca-on-sfm", "orca-on-hsfm")
    if not all(k in acc for k in (*into_orca, *from_orca)):
        return _no_data(11, claim, "SARL-HS tested in CC in every training and test model")

    def ratio_text(values: Mapping[str, float]) -> str:
        return ", ".join(f"{k.replace('-on-', '→')} {v:.3f}" for k, v in values.items())

    parts = [Part("SFM- and HSFM-trained tested in ORCA: space compliance ratio ≥ 1",
                  all(not_worse("ratio", sc.get(k, math.nan), 1.0) for k in into_orca)
                  if all(k in sc for k in into_orca) else None,
                  f"space compliance ratios: {ratio_text(sc)}"),
             Part("SFM- and HSFM-trained tested in ORCA: acceleration ratio ≤ 1",
                  all(not_worse("ratio", 1.0, acc[k]) for k in into_orca),
                  f"acceleration ratios: {ratio_text(acc)}"),
             Part("ORCA-trained tested in SFM and HSFM: acceleration ratio ≥ 1",
                  all(not_worse("ratio", acc[k], 1.0) for k in from_orca),
                  f"acceleration ratios: {ratio_text(acc)}")]
    return _finding(11, claim, _population(cc, "SARL-HS tested in CC, trained-in-X tested-in-Y "
                                               "over tested-in-X"), parts,
                    {"space_compliance_ratio": sc, "acceleration_ratio": acc})


def finding_12(rows: Sequence[Row]) -> Finding:
    claim = "the training human model matters more than the test model (SARL-HS)"
    population = sarl_hs(rows)
    if {_key(r, "train_human_model") for r in population} != set(MODELS) or \
            {_key(r, "human_model") for r in population} != set(MODELS):
        return _no_data(12, claim, "SARL-HS settings of every training and test model")
    parts = []
    numbers: dict[str, Any] = {}
    for metric in ("path_length", "time_to_goal", "space_compliance", "average_acceleration",
                   "average_jerk"):
        train = {k: s.mean for k, s in by(population, "train_human_model", metric).items()
                 if s.n}
        test = {k: s.mean for k, s in by(population, "human_model", metric).items() if s.n}
        if len(train) < 2 or len(test) < 2:
            parts.append(Part(f"{NAMES[metric]}: spread by training model > by test model",
                              None, "too few groups with successful episodes"))
            continue
        spread_train = max(train.values()) - min(train.values())
        spread_test = max(test.values()) - min(test.values())
        tol = tolerance(metric, max(train.values(), key=abs), max(test.values(), key=abs))
        parts.append(Part(f"{NAMES[metric]}: spread by training model > by test model",
                          spread_train - spread_test > tol,
                          f"spread by training model {spread_train:.3f}, by test model "
                          f"{spread_test:.3f}"))
        numbers[metric] = {"by_training_model": train, "by_test_model": test,
                           "spread_training": spread_train, "spread_test": spread_test}
    return _finding(12, claim, _population(population, "SARL-HS on the main matrix"), parts,
                    numbers)


#: The findings that read a seed spread when a training setting has several runs.
SEEDED = (finding_4, finding_5, finding_6)
CHECKS = (finding_1, finding_2, finding_3, finding_4, finding_5, finding_6, finding_7,
          finding_8, finding_9, finding_10, finding_11, finding_12)


def check_findings(rows: Sequence[Row]) -> list[Finding]:
    """The study's findings, in order, against ``rows`` (per-setting or per-episode). Every
    finding reads each training setting's first run (:func:`first_seeds`); the
    training-model findings (:data:`SEEDED`) also read the further seeds, as a spread."""
    rows = list(rows)
    first = first_seeds(rows)
    return [check(first, rows) if check in SEEDED else check(first) for check in CHECKS]
