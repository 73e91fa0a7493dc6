"""The ``device`` option: checked before any work (a clear error for CUDA where there is
none, or a malformed value), honoured by the torchrl env, left out of run identities, and
end to end on the CPU in train.py and evaluate.py; checkpoints written on a GPU load here."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

import socialzoo  # noqa: F401  (registers the sz.* resolvers)
from socialzoo.envs import EnvConfig
from socialzoo.envs.torchrl_env import SocialNavBatchEnv
from socialzoo.networks.checkpoint import load_checkpoint, save_checkpoint
from socialzoo.utils.devices import OnDevice, cpu_copy, on_device, resolve_device
from socialzoo.utils.run_dirs import config_name_hash

ROOT = Path(__file__).resolve().parents[1]
SARL = ROOT / "checkpoints/sarl_hs_hsfm_n5_s0/best.pt"
NO_CUDA = pytest.mark.skipif(torch.cuda.is_available(), reason="CUDA is available here")
TINY_TRAIN = ["scenario=cc", "human_model=sfm", "n_humans=2", "il.episodes=2", "il.epochs=1",
              "il.slots=2", "train.episodes=2", "train.batches_per_episode=2",
              "train.batch_size=8", "train.val_episodes=1", "final_eval_episodes=1",
              "+env.time_limit=10.0", "progress=false", "tensorboard=false"]


def _run(script: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(ROOT / script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def _compose(name: str, *overrides: str):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        return compose(config_name=name, overrides=list(overrides))


# --------------------------------------------------------------------------- the option

def test_resolve_device_accepts_cpu_and_refuses_malformed_values():
    assert resolve_device("cpu") == torch.device("cpu")
    assert resolve_device(torch.device("cpu")) == torch.device("cpu")
    for bad in ("meta", "gpu", "cuda:x", "cuda:", "", "CPU ", "mps"):
        with pytest.raises(ValueError, match=f"got {bad!r}"):
            resolve_device(bad)
    for bad in (0, None, 1.5):
        with pytest.raises(ValueError, match="a string"):
            resolve_device(bad)
    with pytest.raises(ValueError, match=r"^train\.device must be"):
        resolve_device("tpu", "train.device")


@NO_CUDA
def test_cuda_where_there_is_none_is_a_clear_error():
    for value in ("cuda", "cuda:0", "cuda:3"):
        with pytest.raises(ValueError, match=rf"device={value!r} asks for CUDA, but "
                                             r"torch\.cuda\.is_available\(\) is False"):
            resolve_device(value)


def test_devices_leave_run_identities_alone():
    from socialzoo.rl.human_trainer import HumanTrainSettings
    from socialzoo.rl.trainer import TrainSettings

    assert TrainSettings(device="cuda").identity() == TrainSettings().identity()
    env = EnvConfig(n_humans=2, robot=False)
    assert HumanTrainSettings(env=env, device="cuda:1").identity().hash == \
        HumanTrainSettings(env=env).identity().hash
    for kind, name, extra in (("train", "train", ()), ("evaluate", "evaluate", ()),
                              ("learned_humans", "train", ("+experiment=learned_humans",))):
        assert config_name_hash(kind, _root_=_compose(name, *extra, "device=cuda")) == \
            config_name_hash(kind, _root_=_compose(name, *extra))


def test_settings_check_the_device_before_any_work():
    from socialzoo.rl.human_trainer import HumanTrainSettings, settings_from_config
    from socialzoo.rl.trainer import TrainSettings

    with pytest.raises(ValueError, match="got 'meta'"):
        TrainSettings(device="meta").validate()
    with pytest.raises(ValueError, match="got 'meta'"):
        HumanTrainSettings(env=EnvConfig(n_humans=2, robot=False), device="meta").validate()
    with pytest.raises(ValueError, match=r"top-level device="):
        settings_from_config(_compose("train", "+experiment=learned_humans",
                                      "+mappo.device=cpu"))
    assert settings_from_config(_compose("train", "+experiment=learned_humans")).device == "cpu"


# --------------------------------------------------------------------------- torchrl env

def test_torchrl_env_hands_out_tensors_on_its_device():
    from torchrl.envs.utils import check_env_specs

    config = EnvConfig(scenario="cc", human_model="sfm", n_humans=2)
    env = SocialNavBatchEnv(config, batch_size=2, seed=5, device="cpu")
    assert env.device == torch.device("cpu")
    check_env_specs(env)
    env.set_seed(5)
    rollout = env.rollout(4)
    assert rollout.device == torch.device("cpu")
    assert all(v.device.type == "cpu" for v in rollout.values(True, True))
    default = SocialNavBatchEnv(config, batch_size=2, seed=5)
    default.set_seed(5)
    torch.manual_seed(0)
    a = default.rollout(4, break_when_any_done=False)
    torch.manual_seed(0)
    env.set_seed(5)
    b = env.rollout(4, break_when_any_done=False)
    assert (a == b).all()  # the same transitions: cpu is the default
    kw = SocialNavBatchEnv(batch_size=1, device="cpu", scenario="cc", n_humans=1)
    assert kw.config.n_humans == 1 and kw.device.type == "cpu"


def test_torchrl_env_refuses_a_bad_device_clearly():
    config = EnvConfig(n_humans=1)
    with pytest.raises(ValueError, match="device must be one of .* got 'meta'"):
        SocialNavBatchEnv(config, batch_size=1, device="meta")
    with pytest.raises(ValueError, match="got 'gpu'"):
        SocialNavBatchEnv(batch_size=1, device="gpu", n_humans=1)  # with keyword options
    with pytest.raises(ValueError, match=r"not both \(got an EnvConfig and \['n_humans'\]\)"):
        SocialNavBatchEnv(config, n_humans=2)


@NO_CUDA
def test_torchrl_env_refuses_cuda_where_there_is_none():
    with pytest.raises(ValueError, match="torch.cuda.is_available"):
        SocialNavBatchEnv(EnvConfig(n_humans=1), batch_size=1, device="cuda")


# --------------------------------------------------------------------------- networks

def test_on_device_passes_methods_through_and_returns_cpu_tensors():
    from socialzoo.networks.sarl import SARLValueNet

    torch.manual_seed(0)
    net = SARLValueNet().eval()
    assert on_device(net, "cpu") is net  # nothing in the way on the CPU
    wrapped = OnDevice(net, torch.device("cpu"))
    states = torch.randn(3, 4, 13)
    assert torch.equal(wrapped(states), net(states))
    assert torch.equal(wrapped.attention_weights(states), net.attention_weights(states))
    assert wrapped.embed_dim == net.embed_dim  # plain attributes too
    assert list(wrapped.parameters())  # and the parameters
    with pytest.raises(AttributeError):
        wrapped.no_such_method  # noqa: B018
    with pytest.raises(ValueError, match="got 'meta'"):
        on_device(net, "meta")


def test_cpu_copy_shares_no_memory():
    weights = {"a": torch.ones(3), "b": [torch.zeros(2), 1], "c": (torch.ones(1),)}
    copied = cpu_copy(weights)
    copied["a"].add_(1.0)
    copied["b"][0].add_(1.0)
    assert torch.equal(weights["a"], torch.ones(3)) and torch.equal(weights["b"][0],
                                                                    torch.zeros(2))
    assert copied["b"][1] == 1 and isinstance(copied["c"], tuple)


def test_a_checkpoint_written_on_a_gpu_loads_on_the_cpu(tmp_path, monkeypatch):
    """Storages tagged "cuda:0" (as a GPU run writes them) load with map_location."""
    import torch.serialization as serialization

    from socialzoo.networks.sarl import SARLValueNet
    from socialzoo.policies import make_policy

    def cuda_tag(storage):
        return "cuda:0"

    registry = [(0, cuda_tag, lambda storage, location: None),
                *serialization._package_registry]
    monkeypatch.setattr(serialization, "_package_registry", registry)
    path = tmp_path / "gpu.pt"
    save_checkpoint(path, {"policy": "sarl", "network": {"kind": "sarl", "dims": {}},
                           "weights": SARLValueNet().state_dict(), "episode": 0})
    monkeypatch.undo()
    if not torch.cuda.is_available():  # the file really names the GPU
        with pytest.raises(RuntimeError, match="CUDA"):
            torch.load(path, weights_only=True)
    data = load_checkpoint(path)
    assert all(t.device.type == "cpu" for t in data["weights"].values())
    policy = make_policy("sarl", checkpoint=str(path))
    policy.reset(EnvConfig(n_humans=2, action_type="discrete"))


# --------------------------------------------------------------------------- end to end

@pytest.mark.slow
def test_train_cli_on_the_cpu_and_cuda_refused(tmp_path):
    run = tmp_path / "run"
    out = _run("train.py", [*TINY_TRAIN, "device=cpu", "train.collector=inline",
                            "train.policy_lag=0", f"hydra.run.dir={run}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads((run / "summary.json").read_text())["episodes"] == 2
    last = load_checkpoint(run / "checkpoints/last.pt")
    assert all(t.device.type == "cpu" for t in last["weights"].values())
    assert last["config"]["device"] == "cpu"
    ac = tmp_path / "ac"  # the actor-critic learner
    out = _run("train.py", [*TINY_TRAIN, "policy=lstm_rl", "device=cpu", "ac.episodes_per_batch=2",
                            f"hydra.run.dir={ac}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    if not torch.cuda.is_available():
        out = _run("train.py", [*TINY_TRAIN, "device=cuda", f"hydra.run.dir={tmp_path / 'gpu'}"],
                   tmp_path)
        assert out.returncode != 0
        assert "device='cuda' asks for CUDA, but torch.cuda.is_available() is False" in out.stderr
        assert not (tmp_path / "gpu/checkpoints").exists()  # refused before any work
    out = _run("train.py", [*TINY_TRAIN, "+device=cuda", f"hydra.run.dir={tmp_path / 'plus'}"],
               tmp_path)
    assert out.returncode != 0  # no longer accepted and ignored
    assert "'device'" in out.stderr


@pytest.mark.slow
def test_learned_humans_cli_on_the_cpu(tmp_path):
    run = tmp_path / "crowd"
    out = _run("train.py", ["+experiment=learned_humans", "device=cpu", "n_humans=2",
                            "mappo.iterations=1", "mappo.n_envs=2", "mappo.steps_per_batch=8",
                            "mappo.minibatch_size=8", "mappo.epochs=1", "mappo.eval_episodes=1",
                            "mappo.hidden=[16]", "env.time_limit=5.0", "progress=false",
                            f"hydra.run.dir={run}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads((run / "summary.json").read_text())["iterations"] == 1
    if not torch.cuda.is_available():
        out = _run("train.py", ["+experiment=learned_humans", "device=cuda",
                                f"hydra.run.dir={tmp_path / 'gpu'}"], tmp_path)
        assert out.returncode != 0 and "torch.cuda.is_available() is False" in out.stderr


@pytest.mark.slow
def test_evaluate_cli_on_the_cpu_and_cuda_refused(tmp_path):
    base = ["policy=sarl", f"checkpoint={SARL}", "scenario=cc", "n_humans=2", "trials=2",
            "workers=1", "+env.time_limit=10.0", "progress=false"]
    cpu = tmp_path / "cpu"
    out = _run("evaluate.py", [*base, "device=cpu", f"hydra.run.dir={cpu}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    default = tmp_path / "default"
    out = _run("evaluate.py", [*base, f"hydra.run.dir={default}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert (cpu / "episodes.csv").read_text() == (default / "episodes.csv").read_text()
    assert json.loads((cpu / "identity.json").read_text())["hash"] == \
        json.loads((default / "identity.json").read_text())["hash"]
    if not torch.cuda.is_available():
        gpu = tmp_path / "gpu"
        out = _run("evaluate.py", [*base, "device=cuda", f"hydra.run.dir={gpu}"], tmp_path)
        assert out.returncode != 0
        assert "device='cuda' asks for CUDA, but torch.cuda.is_available() is False" in out.stderr
        assert not (gpu / "episodes.csv").exists() and not (gpu / "identity.json").exists()
