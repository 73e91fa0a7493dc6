"""The robot sees static obstacles as neighbour rows after the humans (issue 17)."""

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import torch

import socialzoo
from socialzoo.envs import EnvConfig, SocialNavCore, split_robot_observation
from socialzoo.envs.torchrl_env import SocialNavBatchEnv
from socialzoo.experiments.evaluation import EPISODE_COLUMNS
from socialzoo.metrics import EpisodeRecord, episode_metrics
from socialzoo.policies import make_policy
from socialzoo.policies.lookahead import HumanPredictor, LookaheadPlanner
from socialzoo.scenarios.base import Layout, Scenario, register_scenario

ROOT = Path(__file__).resolve().parents[1]
SARL = ROOT / "checkpoints" / "sarl_hs_hsfm_n5_s0" / "best.pt"
HASHES = ROOT / "tests" / "data" / "env_hashes.json"

# robot at (0, -4) heading for (0, 4); human 0 stands far away at (6, 6)
START, GOAL = (0.0, -4.0), (0.0, 4.0)
WALL = {"type": "segment", "a": (-2.0, -5.0), "b": (-2.0, 3.0)}          # x = -2
DISC = {"type": "circle", "center": (1.0, 0.0), "radius": 0.5}
BOX = {"type": "polygon", "vertices": [(2.0, -5.0), (3.0, -5.0), (3.0, -3.0), (2.0, -3.0)]}


@dataclass(frozen=True)
class _HandPlaced(Scenario):
    """Test scenario: fixed robot, one static far human and the obstacles of ``layout``."""

    layout: str = "disc_wall_box"
    declared: int = -1  # obstacle_count(); -1: the true count

    def obstacles(self) -> list[dict]:
        return {"disc_wall_box": [WALL, DISC, BOX],
                "disc_ahead": [{"type": "circle", "center": (0.0, 0.0), "radius": 1.0}],
                "wall_ahead": [{"type": "segment", "a": (-1.5, 0.0), "b": (1.5, 0.0)}],
                "none": []}[self.layout]

    def obstacle_count(self) -> int:
        return len(self.obstacles()) if self.declared < 0 else self.declared

    def _sample(self, n, rng, radius, v_max) -> Layout:
        position = np.tile([6.0, 6.0], (n, 1)) + np.arange(n)[:, None]
        return Layout(robot_start=START, robot_goal=GOAL, position=position, goal=position,
                      goals=position[:, None], radius=radius, v_max=v_max,
                      static=np.ones(n, dtype=bool), obstacles=self.obstacles(),
                      scenario=self.name)


register_scenario("test_hand_placed", _HandPlaced)


def _env(layout: str = "disc_wall_box", n_humans: int = 1, **options):
    return socialzoo.parallel_env(scenario="test_hand_placed", scenario_params={"layout": layout},
                                  human_model="sfm", n_humans=n_humans, **options)


# -- observation layout ---------------------------------------------------------------------

