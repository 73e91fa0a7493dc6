"""The forward precision option: float32 by default, bfloat16 only where it is native."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from socialzoo.envs import EnvConfig
from socialzoo.envs.parallel import SocialNavParallelEnv
from socialzoo.networks import precision
from socialzoo.networks.sarl import SARLValueNet
from socialzoo.policies import make_policy

CONFIG = EnvConfig(scenario="cc", human_model="sfm", n_humans=5, action_type="discrete")
TRAIN_ENV = EnvConfig(scenario="hs", n_humans=2, action_type="discrete", reward_mode="lookahead")


def _policy(option: str | None = None):
    torch.manual_seed(0)
    options = {} if option is None else {"precision": option}
    return make_policy("sarl", network=SARLValueNet(), **options)


def test_names_are_checked_when_the_policy_is_built():
    assert _policy().precision == "float32"
    for bad in ("float16", "bf16", 32, None):
        with pytest.raises(ValueError, match=r"precision must be one of .*got"):
            make_policy("sarl", network=SARLValueNet(), precision=bad)


def test_bfloat16_is_refused_without_native_support(monkeypatch):
    monkeypatch.setattr(precision, "native_bfloat16", lambda device: False)
    policy = _policy("bfloat16")
    with pytest.raises(ValueError, match="needs native bfloat16 arithmetic, which cpu"):
        policy.reset(CONFIG)
    _policy("float32").reset(CONFIG)  # float32 needs nothing


def test_native_support_reading_is_a_boolean():
    assert isinstance(precision.native_bfloat16(torch.device("cpu")), bool)
    assert precision.native_bfloat16(torch.device("meta")) is False


def test_bfloat16_scores_close_to_float32(monkeypatch):
    monkeypatch.setattr(precision, "native_bfloat16", lambda device: True)
    env = SocialNavParallelEnv(config=CONFIG)
    observations, _ = env.reset(seed=3)
    fp32, bf16 = _policy(), _policy("bfloat16")
    fp32.reset(env.config)
    bf16.reset(env.config)
    a, b = (p.action_values(observations["robot"]) for p in (fp32, bf16))
    assert a.shape == b.shape == (81,)
    assert not np.array_equal(a, b)  # the products did run in bfloat16
    np.testing.assert_allclose(b, a, rtol=0.05, atol=0.02)


# -- the learner's batches ------------------------------------------------------------------

def _train_settings(**train):
    from socialzoo.rl.settings import RLSettings, TrainSettings

    return TrainSettings(policy="sarl", env=TRAIN_ENV,
                         train=RLSettings(**train))


def test_training_precision_is_checked_and_float32_keeps_the_old_identity(monkeypatch):
    base = _train_settings()
    base.validate()
    assert "train.precision" not in base.identity().fields  # runs before the option match
    monkeypatch.setattr(precision, "native_bfloat16", lambda device: True)
    bf16 = _train_settings(precision="bfloat16")
    bf16.validate()
    assert bf16.identity().fields["train.precision"] == "bfloat16"
    assert bf16.identity().hash != base.identity().hash  # never resumes a float32 run
    with pytest.raises(ValueError, match=r"precision must be one of .*got 'fp16'"):
        _train_settings(precision="fp16").validate()
    monkeypatch.setattr(precision, "native_bfloat16", lambda device: False)
    with pytest.raises(ValueError, match="needs native bfloat16 arithmetic"):
        bf16.validate()


def test_actor_critic_training_refuses_bfloat16(monkeypatch):
    from socialzoo.rl.settings import RLSettings, TrainSettings

    monkeypatch.setattr(precision, "native_bfloat16", lambda device: True)
    settings = TrainSettings(policy="lstm_rl", env=TRAIN_ENV,
                             train=RLSettings(precision="bfloat16"))
    with pytest.raises(ValueError, match="applies to the value learners"):
        settings.validate()


@pytest.mark.skipif(not precision.native_bfloat16(torch.device("cpu")),
                    reason="this CPU has no native bfloat16")
def test_bfloat16_batches_run_in_bfloat16_and_track_float32():
    from socialzoo.rl.loss import ValueLoss

    torch.manual_seed(0)
    states, targets = torch.randn(16, 3, 13), torch.randn(16, 1)
    grads = {}
    for name in ("float32", "bfloat16"):
        torch.manual_seed(1)
        net = SARLValueNet()
        loss = ValueLoss(net, 0.9, precision=name)
        assert (loss._fused is None) == (name == "bfloat16")
        value = loss.loss_and_grad(states, targets)
        assert value.dtype is torch.float32
        grads[name] = torch.cat([p.grad.flatten() for p in net.parameters()])
        assert all(p.dtype is torch.float32 for p in net.parameters())
    assert not torch.equal(grads["float32"], grads["bfloat16"])  # it did run in bfloat16
    cosine = torch.nn.functional.cosine_similarity(grads["float32"], grads["bfloat16"], dim=0)
    assert cosine > 0.99


def test_a_bfloat16_training_run_warns_that_it_failed_the_learning_check(tmp_path,
                                                                          monkeypatch):
    from socialzoo.rl.trainer import Trainer

    monkeypatch.setattr(precision, "native_bfloat16", lambda device: True)
    settings = _train_settings(precision="bfloat16", capacity=10)
    with pytest.warns(UserWarning, match="learned less than float32"):
        Trainer(settings, tmp_path / "bf16", progress=False, tensorboard=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Trainer(_train_settings(capacity=10), tmp_path / "fp32", progress=False,
                tensorboard=False)
