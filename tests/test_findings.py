"""The paper's findings checked on hand-built test results: every finding says "reproduced"
on one table and "not" on another; pooling, intervals and table input are hand-checked."""

from __future__ import annotations

import itertools
import math

import pytest

from socialzoo.experiments import findings as fd
from socialzoo.experiments.findings import check_findings, findings_markdown, pooled, reading
from socialzoo.metrics import SUCCESS_ONLY_METRICS

TRIALS = 10
BASE = {"success": 1.0, "collision": 0.0, "time_to_goal": 20.0, "path_length": 18.0,
        "average_speed": 0.9, "average_acceleration": 0.5, "average_jerk": 3.0,
        "min_distance": 0.3, "space_compliance": 0.8, "spl": 0.8, "discounted_return": 0.1}


def setting(policy, scenario="cc", human_model="hsfm", n_humans=5, noise=0.0,
            train_scenario="", train_human_model="", trials=TRIALS, **metrics):
    """A per-setting row as study.collect writes it (every episode equal: half-widths 0)."""
    values = {**BASE, **metrics}
    values.setdefault("timeout", 1.0 - values["success"] - values["collision"])
    successes = round(values["success"] * trials)
    row = {"policy": policy, "scenario": scenario, "human_model": human_model,
           "n_humans": n_humans, "noise": noise, "robot_visible": True, "trials": trials,
           "train_scenario": train_scenario, "train_human_model": train_human_model,
           "checkpoint": f"runs/{policy}_{train_scenario}_{train_human_model}/checkpoints/"
                         "best.pt" if train_scenario else ""}
    for metric, value in values.items():
        count = successes if metric in SUCCESS_ONLY_METRICS else trials
        row[metric] = value if count else math.nan
        row[f"{metric}_count"] = count
        row[f"{metric}_ci95"] = 0.0 if count > 1 else math.nan
    return row


def world(value, policies=("cadrl", "lstm_rl", "sarl"), sizes=(5, 25),
          scenarios=("cc", "pt")):
    """The main matrix: every policy x training setting x test setting x crowd size, with
    the metrics ``value(setting)`` returns."""
    rows = []
    for p, ts, tm, sc, hm, n in itertools.product(policies, fd.TRAIN_SCENARIOS, fd.MODELS,
                                                  scenarios, fd.MODELS, sizes):
        s = {"policy": p, "train_scenario": ts, "train_human_model": tm, "scenario": sc,
             "human_model": hm, "n_humans": n}
        rows.append(setting(**s, **value(s)))
    return rows


def verdict(rows, number):
    return check_findings(rows)[number - 1]


def holds(finding):
    return [p.holds for p in finding.parts]


# ----------------------------------------------------------------------------- pooling

def test_success_only_metrics_pool_over_the_successful_episodes():
    rows = [setting("sarl", time_to_goal=10.0, success=1.0, trials=4),
            setting("sarl", time_to_goal=30.0, success=0.25, trials=4)]
    stat = pooled(rows, "time_to_goal")
    assert (stat.mean, stat.n) == (pytest.approx((4 * 10 + 30) / 5), 5)  # not (10 + 30) / 2
    assert pooled(rows, "success").mean == pytest.approx(5 / 8)
    assert pooled([setting("sarl", success=0.0)], "time_to_goal").n == 0


def test_table_rows_pool_exactly_like_their_episodes():
    episodes = [{"trial": k, "success": 1.0, "time_to_goal": v}
                for k, v in enumerate((10.0, 12.0, 17.0))]
    mean, std = 13.0, math.sqrt(((3.0 ** 2) + 1.0 + 16.0) / 2)
    half = 4.302653 * std / math.sqrt(3)  # t_{0.975, 2}
    row = {"time_to_goal": mean, "time_to_goal_count": 3, "time_to_goal_ci95": half}
    a, b = pooled(episodes, "time_to_goal"), pooled([row], "time_to_goal")
    assert (a.mean, a.n) == (b.mean, b.n) == (13.0, 3)
    assert (a.low, a.high) == pytest.approx((13.0 - half, 13.0 + half))
    assert (b.low, b.high) == pytest.approx((a.low, a.high))
    # two settings: within-setting and between-setting variance both count
    other = {"time_to_goal": 20.0, "time_to_goal_count": 3, "time_to_goal_ci95": half}
    shifted = episodes + [{"trial": k, "success": 1.0, "time_to_goal": v + 7.0}
                          for k, v in enumerate((10.0, 12.0, 17.0))]
    assert pooled([row, other], "time_to_goal").high == \
        pytest.approx(pooled(shifted, "time_to_goal").high)


