"""Every trainer's settings live in rl.settings; the actor-critic and the learned crowd
share PPO's settings and its checks, each naming its own config section."""

from __future__ import annotations

import pytest

from socialzoo.envs import EnvConfig
from socialzoo.rl.settings import ActorCriticSettings, HumanTrainSettings, PPOSettings


def _crowd(**options) -> HumanTrainSettings:
    return HumanTrainSettings(env=EnvConfig(n_humans=2, robot=False), **options)


@pytest.mark.parametrize(("option", "value", "message"), [
    ("max_grad_norm", 0.0, "max_grad_norm must be > 0"),
    ("clip_epsilon", 1.0, r"clip_epsilon must be in \(0, 1\)"),
    ("gae_lambda", 1.5, r"gae_lambda must be in \[0, 1\]"),
    ("entropy_coeff", -0.1, "entropy_coeff must be >= 0"),
    ("epochs", 0, "epochs must be an integer >= 1"),
    ("lr", 0.0, "lr must be > 0"),
])
def test_one_ppo_check_for_both_trainers(option, value, message):
    with pytest.raises(ValueError, match=f"ac.{message}"):
        ActorCriticSettings(**{option: value}).validate()
    with pytest.raises(ValueError, match=f"mappo.{message}"):
        _crowd(**{option: value}).validate()


def test_both_are_ppo_settings_with_their_own_defaults():
    ac, crowd = ActorCriticSettings(), _crowd()
    assert isinstance(ac, PPOSettings) and isinstance(crowd, PPOSettings)
    assert (ac.entropy_coeff, ac.critic_coeff, ac.max_grad_norm) == (0.01, 0.5, 0.5)
    assert (crowd.entropy_coeff, crowd.critic_coeff, crowd.max_grad_norm) == (1e-3, 1.0, 1.0)
    ac.validate()
    crowd.validate()
    _crowd(gae_lambda=0.0).validate()  # TD(0) advantages are allowed
