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