def test_rates_carry_wilson_intervals():
    stat = pooled([setting("bp", success=0.6, trials=5)], "success")
    z, n, p = 1.959964, 5, 0.6
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert (stat.low, stat.high) == pytest.approx((centre - half, centre + half), abs=1e-5)
    assert stat.text() == "0.600 [0.231, 0.882] (3/5)"
    perfect = pooled([setting("bp", success=1.0, trials=5)], "success")
    assert perfect.high == pytest.approx(1.0) and perfect.low < 0.6  # not zero wide


def test_read_table_output_with_empty_cells_feeds_the_checks(tmp_path):
    from socialzoo.experiments.study.tables import _write_table, read_table

    rows = [setting("sarl", scenario=s, train_scenario="cc", train_human_model="hsfm",
                    success=0.0, n_humans=n) for s in ("cc", "ccso") for n in (5, 25)]
    path = tmp_path / "study_table.csv"
    _write_table(path, list(rows[0]), rows)
    table = read_table(path)
    assert table[0]["time_to_goal"] == "" and table[0]["time_to_goal_ci95"] == ""
    f7 = check_findings(table)[6]
    assert f7.verdict == "not"  # success 0 in CCSO; its success-only parts have no data
    assert holds(f7) == [False, None, None, None, None, None, None]
    assert "CCSO time to goal is at most 20 % longer" in reading(f7)


def test_empty_results_have_no_data_for_every_finding():
    found = check_findings([])
    assert [f.number for f in found] == list(range(1, 13))
    assert all(f.verdict == "no data" for f in found)
    text = findings_markdown(found)
    assert text.count("| **no data**") == 12


def test_tolerances_make_ties_and_demand_real_changes():
    assert fd.not_worse("success", 0.89, 0.9)  # within 0.02: a tie does not contradict
    assert not fd.not_worse("success", 0.87, 0.9)
    assert fd.not_worse("time_to_goal", 20.3, 20.0) and not fd.not_worse("time_to_goal",
                                                                           21.0, 20.0)
    assert fd.tolerance("time_to_goal", 20.0, 25.0) == pytest.approx(0.5)


# ----------------------------------------------------------------------------- findings

def f1_good(s):
    if s["policy"] == "sarl":
        return dict(time_to_goal=18.0, average_acceleration=0.3, average_jerk=2.0,
                    min_distance=0.4, discounted_return=0.2)
    low = s["n_humans"] == 5
    return dict(success=0.9 if low else 0.7, spl=0.8 if low else 0.6)


def f1_bad(s):
    if s["policy"] == "sarl":
        low = s["n_humans"] == 5
        return dict(success=0.6 if low else 0.2, collision=0.4 if low else 0.8,
                    time_to_goal=25.0, space_compliance=0.5, spl=0.8 if low else 0.3,
                    average_acceleration=1.0, average_jerk=8.0, min_distance=0.1,
                    discounted_return=0.0)
    return {}


def test_finding_1_sarl_best():
    good = verdict(world(f1_good), 1)
    assert good.verdict == "reproduced" and len(good.parts) == 10
    assert good.numbers["success"]["sarl"]["n"] == 9 * 6 * 2 * TRIALS  # 9 x 6 settings
    bad = verdict(world(f1_bad), 1)
    assert bad.verdict == "not" and holds(bad) == [False] * 10


def test_finding_1_failures_are_timeouts_for_every_policy():
    def cadrl_collides(s):
        return dict(success=0.9, collision=0.1) if s["policy"] == "cadrl" else f1_good(s)

    f = verdict(world(cadrl_collides), 1)
    part = f.parts[2]
    assert part.text.startswith("every policy's failures are timeouts")
    assert part.holds is False and "CADRL failures 0.100" in part.detail
    assert f.numbers["failures_are_timeouts"] == {"cadrl": False, "lstm_rl": True,
                                                  "sarl": True}


