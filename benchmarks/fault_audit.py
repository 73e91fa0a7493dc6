"""Fault audit of the run tools: bad inputs (clear errors?) and kill -9 faults (clean resumes?).

Part 1 tries every bad input below (config options of ``evaluate.py`` / ``train.py`` / the
learned-crowd trainer as Hydra overrides, env and simulator calls, damaged files, a busy or
foreign run directory) and counts those refused with a *clear error*: a ``ValueError``,
``FileNotFoundError`` or run-directory error (or Hydra's own override error) whose message
names the bad option or value, raised before any result is written. Anything else (an
accepted input, another exception, a message naming neither) counts as unclear.

Part 2 kills ``evaluate.py`` (2 workers, and in lockstep: ``batch_size=4``) and ``train.py``
runs with SIGKILL at moments spread over each kind's measured duration, reruns the same
command until it completes, and counts the resumes whose results equal those of
an uninterrupted run (evaluate: ``episodes.csv`` byte-identical; train: every column of
``episodes.csv`` but the wall clock, and ``validation.csv``) and whose ``summary.json``
agrees with its directory (:func:`socialzoo.experiments.study.summary_problems`).

    python benchmarks/fault_audit.py [--kills 12] [--out benchmarks/results/fault_audit.json]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "checkpoints/study_scale0.05/sarl_cc_hsfm_n5_s0/best.pt"
EVAL_BASE = ["scenario=cc", "human_model=sfm", "n_humans=2", "trials=1", "workers=1",
             "progress=false", "+env.time_limit=5.0"]
TRAIN_BASE = ["scenario=cc", "human_model=sfm", "n_humans=2", "il.episodes=2", "il.epochs=1",
              "il.slots=2", "train.episodes=2", "train.batches_per_episode=2",
              "train.batch_size=8", "train.val_interval=1", "train.val_episodes=1",
              "final_eval_episodes=1", "train.collector=inline", "train.policy_lag=0",
              "+env.time_limit=6.0", "progress=false", "tensorboard=false"]
#: Hydra's own errors that name the bad override (and list the valid choices).
HYDRA_CLEAR = ("ConfigCompositionException", "OverrideParseException", "ConfigKeyError",
               "MissingConfigException")

EVAL_BAD = [
    "robot_visible=off", "robot_visible=no", "robot_visible=yes", "robot_visible=1",
    "robot_visible=abc", "workers=abc", "workers=0", "workers=-2", "workers=1.5",
    "seed_offset=abc", "seed_offset=-1", "seed_offset=1.5", "trials=-1", "trials=abc",
    "trials=2.5", "noise=-0.1", "noise=abc", "noise=nan", "n_humans=-1", "n_humans=abc",
    "n_humans=2.5", "policy=nope", "scenario=mall", "human_model=magic",
    "save_episodes=-1", "save_episodes=abc", "progress=maybe", "+env.time_limit=-1",
    "+env.time_limit=abc", "+env.human_dt=0", "+env.robot_step=0.255", "+env.bogus=1",
    "+env.action_type=teleport", "+env.obs_dtype=float16", "+env.randomize_attributes=yes",
    "+env.robot_kinematics=car", "+env.robot_v_max=0", "+env.gamma=2",
    "+env.discomfort_dist=-1", "+env.human_policy=learned", "+env.external_humans=[human_9]",
    "+env.reward_mode=later", "+env.robot=maybe", "+env.human_model=[orca,sfm,hsfm]",
    "scenario=pt n_humans=100", "scenario=cc n_humans=50", "scenario=rc n_humans=100",
    "scenario=hs n_humans=100", "policy=sarl", "policy=sarl checkpoint=MISSING",
    "policy=sarl checkpoint=DIRECTORY", "policy=sarl checkpoint=JUNK",
    "policy=sarl checkpoint=DAMAGED", "policy=sarl checkpoint=NAN",
    "policy=sarl checkpoint=NOWEIGHTS", "policy=cadrl checkpoint=SHIPPED",
    "policy=bp checkpoint=SHIPPED +env.action_type=discrete",
]
TRAIN_BAD = [
    "seed=1.5", "seed=-1", "seed=abc", "train.episodes=abc", "train.episodes=-1",
    "train.episodes=2.5", "train.lr=nan", "train.lr=0", "train.lr=-1", "train.lr=abc",
    "train.momentum=5", "train.momentum=-0.1", "train.val_episodes=-1",
    "train.epsilon_decay=0", "train.epsilon_start=2", "train.epsilon_end=-1",
    "final_eval_episodes=-3", "final_eval_episodes=abc", "il.episodes=-1", "il.epochs=-1",
    "il.lr=abc", "il.lr=inf", "il.momentum=1.5", "il.batch_size=0", "il.safety_space=-1",
    "il.demonstrator=teacher", "il.checkpoint=MISSING", "il.checkpoint=DIRECTORY",
    "il.checkpoint=DAMAGED", "train.targets=later", "train.predictor=oracle",
    "train.collector=cloud", "train.policy_lag=2", "train.batch_size=0",
    "train.batches_per_episode=0", "train.capacity=0", "train.target_update_interval=0",
    "train.val_interval=0", "train.checkpoint_interval=0", "train.threads=0",
    "+train.bogus=1", "+il.bogus=1", "resume=maybe", "resume=1", "progress=no",
    "tensorboard=off", "env.reward_mode=substeps", "env.action_type=continuous",
    "env.robot_visible=no", "env.robot_visible=off", "env.human_dt=0", "policy=bp",
    "policy=cadrl n_humans=3", "n_humans=0", "scenario=pt n_humans=100",
    "scenario=cc n_humans=50", "policy=lstm_rl ac.lr=-1", "policy=lstm_rl ac.epochs=0",
    "policy=lstm_rl ac.clip_epsilon=2", "policy=lstm_rl ac.normalize_advantage=maybe",
]
HUMANS_BAD = [
    "mappo.lr=nan", "mappo.lr=0", "mappo.n_envs=0", "mappo.n_envs=abc", "mappo.critic=coma",
    "mappo.gamma=2", "mappo.iterations=abc", "mappo.iterations=1.5", "mappo.epochs=0",
    "mappo.eval_episodes=-1", "mappo.robot_policy=orca", "mappo.threads=0", "seed=-1",
    "seed=2.5", "env.robot=maybe", "env.robot=true", "+mappo.bogus=1", "n_humans=0",
    "mappo.hidden=abc", "resume=yes",
]


def _files(tmp: Path) -> dict[str, str]:
    """The damaged / odd files the bad inputs name."""
    import torch

    from socialzoo.networks.checkpoint import load_checkpoint, save_checkpoint

    data = bytearray(SHIPPED.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 64] = bytes(b ^ 0x5A for b in data[mid:mid + 64])
    (tmp / "damaged.pt").write_bytes(bytes(data))
    (tmp / "junk.pt").write_text("not a checkpoint")
    payload = {k: v for k, v in load_checkpoint(SHIPPED).items()
               if k not in ("format", "format_version", "observation_layout")}
    name = next(iter(payload["weights"]))
    save_checkpoint(tmp / "nan.pt", {**payload, "weights": {
        **payload["weights"], name: torch.full_like(payload["weights"][name], float("nan"))}})
    save_checkpoint(tmp / "noweights.pt", {**payload, "weights": {}})
    (tmp / "adir").mkdir(exist_ok=True)
    return {"MISSING": str(tmp / "missing.pt"), "DIRECTORY": str(tmp / "adir"),
            "JUNK": str(tmp / "junk.pt"), "DAMAGED": str(tmp / "damaged.pt"),
            "NAN": str(tmp / "nan.pt"), "NOWEIGHTS": str(tmp / "noweights.pt"),
            "SHIPPED": str(SHIPPED)}


def _names_it(message: str, override: str, files: dict[str, str]) -> bool:
    """Whether an error message names the bad option or value of ``override``."""
    text = message.lower()
    for part in override.split():
        key, _, value = part.lstrip("+").partition("=")
        value = files.get(value, value)
        words = {key.lower(), key.split(".")[-1].lower(), value.lower(),
                 Path(value).name.lower()} - {""}
        if any(w in text for w in words):
            return True
    return False


def _try(label: str, fn: Callable[[], object], names: Callable[[str], bool],
         run_dir: Path | None = None) -> dict:
    t0 = time.perf_counter()
    try:
        fn()
    except Exception as exc:  # noqa: BLE001 - classifying every failure is the point
        from socialzoo.utils.run_dirs import RunLocked

        kind = type(exc).__name__
        message = str(exc)
        wrote = run_dir is not None and (run_dir / "episodes.csv").exists()
        expected = isinstance(exc, ValueError | FileNotFoundError | RunLocked) \
            or kind in HYDRA_CLEAR
        clear = expected and names(message) and not wrote
        return {"input": label, "clear": clear, "error": kind, "message": message[:300],
                "s": round(time.perf_counter() - t0, 2)}
    return {"input": label, "clear": False, "error": None, "message": "accepted",
            "s": round(time.perf_counter() - t0, 2)}


def bad_inputs(tmp: Path) -> list[dict]:
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    import socialzoo
    from socialzoo.experiments.evaluation import evaluate, read_episodes, setting_from_config
    from socialzoo.rl.ac_trainer import ActorCriticTrainer
    from socialzoo.rl.human_trainer import HumanTrainer
    from socialzoo.rl.human_trainer import settings_from_config as humans_from
    from socialzoo.rl.trainer import ACTOR_CRITIC, Trainer, settings_from_config
    from socialzoo.sim import rollout
    from socialzoo.utils.run_dirs import run_lock

    files = _files(tmp)
    results = []

    def composed(name: str, overrides: list[str]):
        with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
            return compose(config_name=name, overrides=overrides)

    def substitute(line: str) -> list[str]:
        return [p if "=" not in p else p.split("=")[0] + "=" + files.get(p.split("=", 1)[1],
                                                                         p.split("=", 1)[1])
                for p in line.split()]

    for i, line in enumerate(EVAL_BAD):
        run_dir = tmp / f"eval_{i}"

        def attempt(line=line, run_dir=run_dir):
            cfg = composed("evaluate", [*EVAL_BASE, *substitute(line)])
            evaluate(setting_from_config(cfg), run_dir, workers=cfg.workers,
                     save_episodes=cfg.save_episodes, progress=cfg.progress,
                     config=OmegaConf.to_container(cfg, resolve=True))

        results.append(_try(f"evaluate.py {line}", attempt,
                            lambda m, line=line: _names_it(m, line, files), run_dir))
    for i, line in enumerate(TRAIN_BAD):
        run_dir = tmp / f"train_{i}"

        def attempt(line=line, run_dir=run_dir):
            from socialzoo.envs.config import strict_bool

            cfg = composed("train", [*TRAIN_BASE, *substitute(line)])
            for name in ("resume", "progress", "tensorboard"):
                strict_bool(name, cfg.get(name))
            settings = settings_from_config(cfg)
            cls = ActorCriticTrainer if settings.policy in ACTOR_CRITIC else Trainer
            trainer = cls(settings, run_dir, config=OmegaConf.to_container(cfg, resolve=True),
                          progress=False, tensorboard=False)
            trainer._check_crowds()  # what run() does first; the run itself is not wanted

        results.append(_try(f"train.py {line}", attempt,
                            lambda m, line=line: _names_it(m, line, files), run_dir))
    for i, line in enumerate(HUMANS_BAD):
        def attempt(line=line, i=i):
            from socialzoo.envs.config import strict_bool

            cfg = composed("train", ["+experiment=learned_humans", "mappo.iterations=1",
                                     *line.split()])
            strict_bool("resume", cfg.resume)
            HumanTrainer(humans_from(cfg), tmp / f"humans_{i}")

        results.append(_try(f"train.py +experiment=learned_humans {line}", attempt,
                            lambda m, line=line: _names_it(m, line, files)))

    # env, simulator and file inputs
    def env_step(action):
        env = socialzoo.parallel_env(n_humans=1)
        env.reset(seed=0)
        env.step({"robot": action})

    def env_reset(seed):
        socialzoo.parallel_env(n_humans=1).reset(seed=seed)

    init = {"position": np.array([[0.16, -0.40]]), "velocity": np.zeros((1, 2)),
            "goal": np.array([[5.0, 0.0]]), "radius": np.full(1, 0.3), "v_max": np.ones(1)}
    inside = [{"type": "circle", "center": (0.18, -0.40), "radius": 1.2}]
    api = [
        ("parallel_env(robot_visible='no')", lambda: socialzoo.parallel_env(robot_visible="no"),
         "robot_visible"),
        ("parallel_env(robot_visible='off')",
         lambda: socialzoo.parallel_env(robot_visible="off"), "robot_visible"),
        ("parallel_env(randomize_attributes=1)",
         lambda: socialzoo.parallel_env(randomize_attributes=1), "randomize_attributes"),
        ("parallel_env(n_humans=-1)", lambda: socialzoo.parallel_env(n_humans=-1), "n_humans"),
        ("reset(seed=True)", lambda: env_reset(True), "seed"),
        ("reset(seed=-1)", lambda: env_reset(-1), "seed"),
        ("reset(seed=1.5)", lambda: env_reset(1.5), "seed"),
        ("reset(seed='abc')", lambda: env_reset("abc"), "seed"),
        ("step([nan, 0])", lambda: env_step(np.array([np.nan, 0.0])), "nan"),
        ("step([1+1j, 0])", lambda: env_step(np.array([1 + 1j, 0])), "complex"),
        ("step(shape (3,))", lambda: env_step(np.zeros(3)), "shape"),
        ("step('abc')", lambda: env_step("abc"), "abc"),
        ("rollout hsfm inside an obstacle", lambda: rollout("hsfm", init, 10, obstacles=inside),
         "obstacle"),
        ("rollout sfm inside an obstacle", lambda: rollout("sfm", init, 10, obstacles=inside),
         "obstacle"),
        ("rollout steps=-1", lambda: rollout("sfm", init, -1), "steps"),
        ("rollout dt=0", lambda: rollout("sfm", init, 1, dt=0), "dt"),
        ("rollout model=magic", lambda: rollout("magic", init, 1), "magic"),
    ]
    for label, fn, word in api:
        results.append(_try(label, fn, lambda m, word=word: word in m.lower()))

    # run directories: truncated table, another setting, a busy directory, overwriting
    run = tmp / "run"
    cfg = composed("evaluate", EVAL_BASE)
    config = OmegaConf.to_container(cfg, resolve=True)
    evaluate(setting_from_config(cfg), run, progress=False, config=config)
    text = (run / "episodes.csv").read_text()
    (tmp / "trunc.csv").write_text(text[:len(text) - 30])
    results.append(_try("read truncated episodes.csv", lambda: read_episodes(tmp / "trunc.csv"),
                        lambda m: "trunc.csv" in m and "line" in m))
    for line in ("policy=ssp", "seed_offset=7", "robot_visible=false", "+env.noise=0.2",
                 "human_model=orca", "n_humans=3", f"policy=sarl checkpoint={SHIPPED}"):
        def other(line=line):
            c = composed("evaluate", [*EVAL_BASE, *line.split()])
            evaluate(setting_from_config(c), run, progress=False,
                     config=OmegaConf.to_container(c, resolve=True))

        results.append(_try(f"evaluate.py {line} into a directory of another setting", other,
                            lambda m: "differ" in m))
    with run_lock(run):
        results.append(_try("evaluate.py into a directory another process writes",
                            lambda: evaluate(setting_from_config(cfg), run, progress=False),
                            lambda m: "PID" in m))
    return results


# ------------------------------------------------------------------------------ kill -9


def _script(name: str, args: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HYDRA_FULL_ERROR": "1"}
    return subprocess.Popen([sys.executable, str(ROOT / name), *args], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _complete(name: str, args: list[str], cwd: Path) -> None:
    proc = _script(name, args, cwd)
    _, err = proc.communicate(timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"{name} {' '.join(args)} failed: {err[-2000:]}")


def _table(path: Path, drop: tuple[str, ...] = ()) -> list[dict]:
    with path.open(newline="") as handle:
        return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(handle)]


def kill_faults(tmp: Path, kills: int) -> list[dict]:
    """Kill -9 ``kills`` runs, cycling over evaluate (2 workers), evaluate in lockstep
    (``batch_size=4``: its rows must equal the serial reference's) and train; each kill
    falls at a fraction of the kind's measured uninterrupted duration spread evenly over
    (0.05, 0.95), so the faults hit start-up, the work and the writing of results."""
    from socialzoo.experiments.study import _load_yaml, _read_json, summary_problems

    eval_args = ["policy=ssp", "scenario=cc", "human_model=sfm", "n_humans=3", "trials=12",
                 "progress=false"]
    train_args = [*TRAIN_BASE, "train.episodes=6", "train.val_interval=3",
                  "train.checkpoint_interval=1"]
    kinds = {"evaluate": ("evaluate.py", [*eval_args, "workers=2"]),
             "evaluate_lockstep": ("evaluate.py", [*eval_args, "workers=1", "batch_size=4"]),
             "train": ("train.py", [*train_args, "resume=true"])}
    reference = {"evaluate": tmp / "ref_eval", "train": tmp / "ref_train"}
    duration = {}
    for kind, (name, args) in kinds.items():
        began = time.perf_counter()
        if kind in reference:
            _complete(name, [*args, f"hydra.run.dir={reference[kind]}"], tmp)
        else:
            _complete(name, [*args, f"hydra.run.dir={tmp / 'ref_lockstep'}"], tmp)
        duration[kind] = time.perf_counter() - began
    order = list(kinds)
    per_kind = {kind: max(1, len(range(i, kills, len(order)))) for i, kind in enumerate(order)}
    results = []
    for k in range(kills):
        kind = order[k % len(order)]
        name, args = kinds[kind]
        run = tmp / f"killed_{k}"
        args = [*args, f"hydra.run.dir={run}"]
        j, m = k // len(order), per_kind[kind]
        delay = duration[kind] * (0.05 + 0.9 * (j / (m - 1) if m > 1 else 0.5))
        proc = _script(name, args, tmp)
        time.sleep(delay)
        killed = proc.poll() is None
        if killed:
            os.killpg(proc.pid, signal.SIGKILL)  # the script and its workers, at once
        proc.wait()
        try:
            _complete(name, args, tmp)
            if kind.startswith("evaluate"):
                same = (run / "episodes.csv").read_bytes() == \
                    (reference["evaluate"] / "episodes.csv").read_bytes()
            else:
                same = _table(run / "episodes.csv", ("wall_s",)) == \
                    _table(reference[kind] / "episodes.csv", ("wall_s",)) and \
                    _table(run / "validation.csv") == _table(reference[kind] / "validation.csv")
            problems = summary_problems(run, _read_json(run / "summary.json") or {},
                                        _load_yaml(run / "config.yaml"))
            clean = same and not problems
            detail = "; ".join(problems) or ("" if same else "results differ")
        except Exception as exc:  # noqa: BLE001
            clean, detail = False, f"{type(exc).__name__}: {exc}"[:300]
        results.append({"kind": kind, "delay_s": round(delay, 2), "killed": killed,
                        "clean": clean, "detail": detail})
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kills", type=int, default=12, help="kill -9 faults (0: none)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/fault_audit.json"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="fault_audit_") as tmp:
        t0 = time.perf_counter()
        inputs = bad_inputs(Path(tmp))
        t1 = time.perf_counter()
        faults = kill_faults(Path(tmp), args.kills) if args.kills else []
        t2 = time.perf_counter()
    report = {
        "bad_inputs": {"tried": len(inputs), "clear_errors": sum(r["clear"] for r in inputs),
                       "wall_s": round(t1 - t0, 1), "cases": inputs},
        "kill_faults": {"tried": len(faults), "killed": sum(r["killed"] for r in faults),
                        "clean_resumes": sum(r["clean"] for r in faults),
                        "wall_s": round(t2 - t1, 1), "cases": faults},
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    from socialzoo.utils.io import atomic_write_text

    atomic_write_text(out, json.dumps(report, indent=2))
    print(f"bad inputs: {report['bad_inputs']['tried']} tried, "
          f"{report['bad_inputs']['clear_errors']} clear errors")
    for r in inputs:
        if not r["clear"]:
            print(f"  unclear: {r['input']}: {r['error']}: {r['message'][:160]}")
    print(f"kill -9 faults: {report['kill_faults']['tried']} tried "
          f"({report['kill_faults']['killed']} killed mid-run), "
          f"{report['kill_faults']['clean_resumes']} clean resumes")
    for r in faults:
        if not r["clean"]:
            print(f"  not clean: {r}")
    print(out)


if __name__ == "__main__":
    main()