def test_observation_rows_of_a_hand_placed_disc_wall_and_polygon():
    env = _env(obs_dtype="float64")
    obs, _ = env.reset(seed=0)
    assert env.n_obstacle_rows == env.config.n_obstacle_rows == 3
    assert obs["robot"].shape == env.observation_space("robot").shape == (9 + 7 * (1 + 3),)
    parts = split_robot_observation(obs["robot"], n_obstacles=env.n_obstacle_rows)
    assert parts["humans"].shape == (1, 7) and parts["neighbours"].shape == (4, 7)
    np.testing.assert_array_equal(parts["humans"][0, :2], [6.0, 6.0])
    # discs first (centre, radius), then the wall and the polygon in the layout's order:
    # their boundary points closest to the robot at (0, -4), radius 0; v, heading, omega 0
    np.testing.assert_array_equal(parts["obstacles"], [
        [1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0],
        [-2.0, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.0, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ])
    # the closest points follow the robot: after 0.25 s at (0, 1) m/s it is at (0, -3.75)
    obs, *_ = env.step({"robot": np.array([0.0, 1.0])})
    rows = split_robot_observation(obs["robot"], n_obstacles=3)["obstacles"]
    np.testing.assert_allclose(rows[:, :2], [[1.0, 0.0], [-2.0, -3.75], [2.0, -3.75]])
    # ... and past the box's top corner its closest point is that corner
    for _ in range(4):
        obs, *_ = env.step({"robot": np.array([0.0, 1.0])})
    rows = split_robot_observation(obs["robot"], n_obstacles=3)["obstacles"]
    np.testing.assert_allclose(rows[:, :2], [[1.0, 0.0], [-2.0, -2.75], [2.0, -3.0]])
    # the core's structured observation and its obstacle rows are the same numbers
    robot, neighbours = env.core.robot_observation()
    np.testing.assert_array_equal(neighbours[0, 1:], env.core.obstacle_observation()[0])
    np.testing.assert_array_equal(np.concatenate([robot[0], neighbours[0].ravel()]),
                                  obs["robot"])


def test_split_robot_observation_with_obstacles():
    flat = np.arange(9 + 7 * 5, dtype=np.float32)
    parts = split_robot_observation(flat, n_obstacles=2)
    assert parts["humans"].shape == (3, 7) and parts["obstacles"].shape == (2, 7)
    np.testing.assert_array_equal(parts["obstacles"][0], flat[9 + 21:9 + 28])
    assert np.shares_memory(parts["neighbours"], flat)
    batch = torch.zeros(4, 9 + 7 * 5)
    assert split_robot_observation(batch, n_obstacles=5)["humans"].shape == (4, 0, 7)
    assert split_robot_observation(flat)["obstacles"].shape == (0, 7)  # default K = 0
    for bad in (-1, 6, 1.5, True):
        with pytest.raises(ValueError, match="n_obstacles"):
            split_robot_observation(flat, n_obstacles=bad)


def test_robot_sees_obstacles_false_and_obstacle_free_scenarios():
    assert EnvConfig(scenario="ccso").n_obstacle_rows == 3
    assert EnvConfig(scenario="ccso", robot_sees_obstacles=False).n_obstacle_rows == 0
    assert EnvConfig(scenario="cc").n_obstacle_rows == 0
    assert EnvConfig(scenario="ccso", robot=False).n_obstacle_rows == 0
    blind = _env(robot_sees_obstacles=False)
    obs, _ = blind.reset(seed=0)
    assert blind.n_obstacle_rows == 0 and obs["robot"].shape == (9 + 7,)
    with pytest.raises(ValueError, match="robot_sees_obstacles"):
        EnvConfig(robot_sees_obstacles="yes")


def test_a_scenario_must_declare_its_obstacle_count():
    env = socialzoo.parallel_env(scenario="test_hand_placed", scenario_params={"declared": 2},
                                 n_humans=1)
    with pytest.raises(ValueError, match="declares 2 static obstacle"):
        env.reset(seed=0)
    socialzoo.parallel_env(scenario="test_hand_placed", scenario_params={"declared": 2},
                           n_humans=1, robot_sees_obstacles=False).reset(seed=0)  # no rows


# -- bit-identical without obstacle rows -----------------------------------------------------

def _parallel_fingerprint(**options) -> str:
    env = socialzoo.parallel_env(scenario="ccso", human_model="hsfm", n_humans=3, noise=0.1,
                                 **options)
    digest = hashlib.sha256()
    for seed in (1000, 1001):
        obs, _ = env.reset(seed=seed)
        for step in range(40):
            for agent in sorted(obs):
                digest.update(obs[agent].tobytes())
            angle = 0.3 * step
            action = np.array([np.cos(angle), np.sin(angle)], dtype=np.float32)
            obs, rewards, *_ = env.step({"robot": action})
            digest.update(np.array([rewards[a] for a in sorted(rewards)]).tobytes())
            if not env.agents:
                break
    return digest.hexdigest()


def _core_fingerprint(**options) -> str:
    core = SocialNavCore(EnvConfig(scenario="ccso", human_model="sfm", n_humans=2, noise=0.1,
                                   action_type="discrete", **options), batch_size=3)
    digest = hashlib.sha256()
    rng = np.random.default_rng(7)
    for b in range(3):
        core.reset(b, seed=2000 + b)
    for _ in range(30):
        for part in (*core.robot_observation(), *core.observations()):
            digest.update(part.tobytes())
        result = core.step(rng.integers(81, size=3))
        digest.update(result.reward.tobytes())
        for b in np.flatnonzero(core.needs_reset):
            core.reset(int(b))
    return digest.hexdigest()


def test_robot_sees_obstacles_false_is_bit_identical_to_the_obstacle_blind_robot(env_hash):
    # recorded with the code before obstacle rows existed (commit d68e6aa), same functions,
    # on the host of benchmarks/env_hash.py's reference (exact bytes are per kind of host)
    assert _core_fingerprint() != _core_fingerprint(robot_sees_obstacles=False)
    reference = json.loads(HASHES.read_text())
    if not env_hash.same_host(reference.get("host"), env_hash.host()):
        pytest.skip("the d68e6aa fingerprints were made on another kind of host")
    before = reference["before_obstacle_rows"]
    assert _parallel_fingerprint(robot_sees_obstacles=False) == before["parallel"]
    assert _core_fingerprint(robot_sees_obstacles=False) == before["core"]


def test_obstacle_rows_only_append_to_the_robot_observation():
    seeing, blind = (socialzoo.parallel_env(scenario="ccso", n_humans=4, noise=0.2,
                                            robot_sees_obstacles=flag) for flag in (True, False))
    obs_s, _ = seeing.reset(seed=3)
    obs_b, _ = blind.reset(seed=3)
    for step in range(12):
        assert obs_s["robot"].shape == (9 + 7 * 7,)
        np.testing.assert_array_equal(obs_s["robot"][:9 + 7 * 4], obs_b["robot"])
        for h in seeing.config.human_names:
            np.testing.assert_array_equal(obs_s[h], obs_b[h])
        action = np.array([np.sin(step), 1.0])
        obs_s, rew_s, *_ = seeing.step({"robot": action})
        obs_b, rew_b, *_ = blind.step({"robot": action})
        assert rew_s == rew_b


@pytest.mark.parametrize("sees", [True, False])
def test_obstacle_free_scenarios_do_not_change(sees):
    env = socialzoo.parallel_env(scenario="cc", n_humans=3, robot_sees_obstacles=sees)
    reference = socialzoo.parallel_env(scenario="cc", n_humans=3)
    for e in (env, reference):
        e.reset(seed=5)
    assert env.n_obstacle_rows == 0
    for _ in range(5):
        a, *_ = env.step({"robot": np.array([0.3, 0.9])})
        b, *_ = reference.step({"robot": np.array([0.3, 0.9])})
        np.testing.assert_array_equal(a["robot"], b["robot"])


def test_batched_torchrl_env_carries_the_obstacle_rows():
    env = SocialNavBatchEnv(EnvConfig(scenario="ccso", n_humans=2, action_type="discrete"),
                            batch_size=2, seed=10)
    assert env.n_obstacle_rows == 3
    assert env.observation_spec["humans"].shape == (2, 5, 7)
    td = env.reset()
    td = env.step(td.set("action", torch.zeros(2, dtype=torch.int64)))
    humans = td["next", "humans"]
    assert env.observation_spec["humans"].is_in(humans)
    np.testing.assert_array_equal(humans[:, 2:, 2:4].numpy(), 0.0)  # still obstacles
    np.testing.assert_allclose(humans[:, 2:].numpy(),
                               env.core.obstacle_observation(np.float32))


# -- look-ahead -----------------------------------------------------------------------------

def _planner() -> LookaheadPlanner:
    return LookaheadPlanner(torch.nn.Identity(), EnvConfig(action_type="discrete"))


ROBOT = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 10.0, 0.3, 1.0, np.pi / 2]])
FAR_HUMAN = np.array([[[8.0, -8.0, 0.0, 0.0, 0.3, 0.0, 0.0]]])


