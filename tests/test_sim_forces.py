"""Hand-computed single-substep expectations for SFM, HSFM and obstacle forces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from socialzoo.sim import rollout
from socialzoo.sim.fastexp import exp_array
from socialzoo.sim.forces import pair_force

A, B, C, D, K1, K2, MASS, TAU = 2000.0, 0.08, 120.0, 0.6, 1.2e5, 2.4e5, 75.0, 0.5
DT = 0.01


def two_agents(p1, v1, p2=(0.0, 0.0), v2=(0.0, 0.0), v_max=1000.0, goals=None):
    """Two agents with goals on their own position (no desired force) unless given."""
    position = np.array([p1, p2], float)
    return {
        "position": position,
        "velocity": np.array([v1, v2], float),
        "goal": position.copy() if goals is None else np.array(goals, float),
        "radius": np.array([0.3, 0.3]),
        "v_max": np.array([v_max, v_max]),
    }


def test_fast_exp_within_one_ulp_of_libm():
    x = np.random.default_rng(0).uniform(-708.0, 709.0, 200_000)
    x = np.concatenate([x, [0.0, -1e-300, 1e-12, -5.0, 7.5]])
    ulps = np.abs(exp_array(x) - np.exp(x)) / np.spacing(np.exp(x))
    assert ulps.max() <= 1.0


def test_pair_force_far_apart_radial_and_tangential_parts():
    # agent i at (0,0), j at (1,0): d = 1, r_ij = 0.6, x = -0.4, n = (-1, 0), t = (0, -1)
    vi, vj = (0.0, 0.2), (0.0, -0.1)
    fx, fy = pair_force(0.0, 0.0, *vi, 1.0, 0.0, *vj, 0.6, A, B, C, D, K1, K2)
    radial = A * math.exp(-0.4 / B)  # no compression: no overlap
    tangential = C * math.exp(-0.4 / D)  # friction inactive
    assert fx == pytest.approx(-radial, rel=1e-14)
    assert fy == pytest.approx(-tangential, rel=1e-14)


def test_pair_force_overlapping_adds_compression_and_friction():
    # d = 0.5 < 0.6: x = 0.1; n = (-1, 0), t = (0, -1); dv_t = (v_j - v_i).t = 0.3
    vi, vj = (0.0, 0.2), (0.0, -0.1)
    fx, fy = pair_force(0.0, 0.0, *vi, 0.5, 0.0, *vj, 0.6, A, B, C, D, K1, K2)
    radial = A * math.exp(0.1 / B) + K1 * 0.1
    tangential = C * math.exp(0.1 / D) + K2 * 0.1 * 0.3
    assert fx == pytest.approx(-radial, rel=1e-14)
    assert fy == pytest.approx(-tangential, rel=1e-14)


def test_pair_force_is_antisymmetric():
    f_ij = pair_force(0.1, 0.2, 0.3, -0.4, 0.7, 0.1, -0.2, 0.5, 0.6, A, B, C, D, K1, K2)
    f_ji = pair_force(0.7, 0.1, -0.2, 0.5, 0.1, 0.2, 0.3, -0.4, 0.6, A, B, C, D, K1, K2)
    assert f_ij == (-f_ji[0], -f_ji[1])


@pytest.mark.parametrize("distance", [1.0, 0.5])
def test_sfm_one_substep_euler_update(distance):
    init = two_agents((0.0, 0.0), (0.0, 0.2), (distance, 0.0), (0.0, -0.1))
    out = rollout("sfm", init, 1, dt=DT)
    x = 0.6 - distance
    overlap = max(x, 0.0)
    radial = A * math.exp(x / B) + K1 * overlap
    tangential = C * math.exp(x / D) + K2 * overlap * 0.3
    force = np.array([-radial, -tangential])
    # position uses the old velocity, then velocity += F/m dt
    np.testing.assert_allclose(out["position"][1, 0], [0.0, 0.2 * DT], rtol=0, atol=1e-15)
    np.testing.assert_allclose(out["velocity"][1, 0], np.array([0.0, 0.2]) + force / MASS * DT,
                               rtol=1e-12)
    np.testing.assert_allclose(out["velocity"][1, 1], np.array([0.0, -0.1]) - force / MASS * DT,
                               rtol=1e-12)


def test_sfm_desired_force_and_speed_clip():
    # lone agent at rest, goal 5 m along +x: F = m (v0 e - v)/tau -> dv = dt/tau * v0
    init = {"position": [[0.0, 0.0]], "velocity": [[0.0, 0.0]], "goal": [[5.0, 0.0]],
            "radius": [0.3], "v_max": [1.0]}
    out = rollout("sfm", init, 1, dt=DT)
    np.testing.assert_allclose(out["velocity"][1, 0], [DT / TAU, 0.0], rtol=1e-14)
    # with a huge dt the new speed would be 2 m/s: it is clipped to v0 = 1
    out = rollout("sfm", init, 1, dt=1.0)
    np.testing.assert_allclose(out["velocity"][1, 0], [1.0, 0.0], rtol=1e-14)


def test_sfm_no_desired_force_within_radius_of_goal():
    init = {"position": [[0.0, 0.0]], "velocity": [[0.2, 0.0]], "goal": [[0.25, 0.0]],
            "radius": [0.3], "v_max": [1.0]}
    out = rollout("sfm", init, 1, dt=DT)
    np.testing.assert_allclose(out["velocity"][1, 0], [0.2, 0.0], rtol=0, atol=0)


def _hsfm_expected(init, variant, k_o=1.0, k_d=500.0, alpha=3.0, k_lambda=0.1):
    """One HSFM substep for agent 0 computed with numpy from the paper's equations."""
    p = np.asarray(init["position"], float)
    v = np.asarray(init["velocity"], float)
    th = float(init["heading"][0])
    om = float(init["angular_velocity"][0])
    r = 0.3
    e = np.asarray(init["goal"][0], float) - p[0]
    v_d = e / np.linalg.norm(e)  # v0 = 1
    f_d = MASS * (v_d - v[0]) / TAU
    d = np.linalg.norm(p[0] - p[1])
    n = (p[0] - p[1]) / d
    t = np.array([-n[1], n[0]])
    x = 0.6 - d
    f_soc = (A * np.exp(x / B)) * n + (C * np.exp(x / D)) * t
    r_f = np.array([np.cos(th), np.sin(th)])
    r_o = np.array([-np.sin(th), np.cos(th)])
    v_body = np.array([v[0] @ r_f, v[0] @ r_o])
    u_f = (f_d + f_soc) @ r_f
    u_o = k_o * f_soc @ r_o - k_d * v_body[1]
    drive = f_d + f_soc if variant == "hsfm" else f_d
    mag = np.linalg.norm(drive)
    inertia = 0.5 * MASS * r * r
    k_th = inertia * k_lambda * mag
    k_om = inertia * (1 + alpha) * np.sqrt(k_lambda * mag / alpha)
    err = (th - np.arctan2(drive[1], drive[0]) + np.pi) % (2 * np.pi) - np.pi
    torque = -k_th * err - k_om * om
    new_th = th + om * DT
    new_vb = v_body + np.array([u_f, u_o]) / MASS * DT
    new_om = om + torque / inertia * DT
    rot = np.array([[np.cos(new_th), -np.sin(new_th)], [np.sin(new_th), np.cos(new_th)]])
    return p[0] + v[0] * DT, new_th, new_om, rot @ new_vb