def test_matched_keeps_the_cells_every_group_has():
    rows = [{"policy": p, "train_scenario": ts, "n_humans": 5}
            for p, ts in (("sarl", "hs"), ("sarl", "cc"), ("cadrl", "hs"), ("lstm_rl", "hs"),
                          ("lstm_rl", "cc"))]
    kept = fd.matched(rows, "policy", ("train_scenario", "n_humans"))
    assert [(r["policy"], r["train_scenario"]) for r in kept] == [
        ("sarl", "hs"), ("cadrl", "hs"), ("lstm_rl", "hs")]  # CADRL has no CC run
    assert fd.matched(rows[:2] + rows[3:], "policy", ("train_scenario",)) == rows[:2] + rows[3:]
    assert fd.matched([], "policy", ("train_scenario",)) == []


def test_finding_1_reads_only_the_training_settings_every_policy_has():
    """A training run that only one policy has yet (the study in progress) cannot tip F1."""
    complete = [r for r in world(f1_good) if r["train_scenario"] == "hs"]
    extra = [setting("lstm_rl", sc, hm, n, train_scenario="cc", train_human_model="orca",
                     time_to_goal=5.0, average_acceleration=0.01, average_jerk=0.1,
                     min_distance=2.0, discounted_return=0.9)  # LSTM-RL-CC-ORCA, unmatched
             for sc, hm, n in itertools.product(("cc", "pt"), fd.MODELS, (5, 25))]
    alone, with_extra = verdict(complete, 1), verdict(complete + extra, 1)
    assert alone.verdict == with_extra.verdict == "reproduced"
    assert with_extra.numbers == alone.numbers
    assert with_extra.population.endswith(
        "matched, every group on the same settings, trained in HS-HSFM, HS-ORCA, HS-SFM")
    # policies without a cell in common are not compared at all
    assert verdict(extra + [r for r in complete if r["policy"] == "sarl"], 1).verdict \
        == "no data"  # no cell in common


def baselines(value):
    rows = []
    for b, sc, hm, n in itertools.product(fd.BASELINES, ("cc", "pt"), fd.MODELS, (5, 25)):
        rows.append(setting(b, sc, hm, n, **value(hm, n)))
    return rows


def test_finding_2_baselines():
    order = {"sfm": 0.6, "hsfm": 0.7, "orca": 0.8}
    good = baselines(lambda hm, n: dict(success=order[hm] - (0.2 if n == 25 else 0.0),
                                        space_compliance=0.4, min_distance=0.05))
    f = verdict(good + world(lambda s: {}), 2)
    assert f.verdict == "reproduced"
    assert f.numbers["success_drop"] == {k: pytest.approx(0.2) for k in fd.BASELINES}
    bad = baselines(lambda hm, n: dict(success=1.0 - order[hm] + (0.1 if n == 25 else 0.0),
                                       space_compliance=0.9, min_distance=0.5))
    f = verdict(bad + world(lambda s: dict(success=0.2)), 2)
    assert f.verdict == "not" and holds(f) == [False] * 5


def f3_good(s):
    if s["train_scenario"] == "hs":
        return dict(time_to_goal=18.0, average_acceleration=0.3, average_jerk=2.0,
                    space_compliance=0.9, discounted_return=0.2)
    return dict(success=0.9, spl=0.6) if s["train_scenario"] == "pt" else {}


def test_finding_3_training_scenario():
    def bad(s):
        if s["train_scenario"] == "hs":
            return dict(success=0.5, time_to_goal=25.0, average_acceleration=0.9,
                        average_jerk=6.0, space_compliance=0.5, discounted_return=0.0,
                        spl=0.3)
        return dict(success=0.5, spl=0.8) if s["train_scenario"] == "cc" else dict(spl=0.9)

    assert verdict(world(f3_good, policies=("sarl",)), 3).verdict == "reproduced"
    f = verdict(world(bad, policies=("sarl",)), 3)
    assert f.verdict == "not" and holds(f) == [False] * 7


