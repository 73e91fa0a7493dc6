"""Tests of the scenario package: geometry, separations, per-step rules, seeds and errors."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from socialzoo.scenarios import (
    SCENARIOS,
    Layout,
    Scenario,
    make_scenario,
    register_scenario,
)

NAMES = ("cc", "pt", "hs", "pet", "rc", "cn", "ccso")
TOL = 1e-9
NOISE_DIAG = 0.5 * math.sqrt(2.0)  # largest norm of the CC square start noise


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)


def off_diagonal(d: np.ndarray) -> np.ndarray:
    d = d.copy()
    np.fill_diagonal(d, np.inf)
    return d


def assert_separations(layout: Layout) -> None:
    """The minimum separations of the spec, recomputed from the layout alone."""
    p, r, rr = layout.position, layout.radius, layout.robot_radius
    robot = np.stack([layout.robot_start, layout.robot_goal])
    pair = r[:, None] + r[None, :]
    d = off_diagonal(dist(p, p))
    to_robot = dist(p, robot)
    kind = layout.scenario
    if kind in ("cc", "ccso"):
        assert np.all(d >= pair + 0.2 - TOL)
        assert np.all(off_diagonal(dist(p, layout.goals[:, 0])) >= pair + 0.2 - TOL)
        assert np.all(to_robot >= (r + rr + 0.2)[:, None] - TOL)
        for ob in layout.obstacles:
            gap = np.linalg.norm(p - np.asarray(ob["center"]), axis=1) - r - ob["radius"]
            assert np.all(gap >= 0.2 - TOL)
    elif kind in ("pt", "pet"):
        assert np.all(d >= pair + 0.1 - TOL)
        assert np.all(to_robot[:, 0] >= r + rr + 0.1 - TOL)
    elif kind == "rc":
        assert np.all(d >= np.maximum(pair, 1.4) - TOL)
        assert np.all(to_robot >= np.maximum(r + rr, 1.4)[:, None] - TOL)
    elif kind == "cn":
        assert np.all(d >= np.maximum(pair, 0.6) - TOL)
        assert np.all(to_robot[:, 0] >= np.maximum(r + rr, 0.6) - TOL)
    else:
        raise AssertionError(f"unexpected layout.scenario {kind!r}")


def assert_in_region(layout: Layout) -> None:
    p, r = layout.position, layout.radius
    norm = np.linalg.norm(p, axis=1)
    kind = layout.scenario
    if kind in ("cc", "ccso"):
        assert np.all((norm >= 7.0 - NOISE_DIAG - TOL) & (norm <= 7.0 + NOISE_DIAG + TOL))
    elif kind == "pt":
        assert np.all((p[:, 0] >= -7.0 + r) & (p[:, 0] <= 7.0 - r))
        assert np.all(np.abs(p[:, 1]) <= 1.5)
    elif kind == "pet":
        assert np.all((p[:, 0] >= -6.0) & (p[:, 0] <= 8.0))
        assert np.all(np.abs(p[:, 1]) <= 1.5)
    elif kind == "rc":
        assert np.all(np.abs(p) <= 7.0)
    elif kind == "cn":
        assert np.all(norm <= 7.0 + TOL)
    else:
        raise AssertionError(f"unexpected layout.scenario {kind!r}")


# -- registry --------------------------------------------------------------------------


def test_registry_holds_the_seven_scenarios() -> None:
    assert set(NAMES) <= set(SCENARIOS)
    for name in NAMES:
        assert SCENARIOS[name].name == name
        assert make_scenario(name).sample(3, rng()).scenario in (name, "cc", "pt")


def test_unknown_scenario_lists_known_names() -> None:
    with pytest.raises(ValueError, match="unknown scenario 'xx'") as err:
        make_scenario("xx")
    for name in NAMES:
        assert name in str(err.value)


def test_unknown_parameter_is_named() -> None:
    with pytest.raises(ValueError, match="circle_radiuss"):
        make_scenario("cc", circle_radiuss=5.0)
    with pytest.raises(ValueError, match="lane_lenght"):
        make_scenario("hs", pt={"lane_lenght": 10.0})


def test_parameters_reach_the_geometry() -> None:
    layout = make_scenario("cc", circle_radius=5.0).sample(6, rng())
    np.testing.assert_allclose(layout.robot_start, [0.0, -5.0])
    np.testing.assert_allclose(layout.robot_goal, [0.0, 5.0])
    norm = np.linalg.norm(layout.position, axis=1)
    assert np.all(np.abs(norm - 5.0) <= NOISE_DIAG + TOL)
    lane = make_scenario("pt", lane_length=10.0, goal_x=-8.0).sample(4, rng())
    np.testing.assert_allclose(lane.robot_start, [-4.0, 0.0])
    assert np.all(np.abs(lane.position[:, 0]) <= 5.0 - 0.3)
    np.testing.assert_array_equal(lane.goal[:, 0], -8.0)


@pytest.mark.parametrize(("name", "bad"), [("cc", {"circle_radius": -1.0}),
                                           ("pt", {"lane_height": 0.0}),
                                           ("hs", {"p_cc": 1.5}),
                                           ("rc", {"max_tries_per_human": 0}),
                                           ("ccso", {"obstacle_radius_min": 2.0}),
                                           ("cn", {"robot_radius": float("nan")})])
def test_invalid_parameter_values_raise(name: str, bad: dict) -> None:
    with pytest.raises(ValueError, match=next(iter(bad))):
        make_scenario(name, **bad)


def test_register_custom_scenario_and_reject_duplicates() -> None:
    @dataclass(frozen=True)
    class Line(Scenario):
        spacing: float = 1.0

        def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                    v_max: np.ndarray) -> Layout:
            x = self.spacing * np.arange(n, dtype=float)
            position = np.stack([x, np.zeros(n)], axis=1)
            return self._layout((0.0, -2.0), (0.0, 2.0), position, position[:, None].copy(),
                                radius, v_max)

    register_scenario("tmp_line", Line)
    try:
        layout = make_scenario("tmp_line", spacing=2.0).sample(3, rng())
        assert layout.scenario == "tmp_line"
        np.testing.assert_allclose(layout.position[:, 0], [0.0, 2.0, 4.0])
        assert register_scenario("tmp_line", Line) is Line  # same class: idempotent
        with pytest.raises(ValueError, match="already registered"):
            register_scenario("cc", Line)
        with pytest.raises(ValueError, match="not a Scenario"):
            register_scenario("tmp_other", dict)
    finally:
        SCENARIOS.pop("tmp_line", None)
    assert "tmp_line" not in SCENARIOS


# -- common layout contract -----------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("n", [0, 7])
def test_layout_contract(name: str, n: int) -> None:
    layout = make_scenario(name).sample(n, rng(3))
    assert layout.n_humans == n
    for arr, shape in ((layout.robot_start, (2,)), (layout.robot_goal, (2,)),
                       (layout.position, (n, 2)), (layout.goal, (n, 2)),
                       (layout.radius, (n,)), (layout.v_max, (n,))):
        assert arr.dtype == np.float64 and arr.shape == shape
    assert layout.goals.dtype == np.float64 and layout.goals.shape[::2] == (n, 2)
    assert layout.static.dtype == bool and layout.static.shape == (n,)
    np.testing.assert_array_equal(layout.goal, layout.goals[:, 0])
    np.testing.assert_array_equal(layout.radius, 0.3)
    np.testing.assert_array_equal(layout.v_max, 1.0)
    assert (layout.robot_radius, layout.robot_v_max) == (0.3, 1.0)
    assert layout.scenario == name or (name == "hs" and layout.scenario in ("cc", "pt"))
    assert_in_region(layout)
    assert_separations(layout)
    position = layout.position.copy()
    mask = make_scenario(name).update(layout, position, np.zeros((n, 2)), rng())
    assert mask.dtype == bool and mask.shape == (n,) and not mask.any()


@pytest.mark.parametrize(("name", "start", "goal"), [
    ("cc", (0, -7), (0, 7)), ("ccso", (0, -7), (0, 7)), ("cn", (0, -7), (0, 7)),
    ("pt", (-6, 0), (6, 0)), ("pet", (0, 7), (0, -7)), ("rc", (6, 0), (-8, 0)),
])
def test_robot_start_and_goal(name: str, start: tuple, goal: tuple) -> None:
    layout = make_scenario(name).sample(5, rng(1))
    np.testing.assert_array_equal(layout.robot_start, start)
    np.testing.assert_array_equal(layout.robot_goal, goal)


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_layout(name: str) -> None:
    sc = make_scenario(name)
    a, b = sc.sample(12, rng(1001)), sc.sample(12, rng(1001))
    for field in ("robot_start", "robot_goal", "position", "goal", "goals", "radius",
                  "v_max", "static"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.obstacles == b.obstacles and a.scenario == b.scenario
    c = sc.sample(12, rng(1002))
    assert not np.array_equal(a.position, c.position)


@settings(max_examples=80, deadline=None, database=None)
@given(name=st.sampled_from(NAMES), seed=st.integers(0, 2**32 - 1), n=st.integers(0, 25),
       randomize=st.booleans())
def test_separations_hold_for_any_seed(name: str, seed: int, n: int, randomize: bool) -> None:
    if randomize:  # radii up to 0.5 m: the CC rules reliably fit only about 18 humans
        n = min(n, 15)
    layout = make_scenario(name).sample(n, rng(seed), randomize_attributes=randomize)
    assert layout.n_humans == n
    assert_in_region(layout)
    assert_separations(layout)


@pytest.mark.parametrize("name", ["cc", "pt", "rc", "cn", "ccso"])
def test_randomized_attributes(name: str) -> None:
    layout = make_scenario(name).sample(20, rng(5), randomize_attributes=True)
    assert np.all((layout.v_max >= 0.5) & (layout.v_max <= 1.5))
    assert np.all((layout.radius >= 0.3) & (layout.radius <= 0.5))
    assert np.ptp(layout.v_max) > 0.1 and np.ptp(layout.radius) > 0.05
    assert_separations(layout)


def test_layout_copy_is_independent() -> None:
    sc = make_scenario("cc")
    layout = sc.sample(4, rng())
    twin = layout.copy()
    position = layout.goal.copy()  # everyone arrives
    sc.update(layout, position, None, rng())
    assert not np.array_equal(layout.goal, twin.goal)
    np.testing.assert_array_equal(twin.goal, twin.goals[:, 0])


# -- CC and CCSO ----------------------------------------------------------------------


@pytest.mark.parametrize("name", ["cc", "ccso"])
def test_cc_goals_are_opposite_then_start(name: str) -> None:
    layout = make_scenario(name).sample(15, rng(7))
    assert layout.goals.shape == (15, 2, 2)
    np.testing.assert_array_equal(layout.goals[:, 0], -layout.position)
    np.testing.assert_array_equal(layout.goals[:, 1], layout.position)
    assert not layout.static.any()


@pytest.mark.parametrize("name", ["cc", "ccso"])
def test_cc_goals_cycle_on_arrival(name: str) -> None:
    sc = make_scenario(name)
    layout = sc.sample(6, rng(2))
    start = layout.position.copy()
    position = start.copy()
    position[0] = layout.goal[0] + (0.29, 0.0)  # inside its radius of the goal
    position[1] = layout.goal[1] + (0.31, 0.0)  # just outside
    velocity = np.ones((6, 2))
    mask = sc.update(layout, position, velocity, rng())
    assert not mask.any()
    np.testing.assert_array_equal(velocity, 1.0)  # CC never teleports
    np.testing.assert_array_equal(layout.goal[0], start[0])  # back to the start
    np.testing.assert_array_equal(layout.goals[0], [start[0], -start[0]])
    np.testing.assert_array_equal(layout.goal[1:], -start[1:])
    position[0] = start[0]
    sc.update(layout, position, velocity, rng())
    np.testing.assert_array_equal(layout.goal[0], -start[0])  # and out again
    np.testing.assert_array_equal(layout.goal, layout.goals[:, 0])


def test_ccso_static_discs() -> None:
    sc = make_scenario("ccso")
    nominal = (math.pi / 3.0) * (-0.5 + 2.0 * np.arange(3))
    areas = []
    for seed in range(30):
        layout = sc.sample(10, rng(seed))
        obs = layout.obstacles
        assert len(obs) == 3 and all(o["type"] == "circle" for o in obs)
        center = np.array([o["center"] for o in obs])
        radius = np.array([o["radius"] for o in obs])
        assert np.all((radius >= 0.8) & (radius <= 1.2))
        assert np.all(np.abs(np.linalg.norm(center, axis=1) - 4.0) <= 0.1 * math.sqrt(2) + TOL)
        angle = np.arctan2(center[:, 1], center[:, 0])
        off = np.abs((angle - nominal + math.pi) % (2 * math.pi) - math.pi)
        assert np.all(off <= math.pi / 12 + math.asin(0.1 * math.sqrt(2) / 3.85))
        disc_gap = off_diagonal(dist(center, center)) - radius[:, None] - radius[None, :]
        assert np.all(disc_gap > 0.2)
        robot = np.stack([layout.robot_start, layout.robot_goal])
        assert np.all(dist(center, robot) - radius[:, None] - 0.3 >= 0.2)
        assert_separations(layout)  # humans >= 0.2 m edge to edge from every disc
        areas.append(float(np.sum(math.pi * radius**2)))
    assert 6.0 < min(areas) and max(areas) < 14.0 and max(areas) - min(areas) > 2.0


# -- PT and PeT -----------------------------------------------------------------------


@pytest.mark.parametrize("name", ["pt", "pet"])
def test_traffic_goals_at_own_height(name: str) -> None:
    layout = make_scenario(name).sample(20, rng(4))
    assert layout.goals.shape == (20, 1, 2)
    np.testing.assert_array_equal(layout.goal[:, 0], -10.0)
    np.testing.assert_array_equal(layout.goal[:, 1], layout.position[:, 1])


def test_pet_crowd_crosses_the_robot_path() -> None:
    layout = make_scenario("pet").sample(15, rng(9))
    heading = layout.goal - layout.position
    heading /= np.linalg.norm(heading, axis=1, keepdims=True)
    robot = layout.robot_goal - layout.robot_start
    robot /= np.linalg.norm(robot)
    np.testing.assert_allclose(heading, np.tile([-1.0, 0.0], (15, 1)))
    np.testing.assert_allclose(robot, [0.0, -1.0])
    np.testing.assert_allclose(heading @ robot, 0.0, atol=1e-12)  # perpendicular


@pytest.mark.parametrize("name", ["pt", "pet"])
def test_traffic_respawn_behind_rearmost(name: str) -> None:
    sc = make_scenario(name)
    layout = sc.sample(6, rng(11))
    position = layout.position.copy()
    velocity = np.full((6, 2), -0.8)
    y0 = position[0, 1]
    position[0, 0] = -7.2  # within 3 m of its goal (-10, y0)
    others = np.delete(position, 0, axis=0).copy()
    mask = sc.update(layout, position, velocity, rng())
    np.testing.assert_array_equal(mask, [True, False, False, False, False, False])
    expected_x = max(7.0, others[:, 0].max() + 0.6)
    np.testing.assert_allclose(position[0], [expected_x, y0])
    np.testing.assert_array_equal(velocity[0], 0.0)
    np.testing.assert_array_equal(velocity[1:], -0.8)
    np.testing.assert_array_equal(position[1:], others)
    np.testing.assert_array_equal(layout.goal[0], [-10.0, y0])
    np.testing.assert_array_equal(layout.goals[0, 0], [-10.0, y0])


def test_pt_respawn_stacks_and_clips_height() -> None:
    sc = make_scenario("pt")
    layout = sc.sample(4, rng(12))
    position = layout.position.copy()
    position[:, 0] = [-7.5, -7.1, 6.9, 3.0]
    layout.goal[1] = layout.goals[1, 0] = (-10.0, 1.4)
    position[1, 1] = 1.9  # drifted above the lane (|y| <= 1.5)
    mask = sc.update(layout, position, np.zeros((4, 2)), rng())
    np.testing.assert_array_equal(mask, [True, True, False, False])
    assert position[0, 0] == pytest.approx(6.9 + 0.6)
    assert position[1, 0] == pytest.approx(6.9 + 1.2)
    assert position[1, 1] == 1.5 and layout.goal[1, 1] == 1.5


@settings(max_examples=40, deadline=None, database=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 25), data=st.data())
def test_respawned_humans_never_overlap(seed: int, n: int, data: st.DataObject) -> None:
    sc = make_scenario("pt")
    layout = sc.sample(n, rng(seed))
    exits = np.array(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    position = layout.position.copy()
    position[exits, 0] = -7.5
    mask = sc.update(layout, position, np.zeros((n, 2)), rng(seed))
    np.testing.assert_array_equal(mask, exits)
    if exits.any():
        assert np.all(position[exits, 0] >= 7.0)
        d = off_diagonal(dist(position, position))
        assert np.all(d[exits] >= 0.6 - TOL)


# -- RC -------------------------------------------------------------------------------


def test_rc_humans_are_static_with_goal_at_start() -> None:
    sc = make_scenario("rc")
    layout = sc.sample(25, rng(13))
    assert layout.static.all()
    assert layout.goals.shape == (25, 1, 2)
    np.testing.assert_array_equal(layout.goal, layout.position)
    position = layout.position + 0.05  # pushed a little
    before = layout.goals.copy()
    mask = sc.update(layout, position, np.zeros((25, 2)), rng())
    assert not mask.any()
    np.testing.assert_array_equal(layout.goals, before)
    assert np.all(np.abs(layout.position) <= 7.0)


# -- CN -------------------------------------------------------------------------------


def _angle_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + math.pi) % (2.0 * math.pi) - math.pi)


def test_cn_first_goals_on_circle_near_own_angle() -> None:
    layout = make_scenario("cn").sample(25, rng(14))
    p, g = layout.position, layout.goal
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 7.0)
    gap = _angle_gap(np.arctan2(g[:, 1], g[:, 0]), np.arctan2(p[:, 1], p[:, 0]))
    assert np.all(gap <= math.pi / 4 + 1e-12)
    # the distance from the centre is uniform, so more humans sit in the inner half-radius
    # than its area share (1/4) would give
    many = make_scenario("cn").sample(25, rng(15))
    inner = np.mean(np.linalg.norm(np.vstack([p, many.position]), axis=1) < 3.5)
    assert inner > 0.3


def test_cn_new_goal_on_arrival() -> None:
    sc = make_scenario("cn")
    layout = sc.sample(10, rng(16))
    g = np.random.default_rng(99)
    for _ in range(50):
        previous = layout.goal.copy()
        position = layout.position.copy()
        arrived = g.random(10) < 0.5
        position[arrived] = previous[arrived]
        mask = sc.update(layout, position, np.zeros((10, 2)), g)
        assert not mask.any()
        np.testing.assert_array_equal(layout.goal[~arrived], previous[~arrived])
        new = layout.goal[arrived]
        assert np.all(np.linalg.norm(new, axis=1) <= 7.0 + TOL)
        gap = _angle_gap(np.arctan2(new[:, 1], new[:, 0]),
                         np.arctan2(previous[arrived, 1], previous[arrived, 0]))
        assert np.all(gap <= math.pi / 4 + 1e-12)
        assert not np.any(np.all(new == previous[arrived], axis=1))
        np.testing.assert_array_equal(layout.goal, layout.goals[:, 0])


# -- HS -------------------------------------------------------------------------------


def test_hs_mixes_cc_and_pt_and_follows_the_draw() -> None:
    sc = make_scenario("hs")
    kinds = []
    for seed in range(80):
        layout = sc.sample(5, rng(seed))
        kinds.append(layout.scenario)
        assert_in_region(layout)
        expected = {"cc": (0.0, -7.0), "pt": (-6.0, 0.0)}[layout.scenario]
        np.testing.assert_array_equal(layout.robot_start, expected)
    assert 20 <= kinds.count("cc") <= 60 and kinds.count("cc") + kinds.count("pt") == 80

    pt_layout = sc.sample(5, rng(kinds.index("pt")))
    position = pt_layout.position.copy()
    position[2, 0] = -7.5
    assert sc.update(pt_layout, position, np.zeros((5, 2)), rng())[2]
    assert position[2, 0] >= 7.0

    cc_layout = sc.sample(5, rng(kinds.index("cc")))
    start = cc_layout.position.copy()
    assert not sc.update(cc_layout, -start, np.zeros((5, 2)), rng()).any()
    np.testing.assert_array_equal(cc_layout.goal, start)


def test_hs_sub_parameters_and_probability() -> None:
    only_cc = make_scenario("hs", p_cc=1.0, cc={"circle_radius": 5.0})
    layouts = [only_cc.sample(4, rng(s)) for s in range(10)]
    assert {lay.scenario for lay in layouts} == {"cc"}
    assert all(lay.robot_start[1] == -5.0 for lay in layouts)
    only_pt = make_scenario("hs", p_cc=0.0, human_radius=0.4)
    layout = only_pt.sample(4, rng())
    assert layout.scenario == "pt"
    np.testing.assert_array_equal(layout.radius, 0.4)


# -- errors ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("n", [-1, 2.5, True, "3"])
def test_bad_n_humans(name: str, n: object) -> None:
    with pytest.raises(ValueError, match="n_humans"):
        make_scenario(name).sample(n, rng())


@pytest.mark.parametrize("name", ["pt", "pet", "hs"])
def test_traffic_area_limit(name: str) -> None:
    sc = make_scenario(name)
    assert sc.sample(59, rng()).n_humans == 59  # 59 * 0.283 m^2 < 40 % of 42 m^2
    for seed in range(4):  # HS refuses before drawing CC or PT
        with pytest.raises(ValueError, match=r"n_humans=60 .*40 % of the 14 x 3 m lane"):
            sc.sample(60, rng(seed))


@pytest.mark.parametrize(("name", "n", "match"), [
    ("cc", 200, "scenario 'cc': cannot fit n_humans=200"),
    ("ccso", 200, "scenario 'ccso': cannot fit n_humans=200"),
    ("rc", 200, r"scenario 'rc': n_humans=200 .*at most 139"),
    ("rc", 125, "scenario 'rc': cannot fit n_humans=125"),
    ("cn", 2000, "scenario 'cn': n_humans=2000 cannot fit"),
])
def test_overfull_crowds_raise(name: str, n: int, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_scenario(name).sample(n, rng())


def test_bad_rng_and_update_shapes() -> None:
    sc = make_scenario("cc")
    with pytest.raises(ValueError, match="Generator"):
        sc.sample(3, np.random.RandomState(0))  # type: ignore[arg-type]
    layout = sc.sample(3, rng())
    with pytest.raises(ValueError, match=r"position must be a float ndarray of shape \(3, 2\)"):
        sc.update(layout, np.zeros((4, 2)), None, rng())
    with pytest.raises(ValueError, match="float ndarray"):
        sc.update(layout, np.zeros((3, 2), dtype=int), None, rng())
    with pytest.raises(ValueError, match="velocity"):
        sc.update(layout, layout.position.copy(), np.zeros(3), rng())
    with pytest.raises(ValueError, match="'cc' or 'pt'"):
        make_scenario("hs").update(make_scenario("rc").sample(3, rng()), np.zeros((3, 2)),
                                   None, rng())


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_update_is_a_no_op_beyond_the_trigger_distance(name):
    """The batched env skips update() for episodes where no human is within its trigger."""
    sc = make_scenario(name)
    for seed in range(5):
        rng = np.random.default_rng(seed)
        layout = sc.sample(6, rng)
        trigger = sc.trigger_distance(layout)
        assert trigger.shape == (6,)
        # every human exactly 0.5 m beyond its trigger distance (or anywhere if -inf)
        direction = rng.normal(size=(6, 2))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        reach = np.where(np.isfinite(trigger), trigger + 0.5, 5.0)
        position = layout.goal + reach[:, None] * direction
        before = layout.copy()
        moved = sc.update(layout, position.copy(), np.zeros((6, 2)), rng)
        assert not moved.any()
        np.testing.assert_array_equal(layout.goal, before.goal)
        np.testing.assert_array_equal(layout.goals, before.goals)