@pytest.mark.parametrize("variant", ["hsfm", "hsfm_original"])
def test_hsfm_one_substep_forces_and_torque(variant):
    # agent 0 heads +x toward a goal up-right; agent 1 sits close on its left-front
    init = two_agents((0.0, 0.0), (0.3, 0.1), (0.4, 0.5), (0.0, 0.0),
                      goals=[(5.0, 2.0), (0.4, 0.5)])
    init["v_max"] = np.array([1.0, 1.0])
    init["heading"] = np.array([0.2, 0.0])
    init["angular_velocity"] = np.array([0.1, 0.0])
    out = rollout(variant, init, 1, dt=DT)
    pos, th, om, vel = _hsfm_expected(init, variant)
    np.testing.assert_allclose(out["position"][1, 0], pos, rtol=1e-14)
    assert out["heading"][1, 0] == pytest.approx(th, rel=1e-14)
    assert out["angular_velocity"][1, 0] == pytest.approx(om, rel=1e-10)
    np.testing.assert_allclose(out["velocity"][1, 0], vel, rtol=1e-10)


def test_hsfm_variants_differ_only_in_heading_reference():
    init = two_agents((0.0, 0.0), (0.3, 0.1), (0.4, 0.5), (0.0, 0.0),
                      goals=[(5.0, 2.0), (0.4, 0.5)])
    init["v_max"] = np.array([1.0, 1.0])
    init["heading"] = np.array([0.2, 0.0])
    modified = rollout("hsfm", init, 1, dt=DT)
    original = rollout("hsfm_original", init, 1, dt=DT)
    # torque differs, so omega differs; position and forward/orthogonal forces do not
    assert modified["angular_velocity"][1, 0] != original["angular_velocity"][1, 0]
    np.testing.assert_array_equal(modified["position"][1], original["position"][1])
    np.testing.assert_array_equal(modified["velocity"][1], original["velocity"][1])