def test_finding_3_needs_a_training_model_every_scenario_has():
    rows = world(f3_good, policies=("sarl",))
    # CC trained with HSFM humans only, PT with SFM only: no model in common, no verdict
    apart = [r for r in rows if (r["train_scenario"], r["train_human_model"]) not in
             {("cc", "orca"), ("cc", "sfm"), ("pt", "orca"), ("pt", "hsfm")}]
    assert verdict(apart, 3).verdict == "no data"
    shared = [r for r in rows if r["train_scenario"] == "hs" or r["train_human_model"] == "hsfm"]
    f = verdict(shared, 3)
    assert f.verdict == "reproduced"
    assert f.population.endswith("trained in CC-HSFM, HS-HSFM, PT-HSFM")
    assert f.numbers["success"]["hs"]["n"] == 6 * 2 * TRIALS  # HS-HSFM alone, not all three


GOOD_BY_MODEL = {
    "hsfm": dict(path_length=16.0, time_to_goal=17.0, discounted_return=0.2,
                 space_compliance=0.8, average_acceleration=0.5, average_jerk=3.0,
                 min_distance=0.3),
    "sfm": dict(path_length=19.0, time_to_goal=21.0, discounted_return=0.1,
                space_compliance=0.9, average_acceleration=0.3, average_jerk=2.0,
                min_distance=0.4),
    "orca": dict(path_length=20.0, time_to_goal=22.0, discounted_return=0.1,
                 space_compliance=0.5, average_acceleration=1.0, average_jerk=6.0,
                 min_distance=0.1)}
DROP = {"hsfm": 0.1, "sfm": 0.0, "orca": 0.3}
BAD_BY_MODEL = {  # every ranking reversed
    "hsfm": dict(path_length=22.0, time_to_goal=24.0, discounted_return=0.05),
    "sfm": dict(space_compliance=0.4, average_acceleration=1.2, average_jerk=7.0),
    "orca": dict(space_compliance=0.95, min_distance=0.6, average_acceleration=0.2,
                 average_jerk=1.0)}
BAD_DROP = {"hsfm": 0.0, "sfm": 0.4, "orca": 0.1}


def by_model(table, drops, who=lambda s: s["policy"] == "sarl" and s["train_scenario"] == "hs"):
    def value(s):
        if not who(s):
            return {}
        tm = s["train_human_model"]
        return {**table.get(tm, {}),
                "success": 1.0 - (drops[tm] if s["n_humans"] == 25 else 0.0)}
    return value


def test_findings_4_to_6_by_training_model():
    good = check_findings(world(by_model(GOOD_BY_MODEL, DROP)))
    assert [f.verdict for f in good[3:6]] == ["reproduced"] * 3
    assert good[4].numbers["success_drop"]["sfm"] == pytest.approx(0.0)
    bad = check_findings(world(by_model(BAD_BY_MODEL, BAD_DROP)))
    assert [f.verdict for f in bad[3:6]] == ["not"] * 3
    assert [holds(f) for f in bad[3:6]] == [[False] * 3, [False] * 4, [False] * 4]


def test_finding_6_checks_acceleration_and_jerk():
    table = {m: dict(v) for m, v in GOOD_BY_MODEL.items()}
    table["orca"].update(average_acceleration=0.2, average_jerk=1.0)  # ORCA-trained smoothest
    f = verdict(world(by_model(table, DROP)), 6)
    assert f.verdict == "partly" and holds(f) == [True, True, False, False]


def test_findings_4_to_6_read_sarl_hs_and_report_all_policies_beside():
    everyone = by_model(BAD_BY_MODEL, BAD_DROP, who=lambda s: s["policy"] != "sarl")
    sarl = by_model(GOOD_BY_MODEL, DROP)
    rows = world(lambda s: sarl(s) or everyone(s))
    f = check_findings(rows)
    assert [x.verdict for x in f[3:6]] == ["reproduced"] * 3  # the paper's population
    assert f[5].beside.startswith("all trained policies of the main matrix")
    assert ": not, 0 of 4 parts hold;" in f[5].beside  # the other policies contradict it
    assert f[5].numbers["all_trained_policies"]["space_compliance"]["orca"]["mean"] > 0.5


def obstacles(ccso, cc=None, distractor=True):
    rows = []
    for n in (5, 25):
        rows.append(setting("sarl", "cc", n_humans=n, train_scenario="cc",
                            train_human_model="hsfm", **(cc or {})))
        rows.append(setting("sarl", "ccso", n_humans=n, train_scenario="cc",
                            train_human_model="hsfm", **ccso))
        if distractor:  # ORCA-trained SARL fails in CCSO: not the paper's policy
            rows.append(setting("sarl", "ccso", n_humans=n, train_scenario="cc",
                                train_human_model="orca", success=0.0))
    return rows


