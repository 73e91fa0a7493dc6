"""The forward precision option: float32 by default, bfloat16 only where it is native."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialzoo.envs import EnvConfig
from socialzoo.envs.parallel import SocialNavParallelEnv
from socialzoo.networks import precision
from socialzoo.networks.sarl import SARLValueNet
from socialzoo.policies import make_policy

CONFIG = EnvConfig(scenario="cc", human_model="sfm", n_humans=5, action_type="discrete")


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