def _lone(position, velocity, goal=None):
    return {"position": [position], "velocity": [velocity],
            "goal": [position if goal is None else goal], "radius": [0.3], "v_max": [1000.0]}


def test_obstacle_force_next_to_circle():
    # circle at origin, R = 0.5; agent at (0, 1): w = (0, 0.5), n = (0, 1), t = (-1, 0)
    # x = 0.3 - 0.5 = -0.2; v = (0.3, 0): dv = -(v.t) = 0.3
    out = rollout("sfm", _lone((0.0, 1.0), (0.3, 0.0)), 1, dt=DT,
                  obstacles=[{"type": "circle", "center": (0, 0), "radius": 0.5}])
    radial = A * math.exp(-0.2 / B)
    tangential = -C * math.exp(-0.2 / D) * 0.3
    force = radial * np.array([0.0, 1.0]) + tangential * np.array([-1.0, 0.0])
    np.testing.assert_allclose(out["velocity"][1, 0], np.array([0.3, 0.0]) + force / MASS * DT,
                               rtol=1e-13)


def test_obstacle_force_next_to_segment_overlapping():
    # wall y = 0 from x=-1..1; agent at (0.5, 0.2) overlaps: d = 0.2, x = 0.1
    # n = (0, 1), t = (-1, 0); v = (0.1, -0.2): dv = -(v.t) = 0.1
    out = rollout("sfm", _lone((0.5, 0.2), (0.1, -0.2)), 1, dt=DT,
                  obstacles=[{"type": "segment", "a": (-1, 0), "b": (1, 0)}])
    radial = A * math.exp(0.1 / B) + K1 * 0.1
    tangential = (-C * math.exp(0.1 / D) - K2 * 0.1) * 0.1
    force = np.array([-tangential, radial])
    np.testing.assert_allclose(out["velocity"][1, 0], np.array([0.1, -0.2]) + force / MASS * DT,
                               rtol=1e-12)


def test_polygon_gives_one_force_from_its_closest_point():
    square = [(1.0, -1.0), (3.0, -1.0), (3.0, 1.0), (1.0, 1.0)]
    poly = rollout("sfm", _lone((0.0, 0.0), (0.0, 0.0)), 1, dt=DT,
                   obstacles=[{"type": "polygon", "vertices": square}])
    # the closest point is (1, 0) on the left edge, as for a lone wall segment there
    wall = rollout("sfm", _lone((0.0, 0.0), (0.0, 0.0)), 1, dt=DT,
                   obstacles=[{"type": "segment", "a": (1.0, -1.0), "b": (1.0, 1.0)}])
    np.testing.assert_array_equal(poly["velocity"][1], wall["velocity"][1])
    assert poly["velocity"][1, 0, 0] < 0.0  # pushed away, along -x


def test_obstacle_forces_sum_or_mean():
    circles = [{"type": "circle", "center": (1.0, 0.0), "radius": 0.2},
               {"type": "circle", "center": (-1.0, 0.5), "radius": 0.2}]
    init = _lone((0.0, 0.0), (0.0, 0.0))
    summed = rollout("sfm", init, 1, dt=DT, obstacles=circles)["velocity"][1, 0]
    mean = rollout("sfm", init, 1, dt=DT, obstacles=circles,
                   params={"obstacle_force": "mean"})["velocity"][1, 0]
    np.testing.assert_allclose(mean, summed / 2.0, rtol=1e-14)


def test_hsfm_sees_obstacle_forces():
    obstacles = [{"type": "circle", "center": (0.0, 1.0), "radius": 0.5}]
    init = {"position": [[0.0, 0.0]], "velocity": [[0.5, 0.0]], "goal": [[5.0, 0.0]],
            "radius": [0.3], "v_max": [1.0], "heading": [0.0]}
    free = rollout("hsfm", init, 5, dt=DT)
    walled = rollout("hsfm", init, 5, dt=DT, obstacles=obstacles)
    assert walled["velocity"][-1, 0, 1] < free["velocity"][-1, 0, 1]  # pushed toward -y