def test_finding_7_filters_the_papers_policy():
    good = verdict(obstacles(dict(time_to_goal=22.0, average_speed=0.85,
                                  space_compliance=0.78)), 7)
    assert good.verdict == "reproduced"
    assert good.numbers["success"]["ccso"]["mean"] == 1.0
    bad = verdict(obstacles(dict(success=0.5, time_to_goal=30.0, average_speed=0.5,
                                 space_compliance=0.5, min_distance=0.1,
                                 average_acceleration=1.0, average_jerk=6.0)), 7)
    assert bad.verdict == "not" and holds(bad) == [False] * 7


def noise_rows(success, space_compliance=None):
    rows = []
    for tm, sc, (sigma, s) in itertools.product(fd.MODELS, ("cc", "pt"), success.items()):
        rows.append(setting("sarl", sc, n_humans=15, noise=sigma, train_scenario="hs",
                            train_human_model=tm, success=s,
                            space_compliance=(space_compliance or {}).get(sigma, 0.8)))
    # σ = 0 outside the noise test: another crowd size and ORCA humans (not the reference)
    rows.append(setting("sarl", "cc", n_humans=5, train_scenario="hs",
                        train_human_model="hsfm", success=0.0))
    rows.append(setting("sarl", "cc", "orca", n_humans=15, train_scenario="hs",
                        train_human_model="hsfm", success=0.0))
    return rows


def test_finding_8_noise_against_the_same_settings_without_noise():
    good = verdict(noise_rows({0.0: 1.0, 0.1: 0.98, 0.3: 0.96}), 8)
    assert good.verdict == "reproduced"
    assert good.numbers["success_by_noise"]["0"]["mean"] == 1.0  # the distractors left out
    assert good.numbers["success_by_noise"]["0"]["n"] == 6 * TRIALS
    bad = verdict(noise_rows({0.0: 1.0, 0.1: 0.8, 0.3: 0.6},
                             {0.0: 0.8, 0.1: 0.7, 0.3: 0.5}), 8)
    assert bad.verdict == "not" and holds(bad) == [False] * 3


CROSS_GOOD = {"cc-on-pt": dict(success=1.0, time_to_goal=18.0, spl=0.8,
                               space_compliance=0.6, min_distance=0.2,
                               average_acceleration=0.8, average_jerk=5.0),
              "pt-on-cc": dict(success=0.8, time_to_goal=22.0, spl=0.5,
                               space_compliance=0.9, min_distance=0.4,
                               average_acceleration=0.4, average_jerk=2.0)}


def test_finding_9_cross_scenario():
    def value(table):
        return lambda s: table.get(f"{s['train_scenario']}-on-{s['scenario']}", {})

    assert verdict(world(value(CROSS_GOOD), policies=("sarl",)), 9).verdict == "reproduced"
    swapped = {"cc-on-pt": CROSS_GOOD["pt-on-cc"], "pt-on-cc": CROSS_GOOD["cc-on-pt"]}
    f = verdict(world(value(swapped), policies=("sarl",)), 9)
    assert f.verdict == "not" and holds(f) == [False] * 7


def unseen(table, main):
    rows = world(lambda s: dict(success=main[s["train_scenario"]]), policies=("sarl",))
    for ts, sc, n in itertools.product(fd.TRAIN_SCENARIOS, fd.UNSEEN, (5, 25)):
        rows.append(setting("sarl", sc, "hsfm", n, train_scenario=ts, train_human_model="sfm",
                            **table[ts]))
    return rows


def test_finding_10_unseen_scenarios():
    good = {"hs": dict(success=1.0, average_speed=0.95, spl=0.8, time_to_goal=18.0),
            "cc": dict(success=0.7), "pt": dict(success=0.5)}
    f = verdict(unseen(good, {"hs": 1.0, "cc": 0.9, "pt": 0.8}), 10)
    assert f.verdict == "reproduced"
    bad = {"hs": dict(success=0.4, average_speed=0.5, spl=0.3, time_to_goal=30.0),
           "cc": dict(success=0.7), "pt": dict(success=1.0)}
    f = verdict(unseen(bad, {"hs": 0.4, "cc": 0.5, "pt": 0.6}), 10)
    assert f.verdict == "not" and holds(f) == [False] * 6


