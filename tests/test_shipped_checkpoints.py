"""The pretrained policies shipped under checkpoints/ load and act at any crowd size."""

from pathlib import Path

import numpy as np
import pytest

from socialzoo.envs import EnvConfig, SocialNavCore
from socialzoo.networks.checkpoint import load_checkpoint
from socialzoo.policies import make_policy

ROOT = Path(__file__).resolve().parents[1] / "checkpoints"
# every robot policy below checkpoints/ (nested folders too), not the learned crowds
SHIPPED = sorted(p for p in ROOT.rglob("best.pt") if "crowds" not in p.relative_to(ROOT).parts)


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.parent.relative_to(ROOT)) for p in SHIPPED])
def test_shipped_checkpoint_loads_and_acts(path):
    assert (path.parent / "MODEL_CARD.md").is_file()
    data = load_checkpoint(path)
    policy = make_policy(data["policy"], checkpoint=str(path))
    config = EnvConfig(scenario="cc", human_model="hsfm", n_humans=12,
                       action_type="discrete" if data["policy"] != "lstm_rl" else "continuous")
    core = SocialNavCore(config, batch_size=1)
    core.reset(0, seed=1000)
    if hasattr(policy, "bind"):
        policy.bind(core)
    policy.reset(config)
    robot, humans = core.robot_observation()
    action = np.asarray(policy.act({"robot": robot[0], "humans": humans[0]}))
    assert np.all(np.isfinite(action))


def test_some_policy_is_shipped():
    assert SHIPPED, "no pretrained policy under checkpoints/"


CROWDS = sorted((ROOT / "crowds").glob("*/best.pt"))


@pytest.mark.parametrize("path", CROWDS, ids=[p.parent.name for p in CROWDS])
def test_shipped_learned_crowd_drives_the_humans(path):
    import socialzoo

    assert (path.parent / "MODEL_CARD.md").is_file()
    scripted = socialzoo.parallel_env(scenario="cc", human_model="hsfm", n_humans=8)
    learned = socialzoo.parallel_env(scenario="cc", human_model="hsfm", n_humans=8,
                                     human_policy="learned", human_checkpoint=str(path))
    for env in (scripted, learned):
        env.reset(seed=1000)
        for _ in range(8):
            env.step({"robot": np.zeros(2, dtype=np.float32)})
    moved = learned.core.state.position[0]
    assert np.all(np.isfinite(moved))
    assert not np.allclose(moved, scripted.core.state.position[0])  # not the scripted crowd


@pytest.mark.parametrize("policy,kind,other", [("sarl", "sarl", "lstm_rl"),
                                               ("lstm_rl", "lstm_rl", "sarl")])
def test_a_policy_refuses_a_missing_or_foreign_checkpoint(policy, kind, other):
    with pytest.raises(ValueError, match=f"policy '{policy}' needs checkpoint=PATH"):
        make_policy(policy)
    foreign = ROOT / f"{other}_hs_hsfm_n5_s0" / "best.pt"
    with pytest.raises(ValueError, match=f"holds a '{other}' network, not '{kind}'"):
        make_policy(policy, checkpoint=str(foreign))