def test_lookahead_reward_penalises_a_straight_line_through_a_disc():
    planner = _planner()
    up = int(np.argmin(np.linalg.norm(planner.action_set - [0.0, 1.0], axis=1)))
    down = int(np.argmin(np.linalg.norm(planner.action_set - [0.0, -1.0], axis=1)))
    disc = np.array([[[0.0, 0.7, 0.0, 0.0, 0.3, 0.0, 0.0]]])  # 0.1 m clear of the robot
    neighbours = np.concatenate([FAR_HUMAN, disc], axis=1)
    rewards = planner.rewards(ROBOT, neighbours)
    np.testing.assert_array_equal(rewards, planner.rewards_reference(ROBOT, neighbours))
    assert rewards[0, up] == -0.25                          # straight through: collision
    # moving away: the closest approach is the start, 0.1 m: discomfort (0.1 - 0.2) 0.5 Δt
    assert rewards[0, down] == pytest.approx((0.1 - 0.2) * 0.5 * 0.25)
    assert np.all(planner.rewards(ROBOT, FAR_HUMAN) == 0.0)  # blind to the disc: no penalty


def test_both_predictors_keep_obstacle_rows_still():
    config = EnvConfig(scenario="test_hand_placed", n_humans=1, human_model="sfm")
    core = SocialNavCore(config)
    core.reset(0, seed=0)
    robot, neighbours = core.robot_observation()
    for name in ("constant_velocity", "model"):
        predictor = HumanPredictor(config, name)
        for position, velocity in (predictor.from_observation(neighbours),
                                   predictor.from_core(core)):
            assert position.shape == velocity.shape == (1, 4, 2)
            np.testing.assert_array_equal(position[0, 1:], neighbours[0, 1:, :2])
            np.testing.assert_array_equal(velocity[0, 1:], 0.0)