def cross_model(into_orca_sc, into_orca_acc, from_orca_acc):
    def value(s):
        if not (s["policy"] == "sarl" and s["train_scenario"] == "hs"):
            return {}
        tm, hm = s["train_human_model"], s["human_model"]
        if tm != "orca" and hm == "orca":
            return dict(space_compliance=into_orca_sc, average_acceleration=into_orca_acc)
        if tm == "orca" and hm != "orca":
            return dict(average_acceleration=from_orca_acc)
        return {}
    return world(value)


def test_finding_11_cross_model_ratios():
    f = verdict(cross_model(0.9, 0.4, 0.6), 11)  # BASE: space compliance 0.8, acc 0.5
    assert f.verdict == "reproduced"
    assert f.numbers["space_compliance_ratio"]["sfm-on-orca"] == pytest.approx(0.9 / 0.8)
    f = verdict(cross_model(0.7, 0.6, 0.4), 11)
    assert f.verdict == "not" and holds(f) == [False] * 3


def test_finding_12_training_model_matters_more_than_test_model():
    metrics = ("path_length", "time_to_goal", "space_compliance", "average_acceleration",
               "average_jerk")
    spread = {"orca": 0.6, "sfm": 1.0, "hsfm": 1.4}

    def varying(key):
        return lambda s: {m: BASE[m] * spread[s[key]] for m in metrics} \
            if s["policy"] == "sarl" and s["train_scenario"] == "hs" else {}

    assert verdict(world(varying("train_human_model")), 12).verdict == "reproduced"
    f = verdict(world(varying("human_model")), 12)
    assert f.verdict == "not" and holds(f) == [False] * 5


def test_markdown_lists_every_finding_with_its_parts():
    rows = world(f1_good)
    text = findings_markdown(check_findings(rows))
    assert text.splitlines()[0] == "| # | the paper's finding | ours |"
    assert "| 1 | SARL is the best policy" in text and "**reproduced**, 10 of 10" in text
    assert text.count("\n## ") == 12
    assert "- SARL has the highest success: holds. success: CADRL" in text


# ----------------------------------------------------------------------------- seeds

def seeded(rows, seed, who=lambda r: True):
    """``rows`` with the trained policies' checkpoints named as study run ``_s<seed>``."""
    out = []
    for row in rows:
        row = dict(row)
        if row["train_scenario"] and who(row):
            run = f"{row['policy']}_{row['train_scenario']}_{row['train_human_model']}_n5_s{seed}"
            row["checkpoint"] = f"runs/study/train/{run}/checkpoints/best.pt"
        out.append(row)
    return out


def sarl_hs_model(model):
    return lambda r: (r["policy"] == "sarl" and r["train_scenario"] == "hs"
                      and r["train_human_model"] == model)


def test_train_seed_reads_the_study_run_name():
    assert fd.pooling.train_seed({"train_run": "sarl_hs_hsfm_n5_s12"}) == 12
    assert fd.pooling.train_seed(
        {"checkpoint": "runs/study/scale1.0/train/cadrl_cc_orca_n1_s3/checkpoints/best.pt"}) == 3
    assert fd.pooling.train_seed({"checkpoint": "checkpoints/study/sarl_pt_sfm_n5_s0/best.pt"}) == 0
    assert fd.pooling.train_seed({"checkpoint": "runs/sarl_hs_hsfm/checkpoints/best.pt"}) is None
    assert fd.pooling.train_seed({"policy": "orca", "checkpoint": ""}) is None
    assert fd.pooling.train_seed({"train_run": "sarl_hs_hsfm_n5_sx"}) is None


def test_findings_read_each_training_settings_first_seed():
    first = seeded(world(by_model(GOOD_BY_MODEL, DROP)), 0)
    second = seeded(world(by_model(BAD_BY_MODEL, BAD_DROP)), 1)
    alone = check_findings(first)
    both = check_findings(first + second)
    assert [f.verdict for f in both] == [f.verdict for f in alone]
    assert both[0].numbers == alone[0].numbers  # F1 does not pool the second runs
    assert [f.verdict for f in both[3:6]] == ["reproduced"] * 3
    # a setting whose only run is a later seed is still read: its lowest seed is its first
    later = check_findings(seeded(world(by_model(GOOD_BY_MODEL, DROP)), 4))
    assert [f.verdict for f in later[3:6]] == ["reproduced"] * 3
    # must say no: pooling the contradicting runs would have changed F4's numbers
    assert fd.pooling.first_seeds(first + second) == first
    assert len(fd.pooling.first_seeds(second + first)) == len(first)


