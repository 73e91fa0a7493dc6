"""The learned-crowd keys of evaluate.py and train.py: ``human_policy=learned
human_checkpoint=PATH`` as plain top-level keys, the same run as the ``+env.`` spelling,
apart from a scripted crowd in the run identity and the directory hash, and a clear error
when both spellings disagree."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import socialzoo  # noqa: F401  (registers the sz.* resolvers)
from socialzoo.experiments.evaluation import setting_from_config
from socialzoo.utils.run_dirs import config_diff, config_name_hash, top_level_env_options

ROOT = Path(__file__).resolve().parents[1]
CROWD = ROOT / "checkpoints/crowds/learned_humans_cc_hsfm_n5_s0/best.pt"
LEARNED = ["human_policy=learned", f"human_checkpoint={CROWD}"]
LEARNED_ENV = ["+env.human_policy=learned", f"+env.human_checkpoint={CROWD}"]


def _compose(name: str, *overrides: str):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        return compose(config_name=name, overrides=list(overrides))


def _train_settings(*overrides: str):
    sys.path.insert(0, str(ROOT))
    try:
        import train
    finally:
        sys.path.remove(str(ROOT))
    return train.settings_from_config(_compose("train", *overrides))


def _run(script: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(ROOT / script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_evaluate_keys_reach_the_env_and_the_identity():
    scripted = setting_from_config(_compose("evaluate"))
    learned = setting_from_config(_compose("evaluate", *LEARNED))
    plus = setting_from_config(_compose("evaluate", *LEARNED_ENV))
    assert learned.env["human_policy"] == "learned"
    assert learned.env["human_checkpoint"] == str(CROWD)
    assert "human_policy" not in scripted.env  # the EnvConfig default: scripted
    fields = learned.identity().fields
    assert fields["env.human_policy"] == "learned"
    assert fields["env.human_checkpoint"].startswith("sha256:")  # by content, not path
    assert learned.identity().hash != scripted.identity().hash
    assert learned.identity().hash == plus.identity().hash  # one run, two spellings
    mixed = setting_from_config(_compose("evaluate", *LEARNED, "learned_humans=[human_0]"))
    assert mixed.env["learned_humans"] == ["human_0"]
    assert mixed.identity().hash != learned.identity().hash


@pytest.mark.parametrize("kind,name,extra", [("evaluate", "evaluate", ()),
                                             ("train", "train", ()),
                                             ("learned_humans", "train",
                                              ("+experiment=learned_humans",))])
def test_directory_hash_tells_the_crowds_apart(kind, name, extra):
    scripted = _compose(name, *extra)
    learned = _compose(name, *extra, *LEARNED)
    plus = _compose(name, *extra, *LEARNED_ENV)
    h = {k: config_name_hash(kind, _root_=c) for k, c in
         (("scripted", scripted), ("learned", learned), ("plus", plus))}
    assert h["learned"] != h["scripted"]
    assert h["learned"] == h["plus"]
    # left at their defaults the new keys add nothing: run directories named before them
    # keep their names
    bare = OmegaConf.to_container(scripted)
    for key in ("human_policy", "human_checkpoint", "learned_humans"):
        del bare[key]
    assert config_name_hash(kind, _root_=OmegaConf.create(bare)) == h["scripted"]


def test_train_keys_reach_the_env_and_the_identity():
    scripted = _train_settings()
    learned = _train_settings(*LEARNED)
    assert scripted.env.human_policy == "scripted"
    assert learned.env.human_policy == "learned"
    assert learned.env.human_checkpoint == str(CROWD)
    assert learned.identity().hash != scripted.identity().hash
    assert learned.identity().hash == _train_settings(*LEARNED_ENV).identity().hash
    diff = scripted.identity().diff(learned.identity())
    assert any(d.startswith("env.human_policy:") for d in diff)


def test_both_spellings_with_different_values_are_refused():
    with pytest.raises(ValueError, match=r"human_policy='learned' and "
                                         r"env\.human_policy='scripted' disagree"):
        setting_from_config(_compose("evaluate", *LEARNED, "+env.human_policy=scripted"))
    with pytest.raises(ValueError, match="human_checkpoint=.* and env.human_checkpoint="):
        _train_settings(*LEARNED, "+env.human_checkpoint=other.pt")
    # the same value both ways is one option
    same = setting_from_config(_compose("evaluate", *LEARNED, "+env.human_policy=learned"))
    assert same.env["human_policy"] == "learned"
    assert top_level_env_options({"human_policy": None, "learned_humans": [],
                                  "env": {"human_policy": "learned"}}) == {}


def test_a_legacy_config_check_sees_the_top_level_keys():
    """A directory's stored config compared with a request: the key counts as env.*."""
    sections = ("env",)
    stored = {"env": {"time_limit": 10.0}}
    request = {"env": {"time_limit": 10.0}, "human_policy": None}
    assert config_diff(stored, request, sections) == []
    diff = config_diff(stored, {**request, "human_policy": "learned"}, sections)
    assert diff == ["env.human_policy: stored (missing), requested 'learned'"]
    assert config_diff({"env": {"time_limit": 10.0, "human_policy": "learned"}},
                       {**request, "human_policy": "learned"}, sections) == []


@pytest.mark.slow
def test_evaluate_cli_with_the_shipped_crowd(tmp_path):
    run = tmp_path / "learned"
    out = _run("evaluate.py", ["policy=orca", *LEARNED, "n_humans=3", "trials=2", "workers=1",
                               "+env.time_limit=10.0", "progress=false",
                               f"hydra.run.dir={run}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads((run / "summary.json").read_text())["episodes"] == 2
    fields = json.loads((run / "identity.json").read_text())["fields"]
    assert fields["env.human_policy"] == "learned"
    # the scripted crowd is another setting: refused in the learned crowd's directory
    out = _run("evaluate.py", ["policy=orca", "n_humans=3", "trials=2", "workers=1",
                               "+env.time_limit=10.0", "progress=false",
                               f"hydra.run.dir={run}"], tmp_path)
    assert out.returncode != 0
    assert "env.human_policy: stored 'learned', requested 'scripted'" in out.stderr
    bad = _run("evaluate.py", ["policy=orca", *LEARNED, "+env.human_policy=scripted",
                               "trials=1", f"hydra.run.dir={tmp_path / 'bad'}"], tmp_path)
    assert bad.returncode != 0
    assert "human_policy='learned' and env.human_policy='scripted' disagree" in bad.stderr


@pytest.mark.slow
def test_train_cli_with_the_shipped_crowd(tmp_path):
    run = tmp_path / "run"
    out = _run("train.py", ["scenario=cc", "human_model=sfm", "n_humans=2", *LEARNED,
                            "il.episodes=2", "il.epochs=1", "il.slots=2", "train.episodes=2",
                            "train.batches_per_episode=2", "train.batch_size=8",
                            "train.val_episodes=1", "train.collector=inline",
                            "train.policy_lag=0", "final_eval_episodes=1",
                            "+env.time_limit=10.0", "progress=false", "tensorboard=false",
                            f"hydra.run.dir={run}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    fields = json.loads((run / "identity.json").read_text())["fields"]
    assert fields["env.human_policy"] == "learned"
    assert json.loads((run / "summary.json").read_text())["episodes"] == 2
