"""Fault injection: each silent-wrong-result case of a run directory, and its refusal.

Mismatched resumes name the differing field, a second writer is locked out, stale
summaries are refused, booleans are strict, damaged checkpoints do not load, bad options
fail before any work (tiny configs throughout).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import socialzoo
from socialzoo.envs import EnvConfig
from socialzoo.experiments.evaluation import (
    EvalSetting,
    evaluate,
    read_episodes,
    setting_from_config,
)
from socialzoo.experiments.run_dirs import adopt
from socialzoo.networks.checkpoint import load_checkpoint, save_checkpoint
from socialzoo.rl.trainer import ILSettings, RLSettings, Trainer, TrainSettings
from socialzoo.utils.run_dirs import (
    CONFIG_SECTIONS,
    RunLocked,
    RunMismatch,
    check_summary,
    config_diff,
    read_identity,
    run_lock,
)

ROOT = Path(__file__).resolve().parents[1]
ENV = {"scenario": "cc", "human_model": "sfm", "n_humans": 2, "time_limit": 6.0}
SARL_A = ROOT / "checkpoints/study_scale0.05/sarl_cc_hsfm_n5_s0/best.pt"
SARL_B = ROOT / "checkpoints/study_scale0.05/sarl_cc_orca_n5_s0/best.pt"


def _eval(run_dir, policy="bp", trials=2, **kw):
    env = {**ENV, **kw.pop("env", {})}
    return evaluate(EvalSetting(policy, env, trials=trials, **kw), run_dir, progress=False)


# -- 1. evaluate resumes only the same setting ---------------------------------------------


def test_evaluate_refuses_another_checkpoint_in_the_same_directory(tmp_path):
    _eval(tmp_path, "sarl", trials=1, checkpoint=str(SARL_A))
    with pytest.raises(RunMismatch, match="checkpoint_sha256"):
        _eval(tmp_path, "sarl", trials=1, checkpoint=str(SARL_B))
    rows = read_episodes(tmp_path / "episodes.csv")
    assert [r["checkpoint"] for r in rows] == [str(SARL_A)]  # A's rows, not relabelled
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["setting"]["checkpoint"] == str(SARL_A)


@pytest.mark.parametrize("change,field", [
    ({"policy": "ssp"}, "policy"),
    ({"env": {"human_model": "orca"}}, "env.human_model"),
    ({"env": {"n_humans": 3}}, "env.n_humans"),
    ({"env": {"robot_visible": False}}, "env.robot_visible"),
    ({"seed_offset": 7}, "seed_offset"),
    ({"env": {"noise": 0.1}}, "env.noise"),
])
def test_evaluate_refuses_each_differing_field(tmp_path, change, field):
    _eval(tmp_path, trials=1)
    before = (tmp_path / "episodes.csv").read_text()
    kw = dict(change)
    policy = kw.pop("policy", "bp")
    with pytest.raises(RunMismatch, match=field.replace(".", r"\.")) as error:
        _eval(tmp_path, policy, trials=3, **kw)
    assert "delete" in str(error.value)  # says how to start fresh
    assert (tmp_path / "episodes.csv").read_text() == before


def test_more_trials_extend_the_same_run(tmp_path):
    _eval(tmp_path, trials=1)
    summary = _eval(tmp_path, trials=3)
    assert summary["episodes"] == summary["rows"] == 3
    assert read_identity(tmp_path).extent == {"trials": 3}


def test_identity_holds_every_env_field_and_leaves_out_non_results():
    identity = EvalSetting("bp", ENV).identity()
    for name in EnvConfig.__dataclass_fields__:
        if name != "render_mode":
            assert f"env.{name}" in identity.fields, name
    same = EvalSetting("bp", {**ENV, "render_mode": "rgb_array"}, trials=50).identity()
    assert same.hash == identity.hash  # neither the render mode nor the trials


def test_a_record_predating_a_new_env_option_matches_its_default():
    from socialzoo.utils.run_dirs import RunIdentity

    current = EvalSetting("bp", ENV).identity()
    older = RunIdentity("evaluate", {k: v for k, v in current.fields.items()
                                     if k != "env.obs_dtype"})
    assert older.diff(current) == []
    other = EvalSetting("bp", {**ENV, "obs_dtype": "float64"}).identity()
    assert older.diff(other) == ["env.obs_dtype: stored (missing), requested 'float64'"]


# -- legacy directories (no identity record) ---------------------------------------------


def _eval_config(**overrides):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        cfg = compose(config_name="evaluate", overrides=[
            "scenario=cc", "human_model=sfm", "n_humans=2", "trials=1", "+env.time_limit=6.0",
            *[f"{k}={v}" for k, v in overrides.items()]], return_hydra_config=True)
    return cfg


def test_legacy_directory_is_checked_against_its_config_then_adopted(tmp_path):
    cfg = _eval_config()
    plain = OmegaConf.to_container(cfg, resolve=False)
    plain.pop("hydra")
    config = OmegaConf.to_container(OmegaConf.create(plain), resolve=True)
    evaluate(setting_from_config(cfg), tmp_path, progress=False, config=config)
    (tmp_path / "identity.json").unlink()  # a directory from before identity records
    other = {**config, "seed_offset": 5}
    with pytest.raises(RunMismatch, match="seed_offset"):
        evaluate(setting_from_config(OmegaConf.create(other)), tmp_path, progress=False,
                 config=other)
    assert not (tmp_path / "identity.json").exists()
    adopted = adopt(tmp_path, dry_run=True)  # the command checks it out
    assert adopted.hash == setting_from_config(cfg).identity().hash
    evaluate(setting_from_config(cfg), tmp_path, progress=False, config=config)
    assert read_identity(tmp_path).hash == adopted.hash


def test_adopt_refuses_rows_of_another_setting(tmp_path):
    _eval(tmp_path, trials=1)
    (tmp_path / "identity.json").unlink()
    cfg = _eval_config(**{"policy": "ssp"})
    plain = OmegaConf.to_container(cfg, resolve=False)
    plain.pop("hydra")
    (tmp_path / "config.yaml").write_text(OmegaConf.to_yaml(OmegaConf.create(plain)))
    with pytest.raises(RunMismatch, match="policy: stored 'bp', requested 'ssp'"):
        adopt(tmp_path)


def test_the_running_study_config_still_resumes():
    """A copy of the config of a study run started at d68e6aa (``+study_commit``): the
    current composition of the same job checks out field by field; a changed option not."""
    stored = OmegaConf.to_container(OmegaConf.load(ROOT / "tests/data/"
                                                   "legacy_study_train_config.yaml"))
    job = ["+experiment=study_train", "policy=sarl", "scenario=hs", "human_model=orca"]
    sections, ignore, _ = CONFIG_SECTIONS["train"]
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        same = compose(config_name="train", overrides=[*job, "+study_commit=0123abc"])
        other = compose(config_name="train", overrides=[*job, "seed=1"])
    assert config_diff(stored, OmegaConf.to_container(same, resolve=True), sections,
                       ignore) == []
    assert config_diff(stored, OmegaConf.to_container(other, resolve=True), sections,
                       ignore) == ["seed: stored 0.0, requested 1.0"]
    missing = {k: v for k, v in stored.items() if k != "n_humans"}
    assert config_diff(missing, OmegaConf.to_container(same, resolve=True), sections,
                       ignore) == ["n_humans: stored (missing), requested 5.0"]


# -- default run-directory names -----------------------------------------------------------


def test_default_directories_name_what_they_hold():
    def run_dir(*overrides):
        with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
            cfg = compose(config_name="evaluate", overrides=list(overrides),
                          return_hydra_config=True)
        return OmegaConf.select(cfg, "hydra.run.dir")

    base = run_dir("policy=sarl", f"checkpoint={SARL_A}")
    assert base != run_dir("policy=sarl", f"checkpoint={SARL_B}")
    assert base != run_dir("policy=sarl", f"checkpoint={SARL_A}", "robot_visible=false")
    assert base != run_dir("policy=sarl", f"checkpoint={SARL_A}", "seed_offset=0")
    assert base != run_dir("policy=sarl", f"checkpoint={SARL_A}", "+env.time_limit=20.0")
    assert base == run_dir("policy=sarl", f"checkpoint={SARL_A}", "trials=7", "workers=1")


# -- 2-4. the trainers ------------------------------------------------------------------


def _train_settings(episodes=1, seed=3, lr=0.001):
    env = EnvConfig(scenario="cc", scenario_params={"circle_radius": 3.0}, human_model="sfm",
                    n_humans=2, robot_visible=False, reward_mode="lookahead",
                    action_type="discrete", human_dt=0.0125, time_limit=8.0)
    return TrainSettings(policy="sarl", env=env, seed=seed,
                         il=ILSettings(episodes=2, epochs=1, slots=2),
                         train=RLSettings(episodes=episodes, batches_per_episode=2,
                                          batch_size=8, val_interval=1, val_episodes=1,
                                          checkpoint_interval=100, collector="inline",
                                          policy_lag=0, lr=lr),
                         final_eval_episodes=1)


def test_train_refuses_to_overwrite_and_to_resume_another_setting(tmp_path):
    Trainer(_train_settings(), tmp_path, progress=False, tensorboard=False).run(
        config_yaml="seed: 3\n")
    summary = (tmp_path / "summary.json").read_text()
    best = (tmp_path / "checkpoints/best.pt").read_bytes()
    with pytest.raises(RunMismatch, match="already holds a training run"):
        Trainer(_train_settings(), tmp_path, progress=False, tensorboard=False).run()
    with pytest.raises(RunMismatch, match="seed: stored 3.0, requested 4.0"):
        Trainer(_train_settings(seed=4), tmp_path, progress=False, tensorboard=False).run(
            resume=True, config_yaml="seed: 4\n")
    with pytest.raises(RunMismatch, match="train.lr"):
        Trainer(_train_settings(lr=0.01), tmp_path, progress=False, tensorboard=False).run(
            resume=True)
    # nothing was touched: the run, its summary and its config.yaml
    assert (tmp_path / "summary.json").read_text() == summary
    assert (tmp_path / "checkpoints/best.pt").read_bytes() == best
    assert (tmp_path / "config.yaml").read_text() == "seed: 3\n"
    stamped = json.loads(summary)
    assert stamped["identity"] == _train_settings().identity().hash and stamped["rows"] == 1
    # a longer schedule continues the same run
    done = Trainer(_train_settings(episodes=2), tmp_path, progress=False,
                   tensorboard=False).run(resume=True)
    assert done["episodes"] == 2
    assert read_identity(tmp_path).extent == {"episodes": 2, "final_eval_episodes": 1}


def test_a_training_run_from_before_identity_records_resumes(tmp_path):
    config = {"seed": 3, "train": {"lr": 0.001, "episodes": 1}, "study_commit": "d68e6aa"}
    Trainer(_train_settings(), tmp_path, config=config, progress=False,
            tensorboard=False).run(config_yaml=OmegaConf.to_yaml(config))
    (tmp_path / "identity.json").unlink()  # what an earlier commit left: no record, and
    for name in ("last.pt", "best.pt", "il.pt"):  # checkpoints without one
        path = tmp_path / "checkpoints" / name
        data = torch.load(path, weights_only=True)
        del data["identity"]
        torch.save(data, path)
    other = {**config, "seed": 4}
    with pytest.raises(RunMismatch, match="seed: stored 3.0, requested 4.0"):
        Trainer(_train_settings(episodes=2), tmp_path, config=other, progress=False,
                tensorboard=False).run(resume=True)
    assert not (tmp_path / "identity.json").exists()
    later = {**config, "train": {"lr": 0.001, "episodes": 2}, "study_commit": "e777d2d"}
    done = Trainer(_train_settings(episodes=2), tmp_path, config=later, progress=False,
                   tensorboard=False).run(resume=True)
    assert done["episodes"] == 2 and read_identity(tmp_path) is not None


def test_learned_crowd_refuses_other_options_and_keeps_no_stale_best(tmp_path):
    from socialzoo.rl.human_trainer import HumanTrainer, HumanTrainSettings

    def settings(**kw):
        options = dict(env=EnvConfig(n_humans=2, robot=False, time_limit=4.0,
                                     scenario_params={"circle_radius": 2.0}),
                       n_envs=2, steps_per_batch=4, iterations=1, hidden=(8,),
                       minibatch_size=8, eval_episodes=0, epochs=1, seed=0)
        return HumanTrainSettings(**{**options, **kw})

    HumanTrainer(settings(), tmp_path).run()
    text = (tmp_path / "summary.json").read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c} in summary.json"))
    for change, field in (({"seed": 1}, "seed"), ({"lr": 1e-2}, "mappo.lr"),
                          ({"env": EnvConfig(n_humans=2, robot=False, time_limit=5.0,
                                             scenario_params={"circle_radius": 2.0})},
                           "env.time_limit")):
        with pytest.raises(RunMismatch, match=field.replace(".", r"\.")):
            HumanTrainer(settings(**change), tmp_path).run(resume=True)
    with pytest.raises(RunMismatch, match="already holds"):
        HumanTrainer(settings(), tmp_path).run()
    # a fresh run (no last.pt) never keeps an earlier attempt's best.pt
    fresh = tmp_path / "fresh"
    (fresh / "checkpoints").mkdir(parents=True)
    shutil.copy(tmp_path / "checkpoints/best.pt", fresh / "checkpoints/best.pt")
    with pytest.raises(RunMismatch):  # results without a record that cannot be checked
        HumanTrainer(settings(seed=5), fresh).run(resume=True)


# -- 5. one writer per run directory -------------------------------------------------------


def test_second_writer_is_refused_naming_the_holder(tmp_path):
    with run_lock(tmp_path):
        with pytest.raises(RunLocked, match=f"PID {os.getpid()}"):
            _eval(tmp_path, trials=1)
        with pytest.raises(RunLocked):
            Trainer(_train_settings(), tmp_path, progress=False, tensorboard=False).run()
    assert not (tmp_path / "episodes.csv").exists()
    _eval(tmp_path, trials=1)  # released: a later run proceeds


def test_lock_of_a_killed_process_is_released(tmp_path):
    code = ("import sys, time; from socialzoo.utils.run_dirs import run_lock\n"
            f"with run_lock({str(tmp_path)!r}):\n    print('locked', flush=True); time.sleep(60)")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "locked"
        with pytest.raises(RunLocked, match=f"PID {child.pid}"):
            _eval(tmp_path, trials=1)
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
        _eval(tmp_path, trials=1)
    finally:
        child.kill()


# -- 7. stale summaries --------------------------------------------------------------------


def test_report_refuses_a_summary_that_disagrees_with_its_rows(tmp_path):
    from socialzoo.experiments.study import collect

    run = tmp_path / "bp"
    _eval(run, trials=3)
    assert collect([tmp_path])[0][0]["episodes"] == 3
    lines = (run / "episodes.csv").read_text().splitlines()
    (run / "episodes.csv").write_text("\n".join(lines[:-1]) + "\n")  # a row lost
    with pytest.raises(ValueError, match="summarises 3 rows, episodes.csv holds 2"):
        collect([tmp_path])
    summary = json.loads((run / "summary.json").read_text())
    assert check_summary(run, summary, 2)
    assert check_summary(run, summary, 3) == []


def test_an_extended_run_drops_its_old_summary_until_it_completes(tmp_path):
    _eval(tmp_path, trials=2)
    setting = EvalSetting("bp", ENV, trials=4)
    from socialzoo.utils.run_dirs import open_run

    with run_lock(tmp_path):  # what an extension to 4 trials records before it is killed
        open_run(tmp_path, setting.identity(), ("episodes.csv",))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert any("unfinished" in p for p in check_summary(tmp_path, summary, 2))
    # and evaluate itself removes the summary before adding trials
    import socialzoo.experiments.evaluation as evaluation

    original = evaluation._run_trials

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    evaluation._run_trials = killed
    try:
        with pytest.raises(KeyboardInterrupt):
            evaluate(setting, tmp_path, progress=False)
    finally:
        evaluation._run_trials = original
    assert not (tmp_path / "summary.json").exists()


def test_legacy_summary_covering_fewer_trials_than_its_config_is_refused(tmp_path):
    from socialzoo.experiments.study import collect

    run = tmp_path / "run"
    _eval(run, trials=2)
    (run / "identity.json").unlink()
    summary = json.loads((run / "summary.json").read_text())
    for key in ("identity", "rows", "extent"):
        summary.pop(key)
    (run / "summary.json").write_text(json.dumps(summary))
    (run / "config.yaml").write_text("trials: 5\n")
    with pytest.raises(ValueError, match="asks for 5 trials, summary.json covers 2"):
        collect([tmp_path])


# -- 8. strict booleans --------------------------------------------------------------------


@pytest.mark.parametrize("value", ["no", "off", "yes", "0", 1, 0, "False "])
def test_booleans_are_true_or_false_only(value):
    with pytest.raises(ValueError, match="robot_visible must be true or false"):
        socialzoo.parallel_env(robot_visible=value)
    with pytest.raises(ValueError, match="must be true or false"):
        EnvConfig(randomize_attributes=value)


def test_boolean_strings_true_and_false_mean_what_they_say():
    assert EnvConfig(robot_visible="false").robot_visible is False
    assert EnvConfig(robot_visible="True").robot_visible is True
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        off = compose(config_name="evaluate", overrides=["robot_visible=off"])
        quoted = compose(config_name="evaluate", overrides=["robot_visible='false'"])
    with pytest.raises(ValueError, match="robot_visible must be true or false, got 'off'"):
        setting_from_config(off)
    assert setting_from_config(quoted).env["robot_visible"] is False


# -- bad options fail before any work ------------------------------------------------------


@pytest.mark.parametrize("section,name,value,match", [
    ("", "seed", 1.5, "seed must be an integer"),
    ("", "seed", -1, "seed must be an integer >= 0"),
    ("", "final_eval_episodes", -3, "final_eval_episodes must be >= 0"),
    ("train", "episodes", "abc", "train.episodes must be an integer"),
    ("train", "lr", float("nan"), "train.lr must be a finite number"),
    ("train", "momentum", 5.0, r"train.momentum must be in \[0, 1\)"),
    ("train", "val_episodes", -1, "train.val_episodes must be >= 0"),
    ("train", "epsilon_decay", 0, "train.epsilon_decay must be >= 1"),
    ("il", "lr", float("inf"), "il.lr must be a finite number"),
])
def test_train_options_are_validated(tmp_path, section, name, value, match):
    settings = _train_settings()
    setattr(getattr(settings, section) if section else settings, name, value)
    with pytest.raises(ValueError, match=match):
        Trainer(settings, tmp_path, progress=False, tensorboard=False)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("option,value,match", [
    ("workers", "abc", "workers must be an integer"),
    ("workers", 0, "workers must be an integer >= 1"),
    ("save_episodes", -1, "save_episodes must be an integer >= 0"),
    ("progress", "no", "progress must be true or false"),
])
def test_evaluate_options_are_validated(tmp_path, option, value, match):
    kwargs = {"workers": 1, "save_episodes": 0, "progress": False, option: value}
    with pytest.raises(ValueError, match=match):
        evaluate(EvalSetting("bp", ENV, trials=1), tmp_path / "run", **kwargs)
    assert not (tmp_path / "run").exists()
    with pytest.raises(ValueError, match="seed_offset must be an integer"):
        EvalSetting("bp", ENV, seed_offset="abc")


def test_truncated_episodes_table_names_file_and_line(tmp_path):
    _eval(tmp_path, trials=2)
    path = tmp_path / "episodes.csv"
    text = path.read_text()
    path.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 40])
    with pytest.raises(ValueError, match=r"episodes\.csv, line 3"):
        read_episodes(path)


# -- 9. damaged checkpoints ----------------------------------------------------------------


def test_every_shipped_checkpoint_loads():
    from socialzoo.rl.mappo import load_human_checkpoint

    paths = sorted((ROOT / "checkpoints").rglob("*.pt"))
    assert len(paths) >= 28
    for path in paths:
        (load_human_checkpoint if "crowds" in path.parts else load_checkpoint)(path)


def test_damaged_checkpoint_bytes_are_refused(tmp_path):
    damaged = tmp_path / "best.pt"
    data = bytearray(SARL_A.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(b ^ 0x5A for b in data[middle:middle + 64])
    damaged.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="damaged"):
        load_checkpoint(damaged)
    with pytest.raises(ValueError, match="damaged"):
        _eval(tmp_path / "run", "sarl", trials=1, checkpoint=str(damaged))


def test_non_finite_missing_or_misshapen_weights_are_refused(tmp_path):
    data = load_checkpoint(SARL_A)
    name = next(iter(data["weights"]))
    cases = {
        "nan": ({**data, "weights": {**data["weights"],
                                     name: torch.full_like(data["weights"][name], np.nan)}},
                "non-finite"),
        "none": ({**data, "weights": {}}, "holds no weights"),
        "shape": ({**data, "weights": {**data["weights"], name: torch.zeros(3, 3)}},
                  "do not fit its network"),
    }
    for label, (payload, match) in cases.items():
        path = tmp_path / f"{label}.pt"
        save_checkpoint(path, {k: v for k, v in payload.items()
                               if k not in ("format", "format_version", "observation_layout")})
        with pytest.raises(ValueError, match=match):
            load_checkpoint(path)
    with pytest.raises(ValueError, match="is a directory"):
        load_checkpoint(tmp_path)


# -- also fixed ----------------------------------------------------------------------------


@pytest.mark.parametrize("model", ["orca", "sfm", "hsfm", "hsfm_original"])
def test_rollout_refuses_an_agent_inside_an_obstacle(model):
    from socialzoo.sim import rollout

    init = {"position": np.array([[0.16, -0.40], [3.0, 0.0]]), "velocity": np.zeros((2, 2)),
            "goal": np.array([[5.0, 0.0], [-5.0, 0.0]]), "radius": np.full(2, 0.3),
            "v_max": np.ones(2)}
    inside = [{"type": "circle", "center": (0.18, -0.40), "radius": 1.2}]
    with pytest.raises(ValueError, match="agent 0 starts inside obstacle circle 0"):
        rollout(model, init, 10, obstacles=inside)
    square = [{"type": "polygon", "vertices": [(2.5, -0.5), (3.5, -0.5), (3.5, 0.5),
                                               (2.5, 0.5)]}]
    with pytest.raises(ValueError, match="agent 1 starts inside obstacle polygon 0"):
        rollout(model, init, 10, obstacles=square)
    outside = [{"type": "circle", "center": (0.0, 3.0), "radius": 1.0}]
    out = rollout(model, init, 10, obstacles=outside)
    assert all(np.isfinite(v).all() for v in out.values())


def test_robot_action_overflow_complex_and_boolean_seed():
    env = socialzoo.parallel_env(n_humans=1)
    env.reset(seed=1000)
    start = env.core.robot.position[0].copy()
    env.step({"robot": np.array([1e200, 0.0])})
    moved = env.core.robot.position[0] - start
    assert moved[0] == pytest.approx(env.config.robot_v_max * env.config.robot_step)
    with pytest.raises(ValueError, match="must be real"):
        env.step({"robot": np.array([1 + 1j, 0])})
    with pytest.raises(ValueError, match="seed must be an integer"):
        env.reset(seed=True)


def test_evaluate_aggregates_in_trial_order(tmp_path):
    import socialzoo.experiments.evaluation as evaluation

    straight = _eval(tmp_path / "a", trials=4)
    original = evaluation._run_trials
    evaluation._run_trials = lambda s, trials, *a: original(s, trials[::-1], *a)[::-1]
    try:
        shuffled = evaluate(EvalSetting("bp", ENV, trials=4), tmp_path / "b", progress=False,
                            chunk=4)
    finally:
        evaluation._run_trials = original
    assert shuffled["metrics"] == straight["metrics"]


def test_evaluate_workers_exit_with_their_parent(tmp_path):
    code = ("import time\nfrom socialzoo.experiments.evaluation import _pool\n"
            "pool = _pool(2)\nfutures = [pool.submit(time.sleep, 120) for _ in range(2)]\n"
            "time.sleep(0.5)\nprint('ready', flush=True)\ntime.sleep(120)\n")
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert parent.stdout.readline().strip() == "ready"
        children: list[int] = []
        deadline = time.monotonic() + 60
        while len(children) < 2 and time.monotonic() < deadline:
            text = Path(f"/proc/{parent.pid}/task/{parent.pid}/children").read_text()
            children = [int(p) for p in text.split()]
            time.sleep(0.2)
        workers = [p for p in children if "spawn_main" in
                   Path(f"/proc/{p}/cmdline").read_bytes().decode(errors="replace")]
        assert workers
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 30
        while any(Path(f"/proc/{p}").exists() for p in workers) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(Path(f"/proc/{p}").exists()
                       and "Z" not in Path(f"/proc/{p}/stat").read_text().split()[2]
                       for p in workers)
    finally:
        parent.kill()
