"""The files a run writes: strict JSON of plain values, CSV tables that keep exactly the
rows a resumed run's checkpoint covers, atomic replacement."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from socialzoo.rl.run_log import CsvTable
from socialzoo.utils.io import atomic_write_text, json_ready, plain, write_json


def test_plain_turns_numpy_scalars_tuples_and_keys_into_python():
    value = plain({1: (np.float32(0.5), np.int64(3)), "x": [np.bool_(True)]})
    assert value == {"1": [0.5, 3], "x": [True]}
    assert type(value["1"][0]) is float and type(value["1"][1]) is int
    assert math.isnan(plain(float("nan")))  # floats are left as they are


def test_json_ready_writes_nan_and_infinities_as_null():
    assert json_ready({"a": np.float64(np.nan), "b": (-math.inf, 1.0), "c": np.inf}) == \
        {"a": None, "b": [None, 1.0], "c": None}


def test_write_json_is_strict_json(tmp_path):
    path = tmp_path / "summary.json"
    write_json(path, {"return": np.float32(0.25), "best": [-math.inf, math.nan]})
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"return": 0.25, "best": [None, None]}
    with pytest.raises(ValueError):  # what json_ready spares it: plain json refuses NaN
        json.dumps({"x": math.nan}, allow_nan=False)


def test_csv_table_keeps_the_rows_before_the_resume_point(tmp_path):
    path = tmp_path / "episodes.csv"
    table = CsvTable(path, ("episode", "return"), [])
    for k in range(5):
        table.append({"episode": k, "return": 0.1 * k, "not_a_column": "x"})
    table.flush()
    assert path.read_text().splitlines()[0] == "episode,return"
    resumed = CsvTable.read(path, ("episode", "return"), before=3)
    assert [int(r["episode"]) for r in resumed.rows] == [0, 1, 2]
    resumed.append({"episode": 3, "return": math.nan})
    resumed.flush()
    lines = path.read_text().splitlines()
    assert lines[1:] == ["0,0.0", "1,0.1", "2,0.2", "3,"]  # NaN as an empty cell
    assert CsvTable.read(tmp_path / "missing.csv", ("episode",), before=9).rows == []


def test_atomic_write_leaves_the_old_file_when_writing_fails(tmp_path):
    path = tmp_path / "config.yaml"
    atomic_write_text(path, "old")
    with pytest.raises(AttributeError):
        atomic_write_text(path, None)  # type: ignore[arg-type]
    assert path.read_text() == "old" and list(tmp_path.iterdir()) == [path]


# -- timing.json: the wall time of a resumable run ------------------------------------------


def test_run_timing_keeps_earlier_segments_unless_fresh(tmp_path):
    from socialzoo.utils.timing import RunTiming, read_timing

    assert read_timing(tmp_path) == {}  # no record
    first = RunTiming(tmp_path, fresh=True)
    first.advance(2, cpu_s=1.5)
    first.advance(3, cpu_s=0.25)
    once = read_timing(tmp_path)
    assert (once["units"], once["segments"]) == (5, 1) and once["wall_s"] >= 0
    assert once["cpu_s"] == 1.75
    second = RunTiming(tmp_path, fresh=False)  # a resumed process adds its segment
    second.advance(4)
    twice = read_timing(tmp_path)
    assert (twice["units"], twice["segments"]) == (9, 2)
    assert twice["started_utc"] == once["started_utc"] <= twice["finished_utc"]
    RunTiming(tmp_path, fresh=True).advance(1)  # a run started over forgets the old record
    assert (read_timing(tmp_path)["units"], read_timing(tmp_path)["segments"]) == (1, 1)
    with pytest.raises(ValueError, match="got -1"):
        second.advance(-1)
    with pytest.raises(ValueError, match="CPU seconds must be >= 0, got -0.5"):
        second.advance(1, cpu_s=-0.5)
    # a segment written before CPU records: the run's CPU total is unknown, not short
    record = json.loads((tmp_path / "timing.json").read_text())
    del record["segments"][0]["cpu_s"]
    (tmp_path / "timing.json").write_text(json.dumps(record))
    assert read_timing(tmp_path)["cpu_s"] is None
    (tmp_path / "timing.json").write_text("{not json")
    assert read_timing(tmp_path) == {}


def test_evaluate_times_each_process_that_ran_trials(tmp_path):
    from socialzoo.experiments.evaluation import EvalSetting, evaluate
    from socialzoo.utils.run_dirs import code_version
    from socialzoo.utils.timing import read_timing

    env = {"scenario": "cc", "human_model": "sfm", "n_humans": 2, "time_limit": 6.0}

    def run(trials, commit, **kw):
        evaluate(EvalSetting("bp", env, trials=trials), tmp_path, progress=False,
                 config={"study_commit": commit}, **kw)
        return read_timing(tmp_path), (tmp_path / "config.yaml").read_text()

    timing, config = run(2, "aaaaaaa", chunk=1)
    assert timing["units"] == 2 and timing["code_versions"] == [code_version()]
    assert 0.0 < timing["cpu_s"]  # the trials' own CPU seconds
    # a finished setting checked again from another commit: no segment, its config kept
    timing, config = run(2, "bbbbbbb")
    assert timing["segments"] == 1 and "aaaaaaa" in config
    timing, config = run(3, "ccccccc")  # one more trial: a segment, and its config
    assert (timing["units"], timing["segments"]) == (3, 2) and "ccccccc" in config


def test_the_commit_that_ran_a_run_is_stated_or_recorded(tmp_path):
    from socialzoo.utils.run_dirs import code_commit, recorded_commit

    assert code_commit("socialzoo 0.1.0 (git 46195ac)") == "46195ac"
    assert code_commit("socialzoo 0.1.0 (git 46195ac+dirty)") == "46195ac+dirty"
    assert code_commit("socialzoo 0.1.0") == ""  # installed without git
    assert recorded_commit(tmp_path, {}) == ""  # no identity.json, no study_commit
    (tmp_path / "identity.json").write_text(
        json.dumps({"code_version": "socialzoo 0.1.0 (git 46195ac)"}))
    assert recorded_commit(tmp_path, {}) == "46195ac"
    assert recorded_commit(tmp_path, {"study_commit": "0123abc"}) == "0123abc"  # stated wins
    (tmp_path / "identity.json").write_text("{damaged")
    assert recorded_commit(tmp_path, {}) == ""
