"""Modules that moved keep their old import path for one release, with a warning."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

MOVED = [
    ("socialzoo.policies.sarl", "socialzoo.networks.sarl", "SARLValueNet"),
    ("socialzoo.policies.cadrl", "socialzoo.networks.cadrl", "CADRLValueNet"),
    ("socialzoo.policies.lstm_rl", "socialzoo.networks.lstm_rl", "LSTMRLActorCritic"),
    ("socialzoo.policies.joint_state", "socialzoo.networks.joint_state", "joint_state"),
    ("socialzoo.rl.checkpoint", "socialzoo.networks.checkpoint", "load_checkpoint"),
    ("socialzoo.io", "socialzoo.utils.io", "atomic_write_text"),
    ("socialzoo.devices", "socialzoo.utils.devices", "resolve_device"),
    ("socialzoo.machine", "socialzoo.utils.machine", "StealMeter"),
    ("socialzoo.crowd_metrics", "socialzoo.metrics.crowd", "crowd_metrics"),
    ("socialzoo.run_identity", "socialzoo.utils.run_dirs", "RunIdentity"),
    ("socialzoo.evaluation", "socialzoo.experiments.evaluation", "evaluate"),
    ("socialzoo.lockstep", "socialzoo.experiments.lockstep", "run_lockstep"),
    ("socialzoo.findings", "socialzoo.experiments.findings", "check_findings"),
    ("socialzoo.model_card", "socialzoo.experiments.model_card", "ship"),
    ("socialzoo.plots", "socialzoo.experiments.plots", "main"),
    ("socialzoo.study", "socialzoo.experiments.study", "SpawnableJobs"),
    ("socialzoo.study_time", "socialzoo.experiments.study_time", "predict"),
    ("socialzoo.resolvers", "socialzoo.experiments.resolvers", "register_resolvers"),
]


@pytest.mark.parametrize(("old", "new", "name"), MOVED)
def test_the_old_path_gives_the_same_object_and_names_the_new_one(old, new, name):
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        moved = getattr(importlib.import_module(old), name)
    assert moved is getattr(importlib.import_module(new), name)


def test_an_unknown_name_at_the_old_path_is_still_an_attribute_error():
    stub = importlib.import_module("socialzoo.rl.checkpoint")
    with pytest.raises(AttributeError, match="no_such_name"):
        stub.no_such_name  # noqa: B018
    with pytest.raises(ImportError):
        exec("from socialzoo.io import no_such_name", {})


@pytest.mark.parametrize("module", ["socialzoo.study", "socialzoo.plots",
                                    "socialzoo.run_identity"])
def test_the_old_command_lines_still_run(module):
    done = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert "usage" in done.stdout.lower()


def test_the_planner_keeps_its_training_module_names():
    from socialzoo.policies.lookahead import LookaheadPlanner
    from socialzoo.rl import lookahead

    assert lookahead.LookaheadPlanner is LookaheadPlanner