def test_trained_planner_turns_away_from_a_disc_ahead():
    policy = make_policy("sarl", checkpoint=str(SARL))
    policy.reset(EnvConfig(n_humans=1, action_type="continuous"))
    planner = policy.planner
    robot = np.array([0.0, -4.0, 0.0, 1.0, 0.0, 4.0, 0.3, 1.0, np.pi / 2])
    far = np.array([[8.0, 8.0, 0.0, 0.0, 0.3, 0.0, 0.0]])
    disc = np.array([[0.0, -3.1, 0.0, 0.0, 0.5, 0.0, 0.0]])  # 0.1 m ahead of the robot
    neighbours = np.concatenate([far, disc])[None]

    def reward_of(action):
        index = int(np.argmin(np.linalg.norm(planner.action_set - action, axis=1)))
        return planner.rewards(robot[None], neighbours)[0, index]

    blind = policy.act({"robot": robot, "humans": far})
    seeing = policy.act({"robot": robot, "humans": far, "obstacles": disc})
    assert reward_of(blind) == -0.25  # the obstacle-blind choice would run into the disc
    assert reward_of(seeing) > -0.25
    to_disc = disc[0, :2] - robot[:2]
    assert np.dot(seeing, to_disc) < 0  # it moves away from the disc's centre
    # the flat vector (rows after the human) gives the same choice as the structured view
    flat = np.concatenate([robot, far.ravel(), disc.ravel()])
    np.testing.assert_array_equal(policy.act(flat), seeing)


# -- baselines ------------------------------------------------------------------------------

def _episode(policy_name: str, layout: str, **options) -> dict:
    """The study's metrics of one episode of a baseline in a hand-placed layout."""
    env = _env(layout, **options)
    policy = make_policy(policy_name)
    obs, _ = env.reset(seed=0)
    policy.reset(env.config)
    while env.agents:
        obs, *_ = env.step({"robot": policy.act(obs["robot"])})
    return episode_metrics(env.episode_record)


@pytest.mark.parametrize("layout", ["disc_ahead", "wall_ahead"])
def test_orca_robot_avoids_static_obstacles_that_bp_runs_into(layout):
    blind = _episode("bp", layout)
    assert (blind["collision"], blind["collision_obstacle"], blind["collision_human"]) == \
        (1.0, 1.0, 0.0)
    orca = _episode("orca", layout)
    assert orca["collision"] == 0.0
    if layout == "disc_ahead":  # around the disc to the goal
        assert orca["success"] == 1.0
    assert _episode("orca", layout, robot_sees_obstacles=False)["collision_obstacle"] == 1.0


