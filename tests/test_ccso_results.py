"""docs/obstacles/results.json (issue 17's acceptance figures) is what its committed
per-episode archives give (benchmarks/ccso_check.py)."""

from __future__ import annotations

import gzip
import json
import shutil
from pathlib import Path

from conftest import ROOT, load_benchmark

OBSTACLES = ROOT / "docs" / "obstacles"
check = load_benchmark("ccso_check")


def test_results_are_regenerated_from_the_archives():
    stored = json.loads((OBSTACLES / "results.json").read_text())
    assert check.summarise(OBSTACLES / "episodes") == stored
    assert len(stored["settings"]) == len(check.settings()) == 15
    assert all(row["trials"] == 100 for row in stored["settings"].values())


def test_a_changed_archive_changes_the_results(tmp_path: Path):
    episodes = tmp_path / "episodes"
    shutil.copytree(OBSTACLES / "episodes", episodes)
    name = "sarl_ccso_hsfm_n15"
    path = episodes / f"{name}.csv.gz"
    with gzip.open(path, "rt", newline="") as handle:
        lines = handle.read().splitlines(keepends=True)
    header = lines[0].rstrip("\n").split(",")
    row = lines[1].rstrip("\n").split(",")
    was_success = float(row[header.index("success")]) == 1.0
    was_hit = float(row[header.index("collision_obstacle")]) == 1.0
    for key, value in (("success", "0.0"), ("collision", "1.0"), ("collision_obstacle", "1.0")):
        row[header.index(key)] = value
    lines[1] = ",".join(row) + "\n"
    with gzip.open(path, "wt", newline="") as handle:
        handle.write("".join(lines))
    stored = json.loads((OBSTACLES / "results.json").read_text())
    changed = check.summarise(episodes)
    assert changed != stored
    before, after = stored["settings"][name], changed["settings"][name]
    assert after["success"] == before["success"] - was_success
    assert after["collision_obstacle"] == before["collision_obstacle"] + (not was_hit)
