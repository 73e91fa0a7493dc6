"""The study's headline findings checked on hand-built test tables."""

from __future__ import annotations

import math

import pytest

from socialzoo.findings import VERDICTS, check_findings, findings_markdown


def _row(policy, scenario="cc", human_model="hsfm", n_humans=5, noise=0.0, train_scenario="",
         train_human_model="", **metrics):
    base = {"success": 1.0, "collision": 0.0, "timeout": 0.0, "time_to_goal": 20.0,
            "path_length": 18.0, "spl": 0.8, "space_compliance": 0.8, "min_distance": 0.3}
    return {"policy": policy, "scenario": scenario, "human_model": human_model,
            "n_humans": n_humans, "noise": noise, "train_scenario": train_scenario,
            "train_human_model": train_human_model, **base, **metrics}


def _by_number(rows):
    return {f.number: f for f in check_findings(rows)}


def test_empty_table_has_no_data_for_every_finding():
    findings = check_findings([])
    assert [f.number for f in findings] == list(range(1, 9))
    assert all(f.verdict == "no data" for f in findings)


def test_finding_1_sarl_best_and_failures_by_timeout():
    rows = [_row("sarl", success=0.9, collision=0.0, timeout=0.1),
            _row("cadrl", success=0.8, collision=0.1, timeout=0.1)]
    f = _by_number(rows)[1]
    assert f.verdict == "reproduced"
    assert f.numbers["success"] == {"cadrl": 0.8, "sarl": 0.9}
    assert f.numbers["sarl_failure"] == pytest.approx(0.1)
    rows[0]["collision"] = 0.05  # half of SARL's failures are collisions
    assert _by_number(rows)[1].verdict == "partly"
    rows[1]["success"] = 0.95  # and CADRL is better
    assert _by_number(rows)[1].verdict == "not"


def test_finding_2_baselines_fall_with_density_and_model_order():
    rows = []
    for policy in ("bp", "ssp"):
        for model, success in (("sfm", 0.5), ("hsfm", 0.7), ("orca", 0.9)):
            rows.append(_row(policy, human_model=model, n_humans=5, success=success))
            rows.append(_row(policy, human_model=model, n_humans=25, success=success - 0.2))
    f = _by_number(rows)[2]
    assert f.verdict == "reproduced"
    assert f.numbers["density_drop"] == {"bp": pytest.approx(0.2), "ssp": pytest.approx(0.2)}
    assert f.numbers["success_by_test_model"]["sfm"] == pytest.approx(0.4)
    for r in rows:  # ORCA becomes the hardest model: only the density part holds
        if r["human_model"] == "orca":
            r["success"] -= 0.8
    assert _by_number(rows)[2].verdict == "partly"


def test_finding_3_training_scenario_ranking():
    rows = [_row("sarl", scenario=s, train_scenario=t, success=v)
            for t, v in (("hs", 1.0), ("cc", 0.9), ("pt", 0.7)) for s in ("cc", "pet")]
    f = _by_number(rows)[3]
    assert f.verdict == "reproduced"
    assert f.numbers["success_by_train_scenario"] == {"cc": 0.9, "hs": 1.0, "pt": 0.7}
    rows = [_row("sarl", train_scenario=t, success=v)
            for t, v in (("hs", 0.8), ("cc", 0.9), ("pt", 0.7))]
    assert _by_number(rows)[3].verdict == "partly"  # PT worst, but HS not best


def test_findings_4_to_6_by_training_model():
    values = {"orca": dict(time_to_goal=22.0, path_length=19.0, space_compliance=0.6,
                           min_distance=0.2),
              "sfm": dict(time_to_goal=24.0, path_length=20.0, space_compliance=0.9,
                          min_distance=0.4),
              "hsfm": dict(time_to_goal=20.0, path_length=18.0, space_compliance=0.8,
                           min_distance=0.3)}
    drops = {"orca": 0.3, "sfm": 0.05, "hsfm": 0.2}
    rows = []
    for model, metrics in values.items():
        rows.append(_row("sarl", train_human_model=model, n_humans=5, success=1.0, **metrics))
        rows.append(_row("sarl", train_human_model=model, n_humans=25,
                         success=1.0 - drops[model], **metrics))
    f = _by_number(rows)
    assert f[4].verdict == "reproduced"
    assert f[4].numbers["time_to_goal"] == {"hsfm": 20.0, "orca": 22.0, "sfm": 24.0}
    assert f[5].verdict == "reproduced"
    assert f[5].numbers["density_drop"]["sfm"] == pytest.approx(0.05)
    assert f[6].verdict == "reproduced"
    for r in rows:
        if r["train_human_model"] == "orca":
            r["min_distance"] = 0.5  # ORCA-trained now keep the largest distance
    assert _by_number(rows)[6].verdict == "partly"


@pytest.mark.parametrize(("ccso", "verdict"), [(1.0, "reproduced"), (0.85, "partly"),
                                               (0.5, "not")])
def test_finding_7_obstacles(ccso, verdict):
    rows = [_row("sarl", scenario="cc", train_scenario="cc", success=1.0),
            _row("sarl", scenario="ccso", train_scenario="cc", success=ccso)]
    f = _by_number(rows)[7]
    assert f.verdict == verdict
    assert f.numbers == {"success_ccso": ccso, "success_cc": 1.0}


def test_finding_8_noise_reads_the_largest_sigma():
    rows = [_row("sarl", train_scenario="hs", n_humans=15, noise=s, success=v)
            for s, v in ((0.0, 1.0), (0.1, 0.95), (0.3, 0.75))]
    rows.append(_row("sarl", train_scenario="hs", n_humans=5, noise=0.0, success=0.0))
    f = _by_number(rows)[8]
    assert f.verdict == "partly"  # 0.75 at σ = 0.3; the 5-human row is not a noise test
    assert f.numbers["success_by_noise"] == {"0": 1.0, "0.1": 0.95, "0.3": 0.75}


def test_nan_metrics_are_skipped_and_markdown_lists_every_finding():
    rows = [_row("sarl", success=1.0, time_to_goal=math.nan),
            _row("cadrl", success=0.5)]
    findings = check_findings(rows)
    assert all(f.verdict in VERDICTS for f in findings)
    text = findings_markdown(findings)
    assert text.count("\n") == 2 + 8
    assert "**reproduced**" in text and "**no data**" in text