def test_one_run_per_training_model_has_no_seed_spread():
    f = check_findings(seeded(world(by_model(GOOD_BY_MODEL, DROP)), 0))
    assert [x.seeds for x in f] == [""] * 12 and "seeds" not in f[3].numbers
    assert "Over training seeds" not in findings_markdown(f)


def test_seed_spread_checks_every_choice_of_one_run_per_model():
    first = seeded(world(by_model(GOOD_BY_MODEL, DROP)), 0)
    # a second HSFM-trained SARL-HS run with the longest paths and the lowest return
    bad = dict(GOOD_BY_MODEL, hsfm={**GOOD_BY_MODEL["hsfm"], "path_length": 30.0,
                                    "time_to_goal": 17.0, "discounted_return": 0.0})
    second = [r for r in seeded(world(by_model(bad, DROP)), 1) if sarl_hs_model("hsfm")(r)]
    f4 = check_findings(first + second)[3]
    assert f4.verdict == "reproduced"  # the first runs, as the paper reads one run each
    spread = f4.numbers["seeds"]
    assert spread["seeds"] == {"hsfm": [0, 1], "orca": [0], "sfm": [0]} and spread["choices"] == 2
    assert spread["held_in"] == {"HSFM-trained have the shortest path": 1,
                                 "HSFM-trained have the lowest time to goal": 2,
                                 "HSFM-trained have the highest return": 1}
    # pooled: HSFM path (16 + 30) / 2 = 23 > ORCA's 20; return (0.2 + 0) / 2 = 0.1 ties 0.1
    assert spread["pooled_holds"] == {"HSFM-trained have the shortest path": False,
                                      "HSFM-trained have the lowest time to goal": True,
                                      "HSFM-trained have the highest return": True}
    assert spread["per_run"]["path_length"] == pytest.approx(
        {"HSFM s0": 16.0, "HSFM s1": 30.0, "ORCA s0": 20.0, "SFM s0": 19.0})
    assert f4.seeds.startswith("training seeds per training model: HSFM 0, 1; ORCA 0; SFM 0 "
                               "(4 runs, ")
    assert ("\n- HSFM-trained have the shortest path: holds in 1 of 2 choices of one run per "
            "training model, does not hold with the runs pooled (path length (m) per run: "
            "HSFM s0 16.00, HSFM s1 30.00, ORCA s0 20.00, SFM s0 19.00)") in f4.seeds
    text = findings_markdown(check_findings(first + second))
    assert "\nOver training seeds: training seeds per training model" in text


def test_seed_spread_reads_the_density_part_per_run():
    first = seeded(world(by_model(GOOD_BY_MODEL, DROP)), 0)
    second = [r for r in seeded(world(by_model(GOOD_BY_MODEL, BAD_DROP)), 1)
              if sarl_hs_model("sfm")(r)]  # SFM s1 drops 0.4: not the most robust
    spread = check_findings(first + second)[4].numbers["seeds"]
    part = "SFM-trained policies are the most robust to density (smallest success drop)"
    assert spread["held_in"][part] == 1 and spread["pooled_holds"][part] is False
    assert spread["per_run"]["success_drop"] == pytest.approx(
        {"HSFM s0": 0.1, "ORCA s0": 0.3, "SFM s0": 0.0, "SFM s1": 0.4})


def test_seed_spread_compares_runs_on_the_settings_all_of_them_have():
    first = seeded(world(by_model(GOOD_BY_MODEL, DROP)), 0)
    second = [r for r in seeded(world(by_model(GOOD_BY_MODEL, DROP)), 1)
              if sarl_hs_model("orca")(r) and r["scenario"] == "cc"]  # a block half run
    spread = check_findings(first + second)[3].numbers["seeds"]
    assert spread["choices"] == 2
    f = check_findings(first + second)[3]
    assert f"({4} runs, {4 * 3 * 2 * TRIALS} episodes," in f.seeds  # CC only: 3 models x 2 sizes
