"""docs/performance.md is generated from the committed benchmark results, and says so."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from conftest import load_benchmark

ROOT = Path(__file__).resolve().parents[1]


def _report():
    return load_benchmark("performance_report")


def test_the_page_matches_the_committed_results():
    report = _report()
    assert report.main(["--check"]) == 0


def test_a_changed_figure_changes_the_page_and_the_check_says_no(tmp_path, monkeypatch):
    report = _report()
    data = report.load()
    page = report.render(data, report.card_wall_times())
    changed = copy.deepcopy(data)
    sarl = next(r for r in changed["eval_speed"]["rows"]
                if r["policy"] == "sarl" and r["n_humans"] == report.TARGET_N)
    sarl["forward_to_gemm"] = 0.99
    other = report.render(changed, report.card_wall_times())
    assert other != page
    assert "forward / GEMM 0.99 (meets ≥ 0.70)" in other
    stale = tmp_path / "performance.md"
    stale.write_text(other)
    monkeypatch.setattr(report, "PAGE", stale)
    assert report.main(["--check"]) == 1


def test_verdicts_and_a_missing_result(tmp_path):
    report = _report()
    assert report._verdict(0.65, 0.70, True) == "0.65 (misses ≥ 0.70)"
    assert report._verdict(0.17, 0.20, False) == "0.17 (meets ≤ 0.20)"
    for name in report.FILES[1:]:
        (tmp_path / f"{name}.json").write_text(json.dumps({}))
    with pytest.raises(FileNotFoundError, match="eval_speed.json is missing"):
        report.load(tmp_path)


def test_card_wall_times_read_the_generated_line(tmp_path):
    report = _report()
    card = tmp_path / "sarl_cc_orca_n5_s0" / "MODEL_CARD.md"
    card.parent.mkdir()
    card.write_text("* **Wall time**: 93.7 min of training (imitation and RL)\n")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "MODEL_CARD.md").write_text("* **Wall time**: 1.0 min\n")
    assert report.card_wall_times(tmp_path) == [("sarl_cc_orca_n5_s0", "sarl", 93.7)]


def test_lockstep_rows_get_their_own_line_and_target(tmp_path):
    report = _report()
    data = copy.deepcopy(report.load())
    sarl = next(r for r in data["eval_speed"]["rows"]
                if r["policy"] == "sarl" and r["n_humans"] == report.TARGET_N
                and r.get("batch_size", 1) == 1)
    data["eval_speed"]["lockstep_trials"] = 16
    data["eval_speed"]["rows"].append({**sarl, "batch_size": 8, "reference_flops": None,
                                       "forward_to_gemm": 0.72, "overhead_fraction": 0.1})
    page = report.render(data, report.card_wall_times())
    assert "* sarl, 8 trials in lockstep: forward / GEMM 0.72 (meets ≥ 0.70), overhead " \
           "0.10 (meets ≤ 0.20)" in page
    assert "* sarl, one trial at a time: forward / GEMM" in page
    assert "Rows with B = 8 run 16 trials that many at a time in lockstep" in page
    assert f"| sarl | {report.TARGET_N} | 8 |" in page


def test_the_lockstep_forward_section_reads_its_own_run():
    report = _report()
    assert report.lockstep_forward_section({}) == []

    def row(batch, floor_ms):
        return {"policy": "sarl", "n_humans": report.TARGET_N, "batch_size": batch,
                "gemm_gflops": 100.0, "forward_flops": 1e8, "reference_flops": 1.2e8,
                "forward_ms": 1.0, "forward_gflops": 100.0, "forward_to_gemm": 0.5,
                "floor_ms": floor_ms, "floor_gflops": 1e8 / floor_ms / 1e6,
                "floor_fraction": floor_ms, "episode_ms": 100.0, "overhead_fraction": 0.2}

    ev = {"episodes": 5, "batch_size": 8, "lockstep_trials": 16, "loadavg_before": [1.0],
          "cpu_count": 2, "machine": "x86_64", "torch": "2.13.0", "steal_fraction": 0.0,
          "rows": [row(1, 0.9), row(8, 1.35)]}
    text = "\n".join(report.lockstep_forward_section(ev))
    assert text.startswith("## Test episodes in lockstep")
    assert "take 0.900 ms one trial at a time and 1.350 ms with 8 trials in one pass " \
           "(1.50x): on this host the batched products run slower" in text
    ev["rows"][1] = row(8, 0.6)
    assert "the batched products run faster per candidate" in \
        "\n".join(report.lockstep_forward_section(ev))


def test_the_bfloat16_section_needs_both_results_and_says_whether_decisions_hold():
    report = _report()
    speed = {"rows": [{"network": "sarl", "n_humans": 15, "variant": "bfloat16", "ms": 1.0,
                       "speedup": 0.98, "max_abs_diff": 3e-4}]}
    agreement = {"checkpoint": "checkpoints/x/best.pt", "decisions": 1000, "same_action": 650,
                 "rows": [{"scenario": "cc", "human_model": "orca", "n_humans": 15,
                           "trials": 5, "decisions": 1000, "same_action": 650,
                           "max_value_diff": 6.7e-3,
                           "disagreement_top2_gaps": [1e-4, 4e-3]}]}
    assert report.bfloat16_section({}, speed) == []
    assert report.bfloat16_section(agreement, {"rows": []}) == []
    text = "\n".join(report.bfloat16_section(agreement, speed))
    assert "0.98x at 15 humans" in text
    assert "| CC, ORCA | 15 | 1000 | 650 | 6.7e-03 | 4.0e-03 |" in text
    assert "650 of 1,000 decisions take the same action (65.0%; misses ≥ 99.9%)" in text
    assert "the forward stays float32" in text
    agreement = {**agreement, "same_action": 1000}
    text = "\n".join(report.bfloat16_section(agreement, speed))
    assert "(100.0%; meets ≥ 99.9%)" in text and "stays float32" not in text


def test_the_precision_learning_section_states_each_verdict():
    report = _report()
    assert report.precision_learning_section({}, {}) == []

    def stat(mean, half):
        return {"mean": mean, "low": mean - half, "high": mean + half, "count": 500}

    def policy(name, precision, success, ret):
        return {"checkpoint": name, "precision": precision, "episode": 9000,
                "setting": {"policy": "sarl", "scenario": "hs", "human_model": "hsfm"},
                "success": stat(success, 0.01), "return": stat(ret, 0.004),
                "time_to_goal": stat(19.0, 0.2), "validation": [{"success": 0.97}]}

    def verdict(ref, success_ok, return_ok):
        return {"reference": ref, "within": {"success": success_ok, "return": return_ok},
                "equal_learning": success_ok and return_ok,
                "paired_return_difference": {"mean": -0.002, "low": -0.005, "high": 0.001}}

    pl = {"episodes": 500, "policies": [policy("f32", "float32", 0.99, 0.150),
                                        policy("bf16", "bfloat16", 0.98, 0.147)],
          "verdicts": [verdict("f32", True, True)]}
    ts = {"results": {"sarl": {"ms_per_update": 3.0, "ms_per_update_bfloat16": 2.4}}}
    text = "\n".join(report.precision_learning_section(pl, ts))
    assert text.startswith("## Training in bfloat16") and "SARL-HS-HSFM" in text
    assert "| bf16 | bfloat16 | 9000 | 0.980 [0.970, 0.990] | 0.1470 [0.1430, 0.1510] |" in text
    assert "* against `f32`: success and return within its intervals (equal learning); " \
           "paired return difference -0.0020 [-0.0050, +0.0010]" in text
    assert "2.40 ms in bfloat16 against the shipped float32 learner's 3.00 ms (1.25x" in text
    assert "does not pass" not in text
    pl["verdicts"] = [verdict("f32", True, False)]
    text = "\n".join(report.precision_learning_section(pl, ts))
    assert "* against `f32`: return outside its interval, success within" in text
    assert "equal learning" not in text
    assert "does not pass the equal-learning check here" in text
