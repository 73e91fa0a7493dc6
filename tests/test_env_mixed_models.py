"""Per-human motion models: a crowd mixing ORCA, SFM and HSFM humans."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import socialzoo
from socialzoo.envs import (
    EnvConfig,
    SocialNavCore,
    split_human_observation,
    split_robot_observation,
)
from socialzoo.policies import ScriptedHuman
from socialzoo.sim import (
    CrowdState,
    MixedModel,
    Recorder,
    RobotState,
    make_crowd_model,
    make_model,
    pack_obstacles,
)
from socialzoo.sim.libm import atan2
from socialzoo.sim.state import wrap_angle

MODELS = ("sfm", "hsfm", "hsfm_original", "orca")
MIX = ("orca", "sfm", "hsfm", "sfm", "orca")


def _trajectory(core: SocialNavCore, steps: int = 40, seed: int = 3) -> np.ndarray:
    """Crowd and robot state after every step of random robot actions (auto-reset)."""
    for b in range(core.batch_size):
        core.reset(b, seed=seed + b)
    rng = np.random.default_rng(0)
    rows = []
    for _ in range(steps):
        for b in np.flatnonzero(core.needs_reset):
            core.reset(int(b))
        result = core.step(rng.uniform(-1.0, 1.0, (core.batch_size, 2)))
        s = core.state
        rows.append(np.concatenate([
            s.position.ravel(), s.velocity.ravel(), s.heading.ravel(),
            s.angular_velocity.ravel(), s.body_velocity.ravel(), core.robot.position.ravel(),
            result.min_distance, result.reward]))
    return np.array(rows)


@pytest.mark.parametrize("model", MODELS)
def test_one_model_for_everyone_is_the_uniform_crowd(model):
    listed = EnvConfig(human_model=[model] * 4, n_humans=4)
    mapped = EnvConfig(human_model={"default": model}, n_humans=4)
    assert listed.human_model == mapped.human_model == model
    assert listed.human_models == (model,) * 4
    assert EnvConfig(human_model=[model] * 3, human_model_params={model: {}},
                     n_humans=3).human_model_params == {}


@pytest.mark.parametrize("scenario", ["cc", "ccso"])
@pytest.mark.parametrize("model", MODELS)
def test_mixed_path_with_one_model_equals_the_uniform_crowd_bit_for_bit(model, scenario):
    """Two instances of the same model through the mixed per-substep path."""
    cfg = EnvConfig(scenario=scenario, human_model=model, n_humans=5)
    uniform = _trajectory(SocialNavCore(cfg, batch_size=2))
    mixed_core = SocialNavCore(cfg, batch_size=2)
    mixed_core.model = MixedModel([make_model(model), make_model(model)], [0, 1, 0, 1, 1])
    np.testing.assert_array_equal(uniform, _trajectory(mixed_core))


def _crowd(n: int = 5, seed: int = 0) -> tuple[CrowdState, RobotState]:
    rng = np.random.default_rng(seed)
    position = rng.uniform(-2.0, 2.0, (2, n, 2))
    velocity = rng.uniform(-0.8, 0.8, (2, n, 2))
    state = CrowdState.from_init({"position": position, "velocity": velocity,
                                  "goal": -position, "radius": np.full((2, n), 0.3),
                                  "v_max": np.full((2, n), 1.2)})
    state.angular_velocity[:] = rng.uniform(-1.0, 1.0, (2, n))
    robot = RobotState(np.array([[0.2, -0.1], [1.0, 1.0]]), np.array([[0.5, 0.2], [0.0, -1]]),
                       np.array([0.3, 0.3]))
    return state, robot


def _models(names=MIX) -> MixedModel:
    model = make_crowd_model(names)
    assert isinstance(model, MixedModel)
    return model


def test_each_human_moves_as_its_own_model_in_one_substep():
    mixed = _models()
    state, robot = _crowd()
    moved, moved_robot = state.copy(), RobotState(robot.position.copy(), robot.velocity,
                                                  robot.radius, robot.visible)
    obstacles = pack_obstacles([{"type": "circle", "center": (3.0, 0.0),
                                               "radius": 0.5}])
    gap = mixed.advance(moved, 1, 0.01, obstacles, robot=moved_robot)
    for model, mask in zip(mixed.models, mixed.masks, strict=True):
        alone, alone_robot = state.copy(), RobotState(robot.position.copy(), robot.velocity,
                                                      robot.radius, robot.visible)
        model.advance(alone, 1, 0.01, obstacles, robot=alone_robot)
        for key in ("position", "velocity", "heading", "angular_velocity"):
            np.testing.assert_array_equal(getattr(moved, key)[:, mask],
                                          getattr(alone, key)[:, mask], err_msg=key)
        if model.has_heading_state:
            np.testing.assert_array_equal(moved.body_velocity[:, mask],
                                          alone.body_velocity[:, mask])
        np.testing.assert_array_equal(moved_robot.position, alone_robot.position)
    surface = (np.linalg.norm(moved.position - moved_robot.position[:, None], axis=-1)
               - moved.radius - robot.radius[:, None]).min(axis=1)
    np.testing.assert_allclose(gap, surface, rtol=0, atol=1e-12)


def test_velocity_headings_are_reported_over_the_whole_call():
    """ORCA / SFM humans report, as alone, the velocity angle and its rate over the call."""
    mixed = _models()
    state, robot = _crowd()
    start = state.heading.copy()
    mixed.advance(state, 25, 0.01, pack_obstacles(None), robot=robot)
    rows = np.flatnonzero([not m.has_heading_state for m in (mixed.models[k]
                                                              for k in mixed.owner)])
    angle = np.arctan2(state.velocity[..., 1], state.velocity[..., 0])
    np.testing.assert_allclose(state.heading[:, rows], angle[:, rows], atol=1e-12)
    rate = wrap_angle(angle - start) / 0.25
    np.testing.assert_allclose(state.angular_velocity[:, rows], rate[:, rows], atol=1e-9)


def test_prepare_sets_each_agents_own_heading_convention():
    mixed = _models()
    state, _ = _crowd()
    given = state.heading.copy()
    mixed.prepare(state)
    # the simulator's C-library atan2: numpy's differs in the last bit on AVX-512 hosts
    angle = atan2(state.velocity[..., 1], state.velocity[..., 0])
    for model, mask in zip(mixed.models, mixed.masks, strict=True):
        expected = given if model.has_heading_state else angle
        np.testing.assert_array_equal(state.heading[:, mask], expected[:, mask])


def test_recording_a_mixed_crowd_matches_its_substeps():
    mixed = _models()
    state, robot = _crowd()
    recorder = Recorder.allocate(3, state.batch_size, state.n_agents)
    stepped, stepped_robot = state.copy(), RobotState(robot.position.copy(), robot.velocity,
                                                      robot.radius, robot.visible)
    obstacles = pack_obstacles(None)
    mixed.advance(state, 3, 0.01, obstacles, robot=robot, recorder=recorder)
    for s in range(3):
        mixed.advance(stepped, 1, 0.01, obstacles, robot=stepped_robot)
        np.testing.assert_array_equal(recorder.position[s], stepped.position)
        np.testing.assert_array_equal(recorder.heading[s], stepped.heading)


def test_mixed_crowd_differs_from_each_uniform_crowd():
    mixed = _trajectory(SocialNavCore(EnvConfig(human_model=list(MIX), n_humans=5)), 12)
    for model in set(MIX):
        uniform = _trajectory(SocialNavCore(EnvConfig(human_model=model, n_humans=5)), 12)
        assert not np.array_equal(mixed, uniform)


def test_mapping_spec_and_per_model_params():
    cfg = EnvConfig(human_model={"default": "sfm", "human_1": "orca", 3: "hsfm"}, n_humans=4,
                    human_model_params={"orca": {"pref_speed": "v_max"}, "sfm": {"A": 1500.0}})
    assert cfg.human_model == ("sfm", "orca", "sfm", "hsfm")
    assert cfg.human_model_name == "sfm+orca+sfm+hsfm"
    model = SocialNavCore(cfg).model
    assert isinstance(model, MixedModel) and model.model_names == cfg.human_model
    params = {m.name: m.params for m in model.models}
    assert params["orca"]["pref_speed"] == "v_max" and params["sfm"]["A"] == 1500.0
    assert params["hsfm"]["A"] == 2000.0
    flat = SocialNavCore(EnvConfig(human_model=["sfm", "hsfm"], n_humans=2,
                                   human_model_params={"tau": 0.4})).model
    assert all(m.params["tau"] == 0.4 for m in flat.models)


@pytest.mark.parametrize("options, match", [
    ({"human_model": ["sfm", "boids", "hsfm"]}, r"human_model\[1\]: unknown motion model 'boids'"),
    ({"human_model": ["sfm", "hsfm"]}, r"human_model has 2 entries, expected one per human "
                                       r"\(n_humans=3\)"),
    ({"human_model": {"human_3": "sfm"}}, r"human_model key 'human_3' is neither 'default'"),
    ({"human_model": {"human_x": "sfm"}}, r"human_model key 'human_x'"),
    ({"human_model": {"default": "boids"}}, r"human_model\['default'\]: unknown motion "
                                            r"model 'boids'"),
    ({"human_model": {"human_0": 7}}, r"human_model\['human_0'\]: unknown motion model 7"),
    ({"human_model": 3}, "human_model must be a model name, a sequence .* got 3"),
    ({"human_model": "boids"}, "unknown motion model 'boids'"),
    ({"human_model": ["sfm", "orca", "sfm"], "human_model_params": {"hsfm": {}}},
     r"overrides for \['hsfm'\], which no agent follows"),
    ({"human_model": ["sfm", "orca", "sfm"], "human_model_params": {"A": 1.0, "sfm": {}}},
     r"mixes parameters \['A'\] with per-model keys \['sfm'\]"),
    ({"human_model": ["sfm", "orca", "sfm"], "human_model_params": {"sfm": 1.0}},
     r"human_model_params\['sfm'\] must be a mapping"),
    ({"human_model": ["sfm", "orca", "sfm"], "human_model_params": {"sfm": {"tau2": 1.0}}},
     "unknown parameter 'tau2' for model 'sfm'"),
    ({"human_model": ["sfm", "orca", "sfm"], "human_model_params": {"tau": 0.4}},
     "unknown parameter 'tau' for model 'orca'"),
])
def test_bad_per_human_specs_name_the_value(options, match):
    with pytest.raises(ValueError, match=match):
        socialzoo.parallel_env(n_humans=3, **options)


def test_rvo2_backend_is_single_model_only():
    pytest.importorskip("pyrvo")
    with pytest.raises(ValueError, match="backend 'rvo2' cannot share a crowd"):
        socialzoo.parallel_env(n_humans=2, human_model=["orca", "sfm"],
                               human_model_params={"orca": {"backend": "rvo2"}})


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("scenario", ["cc", "ccso"])
def test_parallel_api_with_a_mixed_crowd(scenario):
    env = socialzoo.parallel_env(scenario=scenario, n_humans=5, human_model=list(MIX),
                                 time_limit=5.0)
    parallel_api_test(env, num_cycles=40)
    obs, _ = env.reset(seed=0)
    k = {"cc": 0, "ccso": 3}[scenario]  # CCSO's three discs are obstacle rows of the robot's
    assert obs["robot"].shape == (9 + 7 * (5 + k),) and obs["human_2"].shape == (16 + 7 * 4,)
    assert split_robot_observation(obs["robot"], n_obstacles=k)["humans"].shape == (5, 7)
    assert split_human_observation(obs["human_2"])["self"].shape == (10,)


def _episode(env, policy=None, steps: int = 30) -> np.ndarray:
    obs, _ = env.reset(seed=5)
    rows = []
    for _ in range(steps):
        actions = {"robot": np.array([0.0, 0.8], np.float32)}
        if policy is not None:
            actions.update({h: policy(obs[h], h) for h in obs if h != "robot"})
        obs, *_ = env.step(actions)
        rows.append(split_robot_observation(obs["robot"])["humans"].copy())
        if not env.agents:
            break
    return np.array(rows)


def test_scripted_human_policy_reproduces_a_mixed_crowd():
    make = lambda: socialzoo.parallel_env(n_humans=5, human_model=list(MIX))  # noqa: E731
    env = make()
    policy = ScriptedHuman(env.config.human_model, env.config.human_model_params)
    np.testing.assert_array_equal(_episode(make()), _episode(env, policy))
    obs, _ = env.reset(seed=1)
    own = np.stack([split_human_observation(obs[h])["self"] for h in env.config.human_names])
    np.testing.assert_allclose(policy.intent(own), env.core.scripted_intent()[0], atol=1e-6)
    with pytest.raises(ValueError, match="name the human"):
        policy(obs["human_0"])
    with pytest.raises(ValueError, match="human_0 .. human_4"):
        policy(obs["human_0"], "human_7")


@pytest.mark.filterwarnings("ignore:PettingZoo in TorchRL is tested:UserWarning")
def test_scripted_human_module_reproduces_a_mixed_crowd_under_torchrl():
    from tensordict.nn import TensorDictModule, TensorDictSequential
    from torchrl.envs import PettingZooWrapper

    from socialzoo.policies import ScriptedHumanModule

    options = {"n_humans": 5, "human_model": list(MIX), "time_limit": 8.0}
    plain = socialzoo.parallel_env(**options)
    plain.reset(seed=9)
    crowd = []
    while plain.agents:
        plain.step({"robot": np.zeros(2, np.float32)})
        crowd.append(plain.core.state.position[0].copy())
    env = PettingZooWrapper(env=socialzoo.parallel_env(**options))
    still = TensorDictModule(lambda obs: obs[..., 2:4] * 0.0,
                             in_keys=[("robot", "observation")],
                             out_keys=[("robot", "action")])
    humans = TensorDictModule(ScriptedHumanModule(tuple(MIX)),
                              in_keys=[("human", "observation")],
                              out_keys=[("human", "action")])
    td = env.rollout(100, TensorDictSequential(still, humans), auto_reset=False,
                     tensordict=env.reset(seed=9))
    seen = split_human_observation(td["next", "human", "observation"])["self"][..., :2]
    seen = seen.numpy().astype(np.float64)
    assert seen.shape == np.shape(crowd)
    assert np.abs(seen - np.array(crowd)).max() <= 1e-6
