"""Tests of socialzoo.metrics against hand-built trajectories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from socialzoo.metrics import (
    ALL_TRIAL_METRICS,
    METRIC_NAMES,
    SUCCESS_ONLY_METRICS,
    EpisodeRecord,
    aggregate,
    episode_metrics,
    summarize,
    t_quantile_975,
)

DT = 0.25
R = 0.3


def record_from_velocities(
    velocities: np.ndarray,
    start=(0.0, 0.0),
    goal=None,
    human_position: np.ndarray | None = None,
    human_radius: np.ndarray | None = None,
    rewards: np.ndarray | None = None,
    min_step_distance: np.ndarray | None = None,
    outcome: str = "success",
    v0=(0.0, 0.0),
) -> EpisodeRecord:
    """Holonomic robot: executed velocities v_1..v_T, positions integrated exactly."""
    v = np.asarray(velocities, dtype=np.float64)
    t = v.shape[0]
    pos = np.concatenate([np.zeros((1, 2)), np.cumsum(v * DT, axis=0)]) + np.asarray(start)
    vel = np.concatenate([np.asarray(v0, dtype=np.float64)[None], v])
    if human_position is None:
        human_position = np.full((t + 1, 1, 2), 100.0)
        human_radius = np.array([R])
    if min_step_distance is None:
        d = np.linalg.norm(human_position - pos[:, None], axis=2) - human_radius - R
        min_step_distance = d[1:].min(axis=1) if d.shape[1] else np.full(t, np.inf)
    return EpisodeRecord(
        dt=DT,
        robot_position=pos,
        robot_velocity=vel,
        human_position=human_position,
        human_radius=human_radius,
        robot_radius=R,
        robot_start=np.asarray(start, dtype=np.float64),
        robot_goal=pos[-1] if goal is None else np.asarray(goal, dtype=np.float64),
        rewards=np.zeros(t) if rewards is None else rewards,
        min_step_distance=min_step_distance,
        outcome=outcome,
    )


def straight_cc_run() -> EpisodeRecord:
    """CC geometry: (0, -7) -> (0, 7) at 1 m/s from rest; success after 55 steps
    (y = 6.75, 0.25 m < r_robot from the goal)."""
    v = np.tile([0.0, 1.0], (55, 1))
    rewards = np.zeros(55)
    rewards[-1] = 1.0
    return record_from_velocities(v, start=(0.0, -7.0), goal=(0.0, 7.0), rewards=rewards)


def test_straight_14m_run():
    m = episode_metrics(straight_cc_run())
    assert list(m) == list(METRIC_NAMES)
    assert m["success"] == 1.0 and m["collision"] == 0.0 and m["timeout"] == 0.0
    assert m["time_to_goal"] == pytest.approx(13.75)
    assert m["path_length"] == pytest.approx(13.75)
    assert m["average_speed"] == pytest.approx(1.0)
    assert m["average_acceleration"] == pytest.approx(0.0, abs=1e-12)
    assert m["average_jerk"] == pytest.approx(0.0, abs=1e-12)
    # path (13.75) shorter than l = 14 (the goal radius): SPL = l / max(l, path) = 1
    assert m["spl"] == pytest.approx(1.0)
    assert m["discounted_return"] == pytest.approx(0.9 ** (0.25 * 54))


def test_start_from_rest_counts_only_when_asked():
    m = episode_metrics(straight_cc_run(), include_initial_velocity=True)
    # v_0 = 0 then 55 samples at 1 m/s: accelerations [4, 0 x 54], jerks [-16, 0 x 53]
    assert m["average_speed"] == pytest.approx(55 / 56)
    assert m["average_acceleration"] == pytest.approx(4.0 / 55)
    assert m["average_jerk"] == pytest.approx(16.0 / 54)


def test_spl_of_a_detour():
    # (0,0) -> up 2 m -> right 3 m -> down 2 m = 7 m for a 3 m straight line
    v = np.array([[0.0, 1.0]] * 8 + [[1.0, 0.0]] * 12 + [[0.0, -1.0]] * 8)
    rec = record_from_velocities(v, goal=(3.0, 0.0))
    m = episode_metrics(rec)
    assert m["path_length"] == pytest.approx(7.0)
    assert m["spl"] == pytest.approx(3.0 / 7.0)
    # two 90-degree turns: |dv| = sqrt(2) -> |a| = 4 sqrt(2), over 27 accelerations
    assert m["average_acceleration"] == pytest.approx(2 * 4 * math.sqrt(2) / 27)


def test_known_acceleration_step():
    v = np.array([[0.5, 0.0]] * 4 + [[1.0, 0.0]] * 4)
    m = episode_metrics(record_from_velocities(v))
    # accelerations (7): one of 0.5 / 0.25 = 2 m/s^2; jerks (6): +8 and -8 m/s^3
    assert m["average_speed"] == pytest.approx(0.75)
    assert m["average_acceleration"] == pytest.approx(2.0 / 7)
    assert m["average_jerk"] == pytest.approx(16.0 / 6)
    assert m["path_length"] == pytest.approx(4 * 0.5 * DT + 4 * 1.0 * DT)  # 1.5 m
    assert m["time_to_goal"] == pytest.approx(2.0)


def test_too_short_for_jerk_is_nan():
    m = episode_metrics(record_from_velocities(np.array([[1.0, 0.0], [1.0, 0.0]])))
    assert m["average_acceleration"] == pytest.approx(0.0)
    assert math.isnan(m["average_jerk"])


def passing_human_record(**kw) -> EpisodeRecord:
    """Robot (0,0) -> (4,0) at 1 m/s; a human walks (4,1) -> (0,1) at 1 m/s.

    At sample i the centres are |4 - 0.5 i| apart in x and 1 m in y; the surface
    distance is sqrt((4 - 0.5 i)^2 + 1) - 0.6, smallest (0.4 m) at i = 8.
    """
    t = 16
    i = np.arange(t + 1)
    human = np.stack([4.0 - 0.25 * i, np.ones(t + 1)], axis=1)[:, None, :]
    far = np.full((t + 1, 1, 2), 50.0)  # a second human, always far away
    return record_from_velocities(
        np.tile([1.0, 0.0], (t, 1)),
        human_position=np.concatenate([human, far], axis=1),
        human_radius=np.array([R, R]),
        **kw,
    )


def test_space_compliance_with_a_passing_human():
    m = episode_metrics(passing_human_record())
    # only sample 8 (0.4 m) is under 0.5 m; samples 7 and 9 are at sqrt(1.25) - 0.6
    assert math.sqrt(1.25) - 0.6 > 0.5
    assert m["space_compliance"] == pytest.approx(15 / 16)
    assert m["min_distance"] == pytest.approx(0.4)
    expected = [math.sqrt((4 - 0.5 * k) ** 2 + 1) - 0.6 for k in range(1, 17)]
    assert m["mean_distance"] == pytest.approx(sum(expected) / 16)
    # a 1.2 m personal space: compliant where sqrt(dx^2 + 1) >= 1.8, i.e. |dx| >= 1.4967
    m2 = episode_metrics(passing_human_record(), compliance_distance=1.2)
    n_ok = sum(abs(4 - 0.5 * k) >= math.sqrt(1.8**2 - 1) for k in range(1, 17))
    assert n_ok == 11
    assert m2["space_compliance"] == pytest.approx(n_ok / 16)


def test_min_distance_uses_the_substeps():
    rec = passing_human_record()
    rec.min_step_distance[7] = 0.31  # the env saw a closer substep than the samples
    assert episode_metrics(rec)["min_distance"] == pytest.approx(0.31)


def test_collision_gives_zero_min_distance_and_nan_success_metrics():
    # robot drives into a standing human at (2, 0): contact when centres are 0.6 apart
    t = 6
    human = np.tile([2.0, 0.0], (t + 1, 1))[:, None, :]
    rewards = np.zeros(t)
    rewards[-1] = -0.25
    rec = record_from_velocities(np.tile([1.0, 0.0], (t, 1)), goal=(5.0, 0.0),
                                 human_position=human, human_radius=np.array([R]),
                                 rewards=rewards, outcome="collision")
    assert rec.min_step_distance.min() < 0  # 1.5 m travelled: overlap at the last sample
    m = episode_metrics(rec)
    assert m["collision"] == 1.0 and m["success"] == 0.0 and m["timeout"] == 0.0
    assert m["min_distance"] == 0.0
    assert m["spl"] == 0.0
    assert m["discounted_return"] == pytest.approx(-0.25 * 0.9 ** (0.25 * 5))
    for name in SUCCESS_ONLY_METRICS:
        if name != "min_distance":
            assert math.isnan(m[name]), name
    for name in ALL_TRIAL_METRICS:
        assert math.isfinite(m[name]), name


def test_timeout_keeps_the_closest_approach():
    m = episode_metrics(passing_human_record(outcome="timeout", goal=(10.0, 0.0)))
    assert m["timeout"] == 1.0 and m["spl"] == 0.0
    assert m["min_distance"] == pytest.approx(0.4)
    assert math.isnan(m["time_to_goal"]) and math.isnan(m["space_compliance"])


def test_discounted_return_by_hand():
    rewards = np.array([0.0, 0.0, -0.05, 1.0])
    rec = record_from_velocities(np.tile([1.0, 0.0], (4, 1)), rewards=rewards)
    # sum_i 0.9^(0.25 i) r_i: the first reward undiscounted, exponent i * dt * v_max
    hand = -0.05 * 0.9**0.5 + 1.0 * 0.9**0.75
    assert episode_metrics(rec)["discounted_return"] == pytest.approx(hand, rel=1e-12)
    assert hand == pytest.approx(0.876587, abs=1e-6)  # 0.9^0.75 - 0.05 * 0.9^0.5
    fast = -0.05 * 0.9**1.0 + 0.9**1.5  # v_max = 2 m/s doubles every exponent
    assert episode_metrics(rec, v_max=2.0)["discounted_return"] == pytest.approx(fast)
    assert episode_metrics(rec, gamma=1.0)["discounted_return"] == pytest.approx(0.95)
    one = record_from_velocities(np.array([[1.0, 0.0]]), rewards=np.array([1.0]))
    assert episode_metrics(one)["discounted_return"] == 1.0


def test_no_humans():
    t = 8
    rec = record_from_velocities(np.tile([1.0, 0.0], (t, 1)),
                                 human_position=np.zeros((t + 1, 0, 2)),
                                 human_radius=np.zeros(0),
                                 min_step_distance=np.full(t, np.inf))
    m = episode_metrics(rec)
    assert math.isnan(m["min_distance"]) and math.isnan(m["mean_distance"])
    assert m["space_compliance"] == 1.0
    assert m["success"] == 1.0 and m["path_length"] == pytest.approx(2.0)
    agg = aggregate([m, m])
    assert agg["min_distance"]["count"] == 0 and math.isnan(agg["min_distance"]["mean"])
    assert agg["space_compliance"]["mean"] == 1.0
    assert agg["path_length"]["count"] == 2


def test_t_quantiles():
    assert t_quantile_975(1) == pytest.approx(12.706205)
    assert t_quantile_975(2) == pytest.approx(4.302653)
    assert t_quantile_975(30) == pytest.approx(2.042272)
    assert t_quantile_975(40) == pytest.approx(2.021075, abs=1e-6)
    assert t_quantile_975(99) == pytest.approx(1.984217, abs=1e-6)
    assert t_quantile_975(10**6) == pytest.approx(1.959966, abs=1e-6)
    qs = [t_quantile_975(d) for d in range(1, 200)]
    assert all(a > b for a, b in zip(qs, qs[1:], strict=False))
    with pytest.raises(ValueError):
        t_quantile_975(0)


def test_summarize_known_numbers():
    s = summarize([10.0, 12.0, 14.0])
    assert s["mean"] == pytest.approx(12.0) and s["std"] == pytest.approx(2.0)
    assert s["ci95"] == pytest.approx(4.302653 * 2.0 / math.sqrt(3))
    assert s["count"] == 3
    one = summarize([5.0, math.nan])
    assert one["count"] == 1 and one["mean"] == 5.0 and math.isnan(one["ci95"])
    assert summarize([])["count"] == 0


def test_aggregate_follows_the_study_rule():
    base = {k: 0.0 for k in METRIC_NAMES}
    rows = []
    for success, ttg, md, spl, ret in [(1, 10.0, 0.2, 1.0, 0.5), (1, 12.0, 0.4, 0.5, 0.6),
                                       (1, 14.0, 0.6, 0.9, 0.7), (0, math.nan, 0.0, 0.0, -0.2)]:
        row = dict(base, success=float(success), collision=float(1 - success),
                   time_to_goal=ttg, min_distance=md, spl=spl, discounted_return=ret)
        rows.append(row)
    agg = aggregate(rows)
    assert set(agg) == set(METRIC_NAMES)
    # all trials: success rate 0.75, std 0.5, n = 4
    assert agg["success"]["mean"] == pytest.approx(0.75)
    assert agg["success"]["ci95"] == pytest.approx(3.182446 * 0.5 / 2.0)
    assert agg["collision"]["mean"] == pytest.approx(0.25)
    assert agg["spl"]["mean"] == pytest.approx(0.6) and agg["spl"]["count"] == 4
    assert agg["discounted_return"]["mean"] == pytest.approx(0.4)
    # successful episodes only: the collision's min_distance 0 is left out
    assert agg["time_to_goal"]["mean"] == pytest.approx(12.0)
    assert agg["time_to_goal"]["ci95"] == pytest.approx(4.302653 * 2.0 / math.sqrt(3))
    assert agg["min_distance"]["mean"] == pytest.approx(0.4)
    assert agg["min_distance"]["count"] == 3


def test_aggregate_of_real_episodes():
    rows = [episode_metrics(straight_cc_run()), episode_metrics(passing_human_record()),
            episode_metrics(passing_human_record(outcome="timeout", goal=(9.0, 0.0)))]
    agg = aggregate(rows)
    assert agg["success"]["mean"] == pytest.approx(2 / 3)
    assert agg["timeout"]["mean"] == pytest.approx(1 / 3)
    assert agg["time_to_goal"]["mean"] == pytest.approx((13.75 + 4.0) / 2)
    assert agg["time_to_goal"]["count"] == 2
    assert agg["spl"]["mean"] == pytest.approx((1.0 + 1.0 + 0.0) / 3)


def test_aggregate_errors():
    with pytest.raises(ValueError, match="at least one"):
        aggregate([])
    with pytest.raises(ValueError, match="keys"):
        aggregate([{"success": 1.0, "spl": 1.0}, {"success": 1.0}])
    with pytest.raises(ValueError, match="success"):
        aggregate([{"time_to_goal": 3.0}])
    with pytest.raises(ValueError, match="numeric"):
        aggregate([{"success": "yes"}])


@pytest.mark.parametrize(
    "field, value",
    [
        ("robot_position", np.zeros((5, 2))),
        ("robot_velocity", np.zeros((9, 3))),
        ("human_position", np.zeros((9, 2, 2))),
        ("human_radius", np.zeros((1, 1))),
        ("robot_start", np.zeros(3)),
        ("robot_goal", np.zeros((1, 2))),
        ("min_step_distance", np.zeros(7)),
    ],
)
def test_inconsistent_shapes_name_the_field(field, value):
    good = record_from_velocities(np.tile([1.0, 0.0], (8, 1)))
    kwargs = {k: getattr(good, k) for k in good.__dataclass_fields__}
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        EpisodeRecord(**kwargs)


def test_bad_values():
    good = record_from_velocities(np.tile([1.0, 0.0], (4, 1)))
    kwargs = {k: getattr(good, k) for k in good.__dataclass_fields__}
    with pytest.raises(ValueError, match="outcome"):
        EpisodeRecord(**dict(kwargs, outcome="crash"))
    with pytest.raises(ValueError, match="dt"):
        EpisodeRecord(**dict(kwargs, dt=0.0))
    with pytest.raises(ValueError, match="rewards"):
        EpisodeRecord(**dict(kwargs, rewards=np.zeros(0), robot_position=np.zeros((1, 2)),
                             robot_velocity=np.zeros((1, 2)),
                             human_position=np.zeros((1, 1, 2)), min_step_distance=[]))
    bad = good.robot_position.copy()
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match="robot_position"):
        EpisodeRecord(**dict(kwargs, robot_position=bad))
    with pytest.raises(ValueError, match="gamma"):
        episode_metrics(good, gamma=1.5)
    good.outcome = "lost"  # a record mutated after construction is checked again
    with pytest.raises(ValueError, match="outcome"):
        episode_metrics(good)


def test_record_converts_lists_to_float64():
    rec = EpisodeRecord(dt=0.25, robot_position=[[0, 0], [0, 1]],
                        robot_velocity=[[0, 0], [0, 4]], human_position=[[[3, 0]], [[3, 0]]],
                        human_radius=[0.3], robot_radius=0.3, robot_start=[0, 0],
                        robot_goal=[0, 1], rewards=[1], min_step_distance=[2.0],
                        outcome="success")
    assert rec.robot_position.dtype == np.float64 and rec.n_steps == 1 and rec.n_humans == 1
    m = episode_metrics(rec)
    assert m["average_speed"] == pytest.approx(4.0)
    assert m["min_distance"] == pytest.approx(min(2.0, math.hypot(3, 1) - 0.6))