def test_ssp_stops_near_an_obstacle():
    policy = make_policy("ssp")
    policy.reset(EnvConfig(scenario="test_hand_placed", n_humans=1))
    robot = np.array([0.0, -4.0, 0.0, 0.0, 0.0, 4.0, 0.3, 1.0, 0.0])
    far = np.array([[8.0, 8.0, 0.0, 0.0, 0.3, 0.0, 0.0]])
    for gap, moving in ((0.15, False), (0.25, True)):
        wall_point = np.array([[0.0, -4.0 + 0.3 + gap, 0.0, 0.0, 0.0, 0.0, 0.0]])
        action = policy.act({"robot": robot, "humans": far, "obstacles": wall_point})
        assert bool(np.any(action != 0.0)) is moving


# -- metrics --------------------------------------------------------------------------------

def _record(outcome: str, collided_with=()) -> EpisodeRecord:
    return EpisodeRecord(dt=0.25, robot_position=np.zeros((3, 2)),
                         robot_velocity=np.zeros((3, 2)), human_position=np.ones((3, 1, 2)),
                         human_radius=np.array([0.3]), robot_radius=0.3,
                         robot_start=np.zeros(2), robot_goal=np.ones(2), rewards=np.zeros(2),
                         min_step_distance=np.ones(2), outcome=outcome,
                         collided_with=collided_with)


@pytest.mark.parametrize("outcome, kinds, human, obstacle", [
    ("collision", ("obstacle",), 0.0, 1.0),
    ("collision", ("human",), 1.0, 0.0),
    ("collision", ("human", "obstacle"), 1.0, 1.0),
    ("collision", (), 1.0, 0.0),  # a record that names nothing: a human, as before
    ("success", (), 0.0, 0.0),
    ("timeout", (), 0.0, 0.0),
])
def test_collision_metrics_split(outcome, kinds, human, obstacle):
    m = episode_metrics(_record(outcome, kinds))
    assert (m["collision_human"], m["collision_obstacle"]) == (human, obstacle)
    assert m["collision"] == max(human, obstacle)


def test_collided_with_is_validated():
    for outcome, kinds in (("success", ("human",)), ("collision", ("wall",)),
                           ("collision", "obstacle")):
        with pytest.raises(ValueError, match="collided_with"):
            _record(outcome, kinds)


def test_episodes_csv_carries_the_collision_split():
    assert {"collision", "collision_human", "collision_obstacle"} <= set(EPISODE_COLUMNS)


def test_env_records_human_collisions_as_such():
    env = socialzoo.parallel_env(scenario="cc", n_humans=1, robot_visible=False)
    env.reset(seed=0)
    human = env.core.state.position[0, 0].copy()
    while env.agents:  # straight at the human
        offset = human - env.core.robot.position[0]
        env.step({"robot": offset / np.linalg.norm(offset)})
        human = env.core.state.position[0, 0].copy()
    assert env.episode_record.outcome == "collision"
    assert env.episode_record.collided_with == ("human",)
    m = episode_metrics(env.episode_record)
    assert (m["collision_human"], m["collision_obstacle"]) == (1.0, 0.0)


# -- shipped checkpoints ---------------------------------------------------------------------

SHIPPED = sorted(p for p in (ROOT / "checkpoints").glob("*/best.pt"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.parent.name for p in SHIPPED])
def test_shipped_checkpoints_act_with_obstacle_rows(path):
    from socialzoo.networks.checkpoint import load_checkpoint

    kind = load_checkpoint(path)["policy"]
    env = socialzoo.parallel_env(scenario="ccso", n_humans=4,
                                 action_type="continuous")
    policy = make_policy(kind, checkpoint=str(path))
    obs, _ = env.reset(seed=1000)
    policy.reset(env.config)
    for _ in range(3):
        action = np.asarray(policy.act(obs["robot"]), dtype=np.float32)
        assert action.shape == (2,) and np.all(np.isfinite(action))
        obs, *_ = env.step({"robot": action})
