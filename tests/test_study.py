"""The study's sweeps (socialzoo.study, conf/experiment/study_*.yaml, conf/hydra/launcher/):
config composition of every experiment and launcher, the scale knob, resumable planning,
and a tiny train -> evaluate -> report run."""

from __future__ import annotations

import csv
import importlib.util
import itertools
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hydra.utils import get_class
from omegaconf import OmegaConf

from socialzoo.experiments import study
from socialzoo.experiments.resolvers import parallel_jobs, scaled
from socialzoo.experiments.study import figures as study_figures
from socialzoo.experiments.study import hydra_configs

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"


def _has(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


JOBLIB = _has("hydra_plugins.hydra_joblib_launcher")
SUBMITIT = _has("hydra_plugins.hydra_submitit_launcher")
RAY = _has("hydra_plugins.hydra_ray_launcher")
#: The experiments launch with joblib by default; without the plugin compose with basic.
BASE = [] if JOBLIB else ["hydra/launcher=basic"]
POLICIES = {p.stem for p in (CONF / "policy").glob("*.yaml")}
TEST_BLOCKS = {"study_test_main": 810, "study_test_baselines": 90, "study_test_unseen": 135,
               "study_test_obstacles": 10, "study_test_noise": 30,
               "study_test_cross_model": 45}


def _job(jobs, **values):
    """The one job whose overrides include every key=value given."""
    want = {f"{k.replace('__', '.')}={v}" for k, v in values.items()}
    found = [j for j in jobs if want <= set(j)]
    assert len(found) == 1, (values, found[:3])
    return found[0]


def _config(experiment, job):
    return study.job_configs(experiment, [job])[0]


# ----------------------------------------------------------------------------- composition

def test_experiments_are_known_and_unknown_ones_refused():
    assert set(study.experiment_names()) == {"study_train", "study_test", *TEST_BLOCKS}
    assert study.primary_config("study_train") == "train"
    assert study.primary_config("study_test_noise") == "evaluate"
    with pytest.raises(ValueError, match="unknown experiment 'study_nope'"):
        study.expand("study_nope")


def test_study_train_is_the_27_settings():
    jobs = study.expand("study_train", BASE)
    settings = {tuple(o for o in j if o.split("=")[0] in ("policy", "scenario", "human_model"))
                for j in jobs}
    assert len(jobs) == len(settings) == 27
    assert {o for j in jobs for o in j if o.startswith("policy=")} == \
        {"policy=cadrl", "policy=lstm_rl", "policy=sarl"}
    sys.path.insert(0, str(ROOT))
    try:
        import train
    finally:
        sys.path.remove(str(ROOT))
    from socialzoo.rl.trainer import TRAINABLE

    for policy in ("cadrl", "lstm_rl", "sarl"):
        if policy not in POLICIES:  # its config is still being written: nothing to compose
            continue
        cfg = _config("study_train", _job(jobs, policy=policy, scenario="hs",
                                          human_model="sfm"))
        n = 1 if policy == "cadrl" else 5
        assert cfg.n_humans == n and cfg.resume is True and cfg.progress is False
        assert study.run_dir_of(cfg) == Path(f"runs/study/scale1.0/train/{policy}_hs_sfm_n{n}_s0")
        assert (cfg.il.episodes, cfg.train.episodes, cfg.train.epsilon_decay,
                cfg.train.val_interval, cfg.train.val_episodes, cfg.final_eval_episodes) == \
            (3000, 10000, 4000, 1000, 100, 100)
        if policy in TRAINABLE:  # lstm_rl: once train.py can train it
            settings = train.settings_from_config(cfg)
            assert settings.env.n_humans == n and settings.env.scenario == "hs"


def test_study_test_blocks_cover_the_protocol():
    assert study.blocks("study_test", BASE) == ["study_test_main", "study_test_baselines",
                                                "study_test_unseen", "study_test_obstacles",
                                                "study_test_noise"]
    expanded = {name: study.expand(name, BASE) for name in TEST_BLOCKS}
    assert {name: len(jobs) for name, jobs in expanded.items()} == TEST_BLOCKS
    main = expanded["study_test_main"]
    sarl = _config("study_test_main", _job(main, policy="sarl", study__train_setting="hs_sfm",
                                           scenario="pt", human_model="orca", n_humans=15))
    assert sarl.checkpoint == "runs/study/scale1.0/train/sarl_hs_sfm_n5_s0/checkpoints/best.pt"
    assert study.run_dir_of(sarl) == \
        Path("results/study/scale1.0/sarl_hs_sfm_n5_s0/pt_orca_n15_noise0.0")
    assert (sarl.trials, sarl.workers, sarl.robot_visible, sarl.seed_offset) == \
        (100, 1, True, 1000)
    cadrl = _config("study_test_main", _job(main, policy="cadrl", study__train_setting="cc_orca",
                                            scenario="cc", human_model="sfm", n_humans=5))
    assert cadrl.checkpoint.endswith("/cadrl_cc_orca_n1_s0/checkpoints/best.pt")
    bp = _config("study_test_baselines", _job(expanded["study_test_baselines"], policy="bp",
                                              scenario="cc", human_model="hsfm", n_humans=25))
    assert bp.checkpoint is None
    assert study.run_dir_of(bp) == Path("results/study/scale1.0/bp/cc_hsfm_n25_noise0.0")
    sys.path.insert(0, str(ROOT))
    try:
        import evaluate
    finally:
        sys.path.remove(str(ROOT))
    setting = evaluate.setting_from_config(bp)
    assert setting.policy == "bp" and setting.env["n_humans"] == 25
    # a setting shared by two blocks is one directory (run once, resumed by the other)
    noise0 = _config("study_test_noise", _job(expanded["study_test_noise"],
                                              study__train_setting="hs_hsfm", scenario="cc",
                                              noise="0.0"))
    same = _config("study_test_main", _job(main, policy="sarl", study__train_setting="hs_hsfm",
                                           scenario="cc", human_model="hsfm", n_humans=15))
    assert study.run_dir_of(noise0) == study.run_dir_of(same)
    noisy = _config("study_test_noise", _job(expanded["study_test_noise"],
                                             study__train_setting="hs_orca", scenario="pt",
                                             noise="0.3"))
    assert noisy.noise == 0.3 and noisy.n_humans == 15 and noisy.human_model.name == "hsfm"
    unseen = {o for j in expanded["study_test_unseen"] for o in j if o.startswith("scenario=")}
    assert unseen == {"scenario=pet", "scenario=rc", "scenario=cn"}
    # the fast planner composes exactly what Hydra composes
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        full = compose("evaluate", overrides=list(_job(main, policy="sarl", scenario="pt",
                                                       study__train_setting="hs_sfm",
                                                       human_model="orca", n_humans=15)),
                       return_hydra_config=True)
        assert study.run_dir_of(full) == study.run_dir_of(sarl)
        assert full.checkpoint == sarl.checkpoint and full.trials == sarl.trials
        # the index alone is no sweep: it leaves the run names to its blocks
        index = compose("evaluate", overrides=["+experiment=study_test", *BASE],
                        return_hydra_config=True)
        with pytest.raises(Exception, match="run_name"):
            str(index.hydra.sweep.subdir)


LAUNCHERS = [("study_local", JOBLIB, "hydra-joblib-launcher"),
             ("study_slurm", SUBMITIT, "hydra-submitit-launcher"),
             ("study_ray", RAY, "hydra-ray-launcher")]


@pytest.mark.parametrize("launcher,installed,package", LAUNCHERS)
@pytest.mark.parametrize("experiment", ["study_train", "study_test_main"])
def test_launchers_compose(launcher, installed, package, experiment, monkeypatch):
    if not installed:
        pytest.skip(f"{package} is not installed (pip install 'socialzoo[...]')")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    cfg = hydra_configs._compose(study.primary_config(experiment),
                         [f"+experiment={experiment}", f"hydra/launcher={launcher}"])
    launch = OmegaConf.to_container(cfg.hydra.launcher, resolve=True)
    cores = 1  # one job per core for both (benchmarks/concurrency.py)
    if launcher == "study_local":
        assert launch["n_jobs"] == parallel_jobs(cores) >= 1
    elif launcher == "study_slurm":
        assert launch["cpus_per_task"] == cores and launch["nodes"] == 1
        assert (launch["timeout_min"], launch["max_num_timeout"]) == \
            ((1440, 5) if experiment == "study_train" else (240, 0))
        assert launch["submitit_folder"].startswith(str(cfg.hydra.sweep.dir))
        tuned = hydra_configs._compose(study.primary_config(experiment),
                               [f"+experiment={experiment}", f"hydra/launcher={launcher}",
                                "hydra.launcher.partition=cpu"])
        assert tuned.hydra.launcher.partition == "cpu"
    else:
        assert launch["ray"]["remote"]["num_cpus"] == cores
        assert launch["ray"]["init"]["address"] is None
    assert get_class(launch["_target_"]) is not None  # the plugin's launcher class


def test_launcher_plugins_are_optional_extras():
    text = (ROOT / "pyproject.toml").read_text()
    for extra in ('study = ["hydra-joblib-launcher', 'slurm = ["hydra-submitit-launcher',
                  'ray = ["hydra-ray-launcher'):
        assert extra in text


# ----------------------------------------------------------------------------- scale

def test_scale_knob():
    assert (scaled(3000, 0.1), scaled(10000, 1.0), scaled(100, 0.001), scaled(7, 2)) == \
        (300, 10000, 1, 14)
    for bad in (0, -1.0, True, "0.1"):
        with pytest.raises(ValueError, match="scale must be"):
            scaled(100, bad)
    train = study.expand("study_train", [*BASE, "scale=0.1", "policy=sarl", "scenario=cc",
                                         "human_model=orca"])
    cfg = _config("study_train", train[0])
    assert (cfg.il.episodes, cfg.train.episodes, cfg.train.epsilon_decay,
            cfg.train.val_interval, cfg.train.val_episodes, cfg.final_eval_episodes) == \
        (300, 1000, 400, 100, 10, 10)
    # what the scale leaves alone
    assert (cfg.il.epochs, cfg.train.batches_per_episode, cfg.train.batch_size,
            cfg.train.capacity, cfg.train.target_update_interval) == (50, 100, 100, 100_000, 50)
    assert study.run_dir_of(cfg) == Path("runs/study/scale0.1/train/sarl_cc_orca_n5_s0")
    explicit = _config("study_train", [*train[0], "il.episodes=7"])
    assert explicit.il.episodes == 7  # an explicit value beats the scale
    test = study.expand("study_test_baselines", [*BASE, "scale=0.05"])
    cfg = _config("study_test_baselines", test[0])
    assert cfg.trials == 5 and str(study.run_dir_of(cfg)).startswith("results/study/scale0.05/")
    zero = _config("study_test_baselines", [*test[0], "scale=0"])
    with pytest.raises(Exception, match="scale must be"):
        _ = zero.trials


# ----------------------------------------------------------------------------- planning

def test_cover_is_exact():
    full = [[f"a={a}", f"b={b}", "+experiment=x"] for a, b in itertools.product("12", "xyz")]
    assert study.cover(full) == [["a=1,2", "b=x,y,z", "+experiment=x"]]
    holes = [j for j in full if j[:2] != ["a=2", "b=z"]]
    blocks = study.cover(holes)
    covered = {tuple(f"{k}={v}" for k, v in zip(["a", "b", "+experiment"], combo, strict=True))
               for box in blocks
               for combo in itertools.product(*[o.split("=", 1)[1].split(",") for o in box])}
    assert covered == {tuple(j) for j in holes} and len(blocks) == 2
    assert study.cover([]) == []
    with pytest.raises(ValueError, match="different keys"):
        study.cover([["a=1"], ["b=1"]])


def test_errors_are_clear(tmp_path, capsys):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        study.report(tmp_path / "missing")
    with pytest.raises(ValueError, match="no evaluate or train runs"):
        study.report(tmp_path)
    assert study.main(["run", "study_nope"]) == 2
    assert "unknown experiment" in capsys.readouterr().err
    assert study.main(["report", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


# ----------------------------------------------------------------------------- end to end

TINY_TRAIN = ["policy=sarl", "scenario=cc", "human_model=sfm", "policy.training_humans=2",
              "il.episodes=4", "il.epochs=1", "il.slots=4", "train.episodes=2",
              "train.batches_per_episode=2", "train.batch_size=16", "train.val_episodes=0",
              "final_eval_episodes=0", "train.collector=inline", "train.policy_lag=0",
              "tensorboard=false", "+env.time_limit=20", "hydra/launcher=basic"]


@pytest.mark.slow
def test_train_evaluate_report_end_to_end(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runs, results, out = tmp_path / "train", tmp_path / "results", tmp_path / "report"
    # train: one tiny run through the study's sweep; a second call finds it complete
    train = [*TINY_TRAIN, f"study.train_dir={runs}"]
    assert len(study.run("study_train", train)) == 1
    assert (runs / "sarl_cc_sfm_n2_s0/checkpoints/best.pt").exists()
    assert study.run("study_train", train) == []
    # the baselines, 2 x 2 settings, through the default (joblib) launcher
    launcher = ["hydra.launcher.n_jobs=1"] if JOBLIB else ["hydra/launcher=basic"]
    baselines = ["policy=bp,ssp", "scenario=cc", "human_model=sfm", "n_humans=2,4", "trials=2",
                 f"study.results_dir={results}", *launcher]
    assert len(study.run("study_test_baselines", baselines)) == 1
    # the trained policy, 2 densities; pt_sfm is not trained: left out, not failed
    trained = ["policy=sarl", "study.train_setting=cc_sfm,pt_sfm", "scenario=cc",
               "human_model=sfm", "n_humans=2,4", "trials=2", "policy.training_humans=2",
               f"study.train_dir={runs}", f"study.results_dir={results}",
               "hydra/launcher=basic"]
    commands = study.run("study_test_main", trained)
    assert len(commands) == 1 and "study.train_setting=cc_sfm" in commands[0]
    states = {j.run_dir.parent.name: j.status for j in study.plan("study_test_main", trained)}
    assert states == {"sarl_cc_sfm_n2_s0": "done", "sarl_pt_sfm_n2_s0": "no_checkpoint"}
    # an interrupted setting: only it is launched again
    broken = results / "ssp/cc_sfm_n4_noise0.0"
    (broken / "summary.json").unlink()
    lines = (broken / "episodes.csv").read_text().splitlines()
    (broken / "episodes.csv").write_text("\n".join(lines[:2]) + "\n")
    jobs = study.plan("study_test_baselines", baselines)
    assert sorted(j.status for j in jobs) == ["done", "done", "done", "partial"]
    again = study.run("study_test_baselines", baselines, dry_run=True)
    assert len(again) == 1
    assert {"policy=ssp", "n_humans=4"} <= set(again[0])
    # the report: one row per finished setting, figures that have data, notes for the rest
    report = study.report([results, runs], out)
    with report.table.open(newline="") as handle:
        table = list(csv.DictReader(handle))
    assert len(table) == 5
    assert {(r["policy"], r["n_humans"]) for r in table} == \
        {("bp", "2"), ("bp", "4"), ("ssp", "2"), ("sarl", "2"), ("sarl", "4")}
    sarl = [r for r in table if r["policy"] == "sarl"]
    assert all(r["train_scenario"] == "cc" and r["train_human_model"] == "sfm"
               and r["train_run"] == "sarl_cc_sfm_n2_s0" and r["complete"] == "True"
               for r in sarl)
    # the look-ahead as the summaries record it: the study's protocol for SARL, none for BP
    assert {r["look_ahead"] for r in sarl} == {"model"}
    assert {r["look_ahead"] for r in table if r["policy"] != "sarl"} == {""}
    assert all(json.loads((Path(r["run_dir"]) / "summary.json").read_text())["setting"]
               ["look_ahead"] == "model" for r in sarl)
    # each setting's measured time: every episode timed, in one segment of this test
    assert all(float(r["wall_s"]) > 0 and r["timed_episodes"] == r["episodes"]
               and r["started_utc"] <= r["finished_utc"] for r in table)
    for row in table:  # each setting's mean is its episodes' mean, by the study's rule
        with (Path(row["run_dir"]) / "episodes.csv").open(newline="") as handle:
            episodes = list(csv.DictReader(handle))
        success = [float(e["success"]) for e in episodes]
        times = [float(e["time_to_goal"]) for e in episodes if e["success"] == "1.0"]
        assert row["success_count"] == "2"
        assert float(row["success"]) == pytest.approx(sum(success) / 2)
        assert row["time_to_goal"] == "" if not times else \
            float(row["time_to_goal"]) == pytest.approx(sum(times) / len(times))
        assert int(row["time_to_goal_count"] or 0) == len(times)
    # every episode is archived for committing, one compressed file per run or baseline
    archives = sorted(p.name for p in (out / "episodes").iterdir())
    assert archives == ["bp.csv.gz", "sarl_cc_sfm_n2_s0.csv.gz", "ssp.csv.gz"]
    archived = study.read_episode_archives(out / "episodes")
    assert len(archived) == 10 and {e["trial"] for e in archived} == {0, 1}
    assert {e["run_dir"] for e in archived} == {r["run_dir"] for r in table}
    training = list(csv.DictReader(report.training_table.open(newline="")))
    assert [(r["policy"], r["episodes"]) for r in training] == [("sarl", "2")]
    names = {p.name for p in report.figures}
    assert {"policies_density.png", "baselines_vs_sarl.png", "baselines_vs_sarl_by_model.png",
            "density_cc_sfm.png", "training_scenarios.png", "training_cc.png"} <= names
    assert all(p.stat().st_size > 5000 for p in report.figures)
    assert any("noise" in n for n in report.notes) and any("unseen_rc" in n
                                                          for n in report.notes)
    assert not list(out.rglob("*.tmp"))  # written atomically
    findings = json.loads((out / "findings.json").read_text())
    assert [f["number"] for f in findings] == list(range(1, 13))
    text = report.findings.read_text()
    assert report.findings == out / "findings.md" and "| 12 |" in text
    assert "from 10 test episodes (the per-episode results in `episodes/`)" in text
    # the written report reads back: the same findings from its archived episodes
    again = study.report([out], tmp_path / "again", figures=False)
    assert again.findings.read_text() == text
    assert (tmp_path / "again" / "study_table.csv").read_text() == report.table.read_text()
    # a written report grows in place by new runs: its archives stay; a setting in both the
    # report and a run tree would count twice and is refused
    grown = tmp_path / "grown"
    study.report([results / "bp"], grown, figures=False)
    study.report([grown, results / "ssp"], grown, figures=False)
    assert sorted(p.name for p in (grown / "episodes").iterdir()) == ["bp.csv.gz", "ssp.csv.gz"]
    assert sorted((r["policy"], r["n_humans"]) for r in
                  study.read_table(grown / "study_table.csv")) == \
        [("bp", "2"), ("bp", "4"), ("ssp", "2")]  # ssp at 4 humans was interrupted above
    assert len(study.read_episode_archives(grown / "episodes")) == 6
    with pytest.raises(ValueError, match="both in a run tree and in a written report"):
        study.report([grown, results / "ssp"], grown, figures=False)
    # a run grows by a later block: its archive keeps the settings already written, whose
    # run directories are gone (a report committed from another worktree)
    bp_2, bp_4 = tmp_path / "gone/bp/cc_sfm_n2_noise0.0", results / "bp/cc_sfm_n4_noise0.0"
    shutil.copytree(results / "bp/cc_sfm_n2_noise0.0", bp_2)
    by_run = tmp_path / "by_run"
    study.report([bp_2], by_run, figures=False)
    shutil.rmtree(tmp_path / "gone")
    study.report([by_run, bp_4], by_run, figures=False)
    assert sorted((e["n_humans"], e["trial"]) for e in
                  study.read_episode_archives(by_run / "episodes")) == \
        [(2, 0), (2, 1), (4, 0), (4, 1)]
    # a rerun replaces the written setting, table row and episodes, only when asked to
    rerun = tmp_path / "rerun/bp/cc_sfm_n2_noise0.0"
    shutil.copytree(results / "bp/cc_sfm_n2_noise0.0", rerun)
    with pytest.raises(ValueError, match="--replace"):
        study.report([by_run, rerun.parent], by_run, figures=False)
    study.report([by_run, rerun.parent], by_run, figures=False, replace=True)
    episodes = study.read_episode_archives(by_run / "episodes")
    assert sorted((e["n_humans"], e["run_dir"]) for e in episodes) == \
        [(2, str(rerun)), (2, str(rerun)), (4, str(bp_4)), (4, str(bp_4))]
    assert sorted(r["run_dir"] for r in study.read_table(by_run / "study_table.csv")) == \
        sorted([str(rerun), str(bp_4)])
    # a written report whose archives lost a setting's episodes is refused
    table = (by_run / "study_table.csv").read_text()
    (by_run / "study_table.csv").write_text(table.replace(str(bp_4), str(tmp_path / "other")))
    with pytest.raises(ValueError, match=r"disagree with its episode archives.*other \(table 2, "
                                         r"archived 0\)"):
        study.report([by_run], tmp_path / "out2", figures=False)
    # touching the checkpoint changes nothing: its tests name it by content
    checkpoint = runs / "sarl_cc_sfm_n2_s0/checkpoints/best.pt"
    later = time.time() + 60
    os.utime(checkpoint, (later, later))
    assert {j.status for j in study.plan("study_test_main", trained)} == \
        {"done", "no_checkpoint"}
    # a retrained policy: its old tests hold another setting, neither resumed nor done
    from socialzoo.networks.checkpoint import load_checkpoint, save_checkpoint

    save_checkpoint(checkpoint, {**load_checkpoint(checkpoint), "episode": 12345})
    jobs = study.plan("study_test_main", trained)
    assert {j.status for j in jobs} == {"conflict", "no_checkpoint"}
    assert all("checkpoint_sha256" in j.detail for j in jobs if j.status == "conflict")
    assert study.run("study_test_main", trained, dry_run=True) == []


SPAWN_IN_LOKY_WORKER = """
import multiprocessing, time
import joblib.externals.loky.backend.context  # registers the "loky" start method
from socialzoo.experiments.study import SpawnableJobs

def child_exitcode():
    process = multiprocessing.get_context("spawn").Process(target=time.sleep, args=(0,))
    process.start()
    process.join(120)
    return process.exitcode

if __name__ == "__main__":
    multiprocessing.set_start_method("loky", force=True)  # as in a joblib worker
    before = child_exitcode()
    SpawnableJobs().on_job_start()
    print(before, multiprocessing.get_start_method(), child_exitcode())
"""


@pytest.mark.skipif(not JOBLIB, reason="hydra-joblib-launcher is not installed")
def test_jobs_in_joblib_workers_can_spawn_processes(tmp_path):
    script = tmp_path / "spawn.py"
    script.write_text(SPAWN_IN_LOKY_WORKER)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["1", "spawn", "0"]  # dies without the callback, not with it
    assert "cannot find context for 'loky'" in out.stderr


def _synthetic_study() -> list[dict]:
    """Episode rows of every kind the study's figures use (the main matrix at 3 densities,
    the others at 2; 1 trial each)."""
    from socialzoo.metrics import METRIC_NAMES

    rows = []

    def add(policy, ts, tm, scenario, model, n, noise=0.0):
        k = len(rows)
        row = {"policy": policy, "checkpoint": f"{policy}_{ts}_{tm}/best.pt" if ts else "",
               "train_scenario": ts, "train_human_model": tm, "scenario": scenario,
               "human_model": model, "n_humans": n, "noise": noise, "robot_visible": True,
               "trial": 0, "seed": 1000, "outcome": "success", "steps": 60,
               **{m: 0.5 + 0.01 * (k % 7) for m in METRIC_NAMES}}
        rows.append({**row, "success": 1.0, "collision": 0.0, "timeout": 0.0})

    for p, ts, tm, sc, m, n in itertools.product(("cadrl", "lstm_rl", "sarl"),
                                                 ("cc", "pt", "hs"), ("orca", "sfm", "hsfm"),
                                                 ("cc", "pt"), ("orca", "sfm", "hsfm"),
                                                 (5, 15, 25)):
        add(p, ts, tm, sc, m, n)
    for ts, tm, sc, n in itertools.product(("cc", "pt", "hs"), ("orca", "sfm", "hsfm"),
                                           ("pet", "rc", "cn", "ccso"), (5, 25)):
        add("sarl", ts, tm, sc, "hsfm", n)
    for tm, sc, noise in itertools.product(("orca", "sfm", "hsfm"), ("cc", "pt"), (0.0, 0.3)):
        add("sarl", "hs", tm, sc, "hsfm", 15, noise)
    for b, sc, m, n in itertools.product(study.BASELINES, ("cc", "pt"), ("orca", "sfm", "hsfm"),
                                         (5, 25)):
        add(b, "", "", sc, m, n)
    return rows


def test_every_figure_draws_from_a_full_study(tmp_path, monkeypatch):
    import matplotlib.figure
    import matplotlib.pyplot as plt

    drawn = []
    monkeypatch.setattr(matplotlib.figure.Figure, "tight_layout", lambda self, *a, **k: None)
    monkeypatch.setattr(study_figures._Figures, "save",
                        lambda self, fig, name: (drawn.append(name), plt.close(fig)))
    figures = study_figures._Figures(_synthetic_study(), tmp_path, pdf=False)
    figures.draw_all()
    assert figures.notes == []
    assert set(drawn) == {
        "policies_density", "training_scenarios", "training_models", "baselines_vs_sarl",
        "baselines_vs_sarl_by_model", "cross_scenario", "unseen_pet", "unseen_rc", "unseen_cn",
        "obstacles", "noise", "cross_model_normalised", "cross_model_boxes",
        *(f"density_{s}_{m}" for s in ("cc", "pt") for m in ("orca", "sfm", "hsfm"))}


def test_figures_comparing_groups_are_matched_as_the_findings_are(tmp_path, monkeypatch):
    """A training run only one group has (here SARL-PT-SFM beside SARL-*-HSFM) stays out of
    the by-training-scenario curves and the unseen-scenario curves, and the title says so;
    the full study (complete design) is drawn whole, without the note."""
    drawn = {}

    def curves(self, name, rows, x_key, x_label, title, min_x=1):
        drawn[name] = ({(r["train_scenario"], r["train_human_model"]) for r in rows}, title)

    monkeypatch.setattr(study_figures._Figures, "curves", curves)
    monkeypatch.setattr(study_figures._Figures, "cross_model", lambda *a, **k: None)
    monkeypatch.setattr(study_figures._Figures, "cross_model_boxes", lambda *a, **k: None)
    monkeypatch.setattr(study_figures._Figures, "panels_by_model", lambda *a, **k: None)
    full = _synthetic_study()
    study_figures._Figures(full, tmp_path, pdf=False).draw_all()
    assert "matched" not in drawn["training_scenarios"][1]
    assert len(drawn["training_scenarios"][0]) == 9
    sarl = [r for r in full if r["policy"] == "sarl"
            and (r["train_human_model"] == "hsfm" or (r["train_scenario"], r[
                "train_human_model"]) == ("pt", "sfm"))]
    drawn.clear()
    study_figures._Figures(sarl, tmp_path, pdf=False).draw_all()
    settings, title = drawn["training_scenarios"]
    assert settings == {("cc", "hsfm"), ("pt", "hsfm"), ("hs", "hsfm")}
    assert title == "SARL by training scenario (matched: trained in CC-HSFM, HS-HSFM, PT-HSFM)"
    assert drawn["unseen_pet"][0] == settings and "matched" in drawn["unseen_pet"][1]
    assert drawn["cross_scenario"][0] == {("cc", "hsfm"), ("pt", "hsfm")}


def test_cross_model_curves_are_normalised_by_the_training_model():
    def row(test, sc, success=1.0, n=5):
        return {"train_human_model": "orca", "human_model": test, "n_humans": n,
                "success": success, "space_compliance": sc}

    rows = [row("orca", 0.4), row("orca", 0.6), row("sfm", 0.75),
            row("sfm", 0.0, success=0.0),  # a failed episode: not in a success-only mean
            row("hsfm", 0.3), row("hsfm", 0.9, n=10)]  # no ORCA reference at 10 humans
    curves = study.cross_model_ratios(rows, ["space_compliance"])
    assert curves == {"space_compliance": {"ORCA-on-SFM": [(5, 1.5)],
                                           "ORCA-on-HSFM": [(5, pytest.approx(0.6))]}}
    assert study.cross_model_ratios(rows[:2], ["space_compliance"]) == {}


@pytest.mark.parametrize("policy", ["sarl", "cadrl", "lstm_rl_value", "lstm_rl", "bp"])
def test_value_policies_are_tested_with_the_crowds_model_as_the_reference(policy):
    """The reference's test runs scored the look-ahead with the humans' next state from the
    crowd's motion model (CrowdNav's query_env), so the study tests every value policy so;
    the others have no look-ahead and no predictor option."""
    cfg = hydra_configs._compose(study.primary_config("study_test_main"),
                                 ["+experiment=study_test_main", f"policy={policy}"])
    params = OmegaConf.to_container(cfg.policy.params, resolve=True)
    if policy in ("sarl", "cadrl", "lstm_rl_value"):
        assert params["predictor"] == "model"
    else:
        assert "predictor" not in params


def _setting_row(policy, train_run="", look_ahead="", commit=""):
    return {"policy": policy, "train_run": train_run, "look_ahead": look_ahead,
            "study_commit": commit}


def test_a_report_says_when_its_value_policies_were_tested_on_different_look_aheads():
    from socialzoo.experiments.study.report import _protocol_lines

    same = [_setting_row("sarl", "sarl_hs_hsfm_n5_s0", "model", "abc1234"),
            _setting_row("cadrl", "cadrl_hs_orca_n1_s0", "model", "abc1234"),
            _setting_row("bp")]
    assert _protocol_lines(same) == [
        "- The value policies' look-ahead (the humans' next state when an action is scored): "
        "the crowd's motion model (the reference's protocol) in 2 settings.",
        "- Test code (each block's `study_commit`, settings per commit): `abc1234` (2), "
        "not recorded (1)."]
    mixed = [*same, _setting_row("sarl", "sarl_hs_sfm_n5_s0", "constant_velocity"),
             _setting_row("cadrl", "cadrl_hs_sfm_n1_s0")]
    look_ahead = _protocol_lines(mixed)[0]
    assert "the crowd's motion model (the reference's protocol) in 2 settings " \
           "(cadrl_hs_orca_n1_s0, sarl_hs_hsfm_n5_s0)" in look_ahead
    assert "constant velocity from the observation in 1 settings (sarl_hs_sfm_n5_s0)" \
        in look_ahead
    assert look_ahead.endswith("not recorded in 1 settings (cadrl_hs_sfm_n1_s0).")
    assert _protocol_lines([_setting_row("bp"), _setting_row("lstm_rl", "lstm_rl_x")]) == []


def _episode(policy, trial, outcome="success", steps=80, **metrics):
    from socialzoo.metrics import METRIC_NAMES

    return {"run_dir": f"results/{policy}/cc", "policy": policy, "trial": trial,
            "outcome": outcome, "steps": steps,
            **{name: metrics.get(name, 1.0) for name in METRIC_NAMES}}


def test_compare_counts_changed_outcomes_and_the_largest_metric_difference(tmp_path):
    from socialzoo.experiments.study.compare import compare_episodes, compare_reports

    old = [_episode("bp", 0), _episode("bp", 1, time_to_goal=20.0),
           _episode("sarl", 0), _episode("sarl", 1), _episode("sarl", 2)]
    new = [_episode("bp", 0), _episode("bp", 1, time_to_goal=20.0 + 3e-12),
           _episode("sarl", 0, outcome="timeout"), _episode("sarl", 1, steps=81),
           _episode("sarl", 3)]
    rows = {r["policy"]: r for r in compare_episodes(old, new)}
    assert rows["bp"] == {"policy": "bp", "matched": 2, "only_old": 0, "only_new": 0,
                          "outcome_differs": 0,
                          "max_metric_difference": pytest.approx(3e-12, rel=1e-3)}
    assert (rows["sarl"]["matched"], rows["sarl"]["outcome_differs"], rows["sarl"]["only_old"],
            rows["sarl"]["only_new"]) == (2, 2, 1, 1)
    nan = float("nan")  # undefined in both (a time to goal of a failure) is equal; in one, not
    assert compare_episodes([_episode("bp", 0, time_to_goal=nan)],
                            [_episode("bp", 0, time_to_goal=nan)])[0][
        "max_metric_difference"] == 0.0
    assert compare_episodes([_episode("bp", 0, time_to_goal=nan)], [_episode("bp", 0)])[0][
        "max_metric_difference"] == float("inf")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no episode archives"):
        compare_reports(tmp_path / "empty", tmp_path / "empty")


def test_figures_draw_each_training_settings_first_run(tmp_path):
    def row(seed, policy="sarl"):
        run = f"{policy}_hs_hsfm_n5_s{seed}" if seed is not None else ""
        return {"policy": policy, "checkpoint": f"runs/train/{run}/checkpoints/best.pt"
                if run else "", "train_scenario": "hs" if run else "",
                "train_human_model": "hsfm" if run else ""}

    rows = [row(0), row(1), row(None, "orca"), row(2, "cadrl"), row(3, "cadrl")]
    kept = study_figures._Figures(rows, tmp_path, pdf=False).rows
    assert kept == [rows[0], rows[2], rows[3]]


def test_a_further_sarl_hs_seed_adds_the_seed_figure(tmp_path, monkeypatch):
    drawn = {}

    def curves(self, name, rows, x_key, x_label, title, min_x=1):
        drawn[name] = sorted({r["policy"] for r in rows})

    monkeypatch.setattr(study_figures._Figures, "curves", curves)
    monkeypatch.setattr(study_figures._Figures, "cross_model", lambda *a, **k: None)
    monkeypatch.setattr(study_figures._Figures, "cross_model_boxes", lambda *a, **k: None)
    monkeypatch.setattr(study_figures._Figures, "panels_by_model", lambda *a, **k: None)
    full = [dict(r, checkpoint=r["checkpoint"].replace("/best.pt", "_n5_s0/best.pt"))
            for r in _synthetic_study()]
    study_figures._Figures(full, tmp_path, pdf=False).draw_all()
    assert "training_model_seeds" not in drawn  # one run per training setting
    second = [dict(r, checkpoint=r["checkpoint"].replace("_s0/", "_s1/")) for r in full
              if r["policy"] == "sarl" and r["train_scenario"] == "hs"
              and r["train_human_model"] == "orca"]
    study_figures._Figures(full + second, tmp_path, pdf=False).draw_all()
    assert drawn["training_model_seeds"] == ["SARL-HS-HSFM s0", "SARL-HS-ORCA s0",
                                             "SARL-HS-ORCA s1", "SARL-HS-SFM s0"]


def test_run_summary_counts_training_settings_and_their_runs():
    from socialzoo.experiments.study.report import run_summary

    def test_row(run, setting=("sarl", "hs", "hsfm")):
        return {"checkpoint": f"runs/train/{run}/checkpoints/best.pt" if run else "",
                "policy": setting[0], "train_scenario": setting[1],
                "train_human_model": setting[2], "trials": 100, "complete": "True",
                "episodes": 100, "look_ahead": "", "study_commit": ""}

    one = [test_row("sarl_hs_hsfm_n5_s0"), test_row("cadrl_hs_hsfm_n1_s0", ("cadrl", "hs", "hsfm")),
           test_row("", ("orca", "", ""))]
    text = run_summary(one, [], [])
    assert "of 2 trained policies and 1 baselines (ORCA)" in text
    two = one + [test_row("sarl_hs_hsfm_n5_s1")]
    assert ("of 3 trained policies (2 training settings, 1 of them with more than one "
            "training run) and 1 baselines") in run_summary(two, [], [])


def test_a_training_rows_wall_time_sums_its_phases_not_the_steal_fraction():
    from socialzoo.experiments.study.tables import _train_row

    summary = {"policy": "sarl", "episodes": 10, "timings_s": {
        "il_train": 60.0, "rl_update": 500.0, "total_this_session": 400.0,
        "cpu_steal_fraction_this_session": 0.5}}
    assert _train_row(Path("run"), summary, {})["wall_s"] == 560.0


def test_a_test_row_names_the_training_run_in_either_checkpoint_layout(tmp_path):
    """``<run>/checkpoints/best.pt`` (a training run) and ``<run>/best.pt`` (a shipped
    policy) both name ``<run>``: the findings read the training seed from it."""
    from socialzoo.experiments.study import tables

    setting = {"policy": "sarl", "scenario": "cc", "human_model": "sfm", "n_humans": 5,
               "noise": 0.0, "robot_visible": True, "trials": 1}
    for checkpoint in ("runs/study/scale1.0/train/sarl_hs_hsfm_n5_s1/checkpoints/best.pt",
                       "checkpoints/study/sarl_hs_hsfm_n5_s1/best.pt"):
        row = tables._test_row(tmp_path, {"setting": {**setting, "checkpoint": checkpoint},
                                          "episodes": 1}, {}, [])
        assert row["train_run"] == "sarl_hs_hsfm_n5_s1"
    row = tables._test_row(tmp_path, {"setting": setting, "episodes": 1}, {}, [])
    assert row["train_run"] == ""
