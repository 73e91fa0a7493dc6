"""benchmarks/full_runs.py: where a finished run's wall time went (its batches and the rest)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import load_benchmark

ROOT = Path(__file__).resolve().parents[1]


def _module():
    return load_benchmark("full_runs")


def _run(tmp_path, name="sarl_hs_hsfm_n5_s1", episodes=10, done=10, session=None, **phases):
    run = tmp_path / name
    run.mkdir()
    timings = {"il_collect": 6.0, "il_train": 54.0, "rl_wait": 3.0, "rl_update": 1200.0,
               "rl_other": 57.0, **phases}
    timings["total_this_session"] = sum(timings.values()) + 30.0 if session is None else session
    (run / "summary.json").write_text(json.dumps(
        {"policy": "sarl", "episodes": done, "timings_s": timings}))
    (run / "config.yaml").write_text(yaml.safe_dump(
        {"train": {"episodes": episodes, "batches_per_episode": 100}}))
    return run


def test_a_one_session_run_is_timed_end_to_end(tmp_path):
    entry = _module().run_entry(_run(tmp_path))
    # phases 1320 s, the session 1350 s (its final evaluation); 10 x 100 batches in 1200 s
    assert entry["one_segment"] is True and entry["total_min"] == pytest.approx(22.5)
    assert entry["batches"] == 1000 and entry["ms_per_batch"] == pytest.approx(1200.0)
    assert entry["run_over_batches"] == pytest.approx(1350 / 1200, abs=1e-4)
    assert entry["rl_over_batches"] == pytest.approx(1260 / 1200, abs=1e-4)


def test_a_resumed_run_sums_its_phases(tmp_path):
    entry = _module().run_entry(_run(tmp_path, session=400.0))  # the last segment alone
    assert entry["one_segment"] is False
    assert entry["run_over_batches"] == pytest.approx(1320 / 1200, abs=1e-4)


def test_runs_it_cannot_read_are_refused_by_name(tmp_path):
    module = _module()
    with pytest.raises(ValueError, match="nothing_n5_s0: no summary.json"):
        module.run_entry(tmp_path / "nothing_n5_s0")
    with pytest.raises(ValueError, match="7 of 10 RL episodes done"):
        module.run_entry(_run(tmp_path, "partial", done=7))
    ac = _run(tmp_path, "lstm_rl_hs_hsfm_n5_s0")
    summary = json.loads((ac / "summary.json").read_text())
    del summary["timings_s"]["rl_update"]
    (ac / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match=r"lacks \['rl_update'\]"):
        module.run_entry(ac)


def test_the_json_keeps_other_runs_and_their_notes(tmp_path, capsys):
    module = _module()
    out = tmp_path / "full_runs.json"
    first, second = _run(tmp_path, "a_n5_s0"), _run(tmp_path, "b_n5_s0")
    assert module.main([str(first), "--note", "a_n5_s0=alone", "--json", str(out)]) == 0
    assert module.main([str(second), "--json", str(out)]) == 0
    assert module.main([str(first), "--json", str(out)]) == 0  # rerun: its note stays
    runs = json.loads(out.read_text())["runs"]
    assert sorted(runs) == ["a_n5_s0", "b_n5_s0"] and runs["a_n5_s0"]["beside"] == "alone"
    assert "beside" not in runs["b_n5_s0"]
    assert "a_n5_s0: 22.5 min, batches 20.0 min (1200.00 ms each)" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        module.main([str(first), "--note", "a_n5_s0", "--json", str(out)])
    with pytest.raises(SystemExit):
        module.main([str(first), "--note", "c_n5_s0=x", "--json", str(out)])
    assert module.main([str(tmp_path / "missing"), "--json", str(out)]) == 2
