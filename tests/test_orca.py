"""ORCA (RVO2 semantics): hand-worked half-planes and LP results, behaviour, properties.

Half-plane convention (RVO2's ORCA lines): a row (px, py, dx, dy); a velocity v is
admissible when det(d, p - v) <= 0, i.e. on the left of the directed line, whose left
normal n = (-dy, dx) is the outward normal of the velocity obstacle.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from socialzoo.sim import MODELS, CrowdState, Drive, RobotState, make_model, rollout
from socialzoo.sim.obstacles import pack_obstacles
from socialzoo.sim.orca import OrcaModel, orca_solve, orca_velocity
from socialzoo.sim.orca_obstacles import build_orca_obstacles

R = 0.3  # human radius (m)
RI = R + 0.01  # inflated radius inside ORCA (m)
TAU = 5.0  # time horizons (s)
DT = 0.01  # substep (s)


def violation(lines: np.ndarray, v: np.ndarray) -> np.ndarray:
    """det(d, p - v) per line: > 0 where v lies outside the half-plane."""
    return lines[:, 2] * (lines[:, 1] - v[1]) - lines[:, 3] * (lines[:, 0] - v[0])


def normal(line: np.ndarray) -> np.ndarray:
    return np.array([-line[3], line[2]])


def crowd(position, goal, velocity=None, radius=R, v_max=1.0) -> dict:
    position = np.asarray(position, dtype=np.float64)
    n = position.shape[0]
    return {
        "position": position,
        "velocity": np.zeros((n, 2)) if velocity is None else np.asarray(velocity, float),
        "goal": np.asarray(goal, dtype=np.float64),
        "radius": np.full(n, radius),
        "v_max": np.full(n, v_max),
    }


# -- hand-worked half-planes and linear programs -----------------------------------------


def test_head_on_pair_half_plane_and_velocity():
    """A at (-2, 0) moving +x at 1 m/s meets B at (2, 0) moving -x: relative position
    (4, 0), relative velocity (2, 0) on the cone's axis (det = 0): RVO2 projects on the
    right leg. With c = 0.62 and l = sqrt(16 - c^2) the leg direction is (-l/4, c/4),
    u = (rv.d) d - rv = (l^2/8 - 2, -l c/8) and the line point v + u/2 = (l^2/16, -l c/16)."""
    c = 2 * RI
    leg = math.sqrt(16.0 - c * c)
    sol_a = orca_solve((-2.0, 0.0), (1.0, 0.0), (1.0, 0.0), R, 1.0, [(2.0, 0.0)], [(-1.0, 0.0)],
                       [R], dt=DT)
    assert sol_a.lines.shape == (1, 4) and sol_a.n_obstacle_lines == 0
    np.testing.assert_allclose(sol_a.lines[0], [leg * leg / 16, -leg * c / 16, -leg / 4, c / 4],
                               atol=1e-14)
    # the preferred velocity (1, 0) violates it: projected onto the line
    point, d = sol_a.lines[0, :2], sol_a.lines[0, 2:]
    expected = point + np.dot(d, np.array([1.0, 0.0]) - point) * d
    np.testing.assert_allclose(sol_a.velocity, expected, atol=1e-14)
    assert sol_a.feasible and sol_a.velocity[1] < 0  # A swerves to its right (-y)
    # B is the mirror image: it swerves to its own right (+y)
    sol_b = orca_solve((2.0, 0.0), (-1.0, 0.0), (-1.0, 0.0), R, 1.0, [(-2.0, 0.0)], [(1.0, 0.0)],
                       [R], dt=DT)
    np.testing.assert_allclose(sol_b.velocity, -sol_a.velocity, atol=1e-14)


def _vo_projection(rel_pos, rel_vel, combined_radius, tau):
    """u from the geometric definition, independently of RVO2's formulas.

    The truncated cone VO = {w : |w t - p| < c for some t in (0, tau]} is convex; its
    support function is finite exactly for unit normals n with p.n <= -c, where
    h(n) = (p.n + c) / tau. With g(n) = h(n) - w.n, the smallest displacement from w to
    the boundary is u = g(n*) n* at the minimiser n* of g (the outward normal there):
    g(n*) > 0 from inside (push out), < 0 from outside (room left). Solved on a fine
    angle grid, then refined.
    """
    p = np.asarray(rel_pos, dtype=np.float64)
    w = np.asarray(rel_vel, dtype=np.float64)
    inside = any(np.linalg.norm(w * t - p) < combined_radius
                 for t in np.linspace(1e-6, tau, 20001))

    def gap(theta):
        n = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        pn = n @ p
        return np.where(pn <= -combined_radius, (pn + combined_radius) / tau - n @ w, np.inf)

    theta = np.linspace(-np.pi, np.pi, 400001)
    best = theta[np.argmin(gap(theta))]
    for width in (1e-4, 1e-7, 1e-10):
        grid = np.linspace(best - width, best + width, 2001)
        best = grid[np.argmin(gap(grid))]
    n = np.array([math.cos(best), math.sin(best)])
    return float(gap(np.array(best))) * n, n, inside


def test_crossing_pair_matches_the_geometric_velocity_obstacle():
    """A moving +x, B crossing from below (+y), asymmetric: RVO2's u (cut-off circle or
    leg) equals the projection on the truncated cone computed from its definition."""
    pa, va = np.array([-2.0, 0.2]), np.array([1.0, 0.0])
    pb, vb = np.array([0.4, -2.3]), np.array([0.0, 1.0])
    sol = orca_solve(pa, va, va, R, 1.0, [pb], [vb], [R], dt=DT)
    u, n, inside = _vo_projection(pb - pa, va - vb, 2 * RI, TAU)
    assert inside  # they are on a collision course within the horizon
    line = sol.lines[0]
    np.testing.assert_allclose(line[:2], va + 0.5 * u, atol=1e-8)
    np.testing.assert_allclose(normal(line), n, atol=1e-8)
    assert violation(sol.lines, sol.velocity)[0] <= 1e-12
    # the same geometry seen by B gives the opposite half of the avoidance
    sol_b = orca_solve(pb, vb, vb, R, 1.0, [pa], [va], [R], dt=DT)
    np.testing.assert_allclose(sol_b.lines[0, :2], vb - 0.5 * u, atol=1e-8)
    np.testing.assert_allclose(normal(sol_b.lines[0]), -n, atol=1e-8)


def test_crossing_pair_far_apart_is_outside_the_cone():
    """A relative velocity outside the truncated cone: the line lets A move up to half
    the distance toward the cone; the preferred velocity is admissible and kept."""
    pa, va = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    pb, vb = np.array([3.0, 3.0]), np.array([0.0, -0.2])
    sol = orca_solve(pa, va, va, R, 1.0, [pb], [vb], [R], dt=DT)
    u, n, inside = _vo_projection(pb - pa, va - vb, 2 * RI, TAU)
    assert not inside
    np.testing.assert_allclose(sol.lines[0, :2], va + 0.5 * u, atol=1e-8)
    np.testing.assert_allclose(normal(sol.lines[0]), n, atol=1e-8)
    np.testing.assert_array_equal(sol.velocity, va)


def test_overlapping_pair_uses_the_time_step_and_is_pushed_apart():
    """Centres 0.4 m apart (< 0.62): w = rv - p/dt = (-40, 0), u = (0.62/dt - 40)(-1, 0)
    = (-22, 0): the half-plane v_x <= -11 lies outside the speed disc, the 2-D program
    fails on it and the fallback returns the least violating velocity (-1, 0)."""
    sol = orca_solve((0.0, 0.0), (0.0, 0.0), (1.0, 0.0), R, 1.0, [(0.4, 0.0)], [(0.0, 0.0)],
                     [R], dt=DT)
    np.testing.assert_allclose(sol.lines, [[-11.0, 0.0, 0.0, 1.0]], atol=1e-12)
    assert sol.lp2_fail == 0 and not sol.feasible
    np.testing.assert_allclose(sol.velocity, [-1.0, 0.0], atol=1e-12)
    # with another time step the cut-off changes: (0.62/0.02 - 20) / 2 = 5.5
    sol2 = orca_solve((0.0, 0.0), (0.0, 0.0), (1.0, 0.0), R, 1.0, [(0.4, 0.0)], [(0.0, 0.0)],
                      [R], dt=0.02)
    np.testing.assert_allclose(sol2.lines, [[-5.5, 0.0, 0.0, 1.0]], atol=1e-12)


def _squeezed(extra_obstacles=None):
    """An agent at rest with four neighbours 0.7 m away closing in at 1 m/s."""
    others = np.array([[0.7, 0.0], [0.0, 0.7], [-0.7, 0.0], [0.0, -0.7]])
    return orca_solve((0.0, 0.0), (0.0, 0.0), (1.0, 0.0), R, 1.0, others, -others / 0.7,
                      np.full(4, R), obstacles=extra_obstacles, dt=DT)


def test_dense_infeasible_case_falls_back_to_the_3d_program():
    """Each neighbour asks for v.n_k >= 0.443 along four outward directions n_k that sum
    to zero: infeasible. The 3-D program minimises the largest violation; by symmetry
    that is v = 0, violating every line by the same amount."""
    sol = _squeezed()
    assert sol.lines.shape[0] == 4 and not sol.feasible
    np.testing.assert_allclose(sol.velocity, [0.0, 0.0], atol=1e-12)
    viol = violation(sol.lines, sol.velocity)
    np.testing.assert_allclose(viol, viol[0], atol=1e-12)
    assert viol[0] > 0.4
    normals = np.array([normal(line) for line in sol.lines])
    np.testing.assert_allclose(normals.sum(axis=0), [0.0, 0.0], atol=1e-12)


def test_fallback_keeps_obstacle_lines_hard():
    """The same squeeze with a wall 0.5 m below: the wall's line is satisfied exactly,
    only the agent lines are relaxed (the velocity no longer sits at the centre)."""
    wall = [{"type": "segment", "a": (-5.0, -0.5), "b": (5.0, -0.5)}]
    sol = _squeezed(wall)
    assert sol.n_obstacle_lines == 1 and not sol.feasible
    # cut-off line of the edge (5, -0.5) -> (-5, -0.5): v_y >= -(0.5 - 0.31) / 5
    np.testing.assert_allclose(sol.lines[0], [1.0, -0.038, 1.0, 0.0], atol=1e-12)
    assert violation(sol.lines[:1], sol.velocity)[0] <= 1e-12
    assert np.linalg.norm(sol.velocity) <= 1.0 + 1e-12
    agent_viol = violation(sol.lines[1:], sol.velocity)
    assert agent_viol.max() > 0.4


def test_wall_ahead_gives_the_cut_off_line():
    """A wall (segment) 1 m ahead, approached head-on: RVO2 projects on the cut-off line,
    v_y <= (1 - 0.31) / 5 = 0.138, so the agent slows down to exactly that."""
    wall = [{"type": "segment", "a": (-5.0, 0.0), "b": (5.0, 0.0)}]
    sol = orca_solve((0.0, -1.0), (0.0, 1.0), (0.0, 1.0), R, 1.0, obstacles=wall, dt=DT)
    assert sol.n_obstacle_lines == 1  # only the side of the segment the agent is on
    np.testing.assert_allclose(sol.lines[0], [-1.0, 0.138, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(sol.velocity, [0.0, 0.138], atol=1e-12)


def _distance_to_box(points: np.ndarray, lo, hi) -> np.ndarray:
    d = np.maximum(np.maximum(lo - points, points - hi), 0.0)
    return np.linalg.norm(d, axis=-1)


def test_agent_heading_at_a_wall_corner():
    """Heading straight at the convex corner (0, 0) of the box [0, 1]^2: the obstacle
    half-planes (both edges at the corner are equally close; RVO2's tree order decides)
    keep the new velocity clear of the box for the whole obstacle horizon, and the
    agent turns away from the corner instead of stopping."""
    pyrvo = pytest.importorskip("pyrvo")
    box = [{"type": "polygon", "vertices": [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]}]
    p = np.array([-1.2, -0.6])
    v = -p / np.linalg.norm(p)
    sol = orca_solve(p, v, v, R, 1.0, obstacles=box, dt=DT)
    assert sol.n_obstacle_lines >= 1 and sol.feasible
    t = np.linspace(0.0, TAU, 5001)[:, None]
    clearance = _distance_to_box(p + sol.velocity * t, np.zeros(2), np.ones(2))
    assert clearance.min() >= RI - 1e-9
    assert np.linalg.norm(sol.velocity) > 0.5
    # the same half-planes, in the same order, and velocity as RVO2 itself
    sim = pyrvo.RVOSimulator(DT, 10.0, 10, TAU, TAU, RI, 1.0)
    sim.add_agent(tuple(p), 10.0, 10, TAU, TAU, RI, 1.0, tuple(v))
    sim.add_obstacle([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    sim.process_obstacles()
    sim.set_agent_pref_velocity(0, tuple(v))
    sim.do_step()
    ref = np.array([sum(sim.get_agent_orca_line(0, k), ())
                    for k in range(sim.get_agent_num_orca_lines(0))])
    np.testing.assert_allclose(sol.lines, ref[:, [2, 3, 0, 1]], atol=1e-6)
    np.testing.assert_allclose(sol.velocity, sim.get_agent_velocity(0).to_tuple(), atol=1e-6)


def test_obstacles_become_rvo2_vertex_lists():
    """Segments are 2-vertex obstacles a -> b -> a (both vertices convex); circles
    16-gons; a concave vertex is marked non-convex."""
    seg = build_orca_obstacles(pack_obstacles([{"type": "segment", "a": (0, 0), "b": (2, 0)}])
                               .polygons)
    assert seg.n_vertices == 2
    np.testing.assert_array_equal(seg.link[:, 0], [1, 0])  # next
    np.testing.assert_array_equal(seg.link[:, 2], [1, 1])  # convex
    np.testing.assert_allclose(seg.geom[:, 2:], [[1.0, 0.0], [-1.0, 0.0]])
    circle = build_orca_obstacles(
        pack_obstacles([{"type": "circle", "center": (0, 0), "radius": 1.0}]).polygons)
    assert circle.n_vertices == 16 and circle.link[:, 2].all()
    arrow = [(0.0, 0.0), (2.0, 0.0), (1.0, 0.5), (2.0, 1.0), (0.0, 1.0)]  # CCW, concave at 2
    ob = build_orca_obstacles([np.array(arrow)])
    convex = dict(zip(map(tuple, ob.geom[:, :2].round(12)), ob.link[:, 2], strict=True))
    assert convex[(1.0, 0.5)] == 0 and convex[(0.0, 0.0)] == 1
    assert sorted(ob.tree[:, 0].tolist()) == list(range(ob.n_vertices))  # one node each


# -- behaviour ------------------------------------------------------------------------


def test_25_agents_swap_sides_of_a_7m_circle_without_overlaps():
    n = 25
    rng = np.random.default_rng(0)
    angle = 2 * np.pi * np.arange(n) / n
    start = 7.0 * np.stack([np.cos(angle), np.sin(angle)], axis=1) + rng.uniform(-0.1, 0.1,
                                                                                  (n, 2))
    out = rollout("orca", crowd(start, -start), 4000, DT)
    pos = out["position"]
    gap = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1) - 2 * R
    gap[:, np.arange(n), np.arange(n)] = np.inf
    assert gap.min() >= 0.0
    assert np.linalg.norm(pos[-1] + start, axis=1).max() < 0.01


@pytest.mark.parametrize("kind", ["segment", "polygon"])
def test_corridor_walls_are_never_crossed(kind):
    """24 agents walking both ways along a 3 m wide corridor jam against each other;
    nobody crosses the walls, nobody's disc even touches them."""
    if kind == "segment":
        walls = [{"type": "segment", "a": (-30, -1.5), "b": (30, -1.5)},
                 {"type": "segment", "a": (30, 1.5), "b": (-30, 1.5)}]
    else:
        walls = [{"type": "polygon", "vertices": [(-30, -2.5), (30, -2.5), (30, -1.5),
                                                  (-30, -1.5)]},
                 {"type": "polygon", "vertices": [(-30, 1.5), (30, 1.5), (30, 2.5),
                                                  (-30, 2.5)]}]
    rng = np.random.default_rng(1)
    pos: list[np.ndarray] = []
    while len(pos) < 24:
        p = rng.uniform([-6.0, -1.1], [6.0, 1.1])
        if all(np.linalg.norm(p - q) > 0.65 for q in pos):
            pos.append(p)
    start = np.array(pos)
    heading = np.where(np.arange(24) % 2 == 0, 1.0, -1.0)
    goal = np.stack([8.0 * heading, rng.uniform(-1.2, 1.2, 24)], axis=1)
    out = rollout("orca", crowd(start, goal), 1500, DT, obstacles=walls)
    y = out["position"][..., 1]
    assert np.abs(out["position"][..., 0]).max() < 30.0
    assert np.abs(y).max() <= 1.5 - R  # discs stay off the walls (centres far inside)
    assert np.abs(out["velocity"]).max() > 0.5  # they did move


@pytest.mark.parametrize(("v_max", "pref_speed", "speed"),
                         [(1.0, "unit", 1.0), (0.6, "unit", 0.6), (1.4, "unit", 1.0),
                          (1.4, "v_max", 1.4)])
def test_lone_agent_walks_straight_to_its_goal(v_max, pref_speed, speed):
    """Unit preferred velocity (the reference; clipped by the max-speed disc), or v0
    times it; then the raw offset within 1 m: exponential arrival."""
    init = crowd([[-4.0, 1.0]], [[4.0, 1.0]], v_max=v_max)
    out = rollout("orca", init, 2500, DT, params={"pref_speed": pref_speed})
    pos, vel = out["position"], out["velocity"]
    far = np.abs(pos[1:, 0, 0] - 4.0) > 1.0 + speed * DT
    np.testing.assert_allclose(np.linalg.norm(vel[1:][far, 0], axis=-1), speed, rtol=1e-12)
    np.testing.assert_array_equal(pos[:, 0, 1], 1.0)  # perfectly straight
    assert abs(pos[-1, 0, 0] - 4.0) < 1e-3


def test_given_preferred_velocity_overrides_the_goal():
    init = crowd([[0.0, 0.0]], [[5.0, 0.0]])
    model = make_model("orca")
    state = CrowdState.from_init(init)
    drive = Drive(np.array([[[0.0, 0.5]]]), np.array([[True]]))
    model.advance(state, 10, DT, pack_obstacles([]), drive=drive)
    np.testing.assert_allclose(state.position[0, 0], [0.0, 0.05], atol=1e-15)
    np.testing.assert_allclose(state.velocity[0, 0], [0.0, 0.5], atol=1e-15)


def test_scripted_intent_is_what_the_kernel_tracks():
    model = make_model("orca")
    pos = np.array([[[0.0, 0.0], [15.0, 15.0]]])  # beyond each other's neighbour distance
    goal = np.array([[[3.0, 4.0], [15.3, 14.6]]])
    intent = model.scripted_intent(pos, goal, np.full((1, 2), R), np.ones((1, 2)))
    np.testing.assert_allclose(intent, [[[0.6, 0.8], [0.3, -0.4]]], atol=1e-15)
    state = CrowdState.from_init(crowd(pos[0], goal[0]))
    model.advance(state, 1, DT, pack_obstacles([]))
    np.testing.assert_allclose(state.velocity, intent, atol=1e-15)


def test_acceleration_control_follows_u_equals_dv_over_delta():
    """p += v dt with the old velocity, then v += (v' - v) dt/delta: from rest toward a
    far goal v_k = 1 - (1 - dt/delta)^k along x."""
    init = crowd([[0.0, 0.0]], [[20.0, 0.0]])
    out = rollout("orca", init, 50, DT, params={"control": "acceleration", "delta": 0.5})
    k = np.arange(51)
    np.testing.assert_allclose(out["velocity"][:, 0, 0], 1 - (1 - DT / 0.5) ** k, atol=1e-12)
    np.testing.assert_allclose(out["position"][1:, 0, 0],
                               np.cumsum(out["velocity"][:-1, 0, 0]) * DT, atol=1e-12)


def test_max_neighbors_and_neighbor_dist_limit_the_agent_lines():
    others = np.array([[2.0, 0.0], [0.0, 3.0], [-4.0, 0.0], [0.0, -12.0]])
    still = np.zeros_like(others)
    radii = np.full(4, R)
    sol = orca_solve((0, 0), (0, 0), (1, 0), R, 1.0, others, still, radii)
    assert sol.lines.shape[0] == 3  # the one 12 m away is beyond neighbor_dist = 10
    two = orca_solve((0, 0), (0, 0), (1, 0), R, 1.0, others, still, radii,
                     params={"max_neighbors": 2})
    np.testing.assert_array_equal(two.lines, sol.lines[:2])  # the two closest, in order
    none = orca_solve((0, 0), (0, 0), (1, 0), R, 1.0, others, still, radii,
                      params={"neighbor_dist": 1.5})
    assert none.lines.shape[0] == 0
    np.testing.assert_array_equal(none.velocity, [1.0, 0.0])


def test_coincident_agents_separate_without_nan():
    """Two agents on the same spot with the same velocity (RVO2 divides by zero there)."""
    out = rollout("orca", crowd([[0.0, 0.0], [0.0, 0.0]], [[5.0, 0.0], [-5.0, 0.0]]), 50, DT)
    assert np.all(np.isfinite(out["position"]))
    assert np.linalg.norm(out["position"][-1, 0] - out["position"][-1, 1]) > 2 * R


# -- robot --------------------------------------------------------------------------------


def _robot(visible=True):
    return RobotState(np.array([[0.0, -4.0]]), np.array([[0.0, 1.0]]), np.array([0.3]),
                      np.array([visible]))


def test_visible_robot_is_avoided_and_invisible_robot_ignored():
    """A human walking down at x = 0.2 meets the robot walking up at x = 0 (held
    velocity, advanced 25 substeps per call as the environment does)."""
    init = crowd([[0.2, 2.0]], [[0.2, -6.0]])
    results = {}
    for visible in (True, False, None):
        model = make_model("orca")
        state = CrowdState.from_init(init)
        robot = None if visible is None else _robot(visible)
        xs, dist = [], np.inf
        for _ in range(16):
            dist = min(dist, model.advance(state, 25, DT, pack_obstacles([]), robot=robot)[0])
            xs.append(state.position[0, 0, 0])
        results[visible] = (state.position.copy(), dist, np.array(xs))
        if robot is not None:  # the kernel moved it by its held velocity: p += u dt
            np.testing.assert_allclose(robot.position, [[0.0, 0.0]], atol=1e-12)
    np.testing.assert_array_equal(results[False][0], results[None][0])
    assert results[None][1] == np.inf
    np.testing.assert_array_equal(results[False][2], 0.2)  # straight through the robot
    assert results[False][1] < 0.0
    assert results[True][2].max() > 0.5  # stepped aside for the visible robot
    assert results[True][1] > 0.0  # ... and never touched it


def test_orca_velocity_batches_and_masks_neighbours():
    """The one-shot solver used for the ORCA robot: batched over crowds, masked humans
    are ignored, a crowd equals its single-agent solve."""
    rng = np.random.default_rng(5)
    b, m = 6, 7
    humans = rng.uniform(-3, 3, (b, m, 2))
    hvel = rng.uniform(-1, 1, (b, m, 2))
    mask = rng.random((b, m)) < 0.7
    pos = np.zeros((b, 2))
    vel = np.tile([0.0, 1.0], (b, 1))
    out = orca_velocity(pos, vel, vel, 0.3, 1.0, humans, hvel, np.full((b, m), R), mask)
    assert out.shape == (b, 2) and np.all(np.linalg.norm(out, axis=1) <= 1.0 + 1e-12)
    for k in range(b):
        sol = orca_solve(pos[k], vel[k], vel[k], R, 1.0, humans[k, mask[k]], hvel[k, mask[k]],
                         np.full(mask[k].sum(), R))
        np.testing.assert_array_equal(out[k], sol.velocity)
    single = orca_velocity(pos[0], vel[0], vel[0], 0.3, 1.0, humans[0], hvel[0],
                           np.full(m, R), mask[0])
    np.testing.assert_array_equal(single, out[0])
    alone = orca_velocity(pos, vel, vel, 0.3, 1.0, np.zeros((b, 0, 2)), np.zeros((b, 0, 2)),
                          np.zeros((b, 0)))
    np.testing.assert_array_equal(alone, vel)


def test_model_robot_velocity_uses_the_model_parameters():
    model = OrcaModel({"neighbor_dist": 1.0})
    state = CrowdState.from_init(crowd([[0.0, 2.0]], [[0.0, -6.0]], velocity=[[0.0, -1.0]]))
    robot = RobotState(np.array([[0.0, 0.0]]), np.array([[0.0, 1.0]]), np.array([0.3]))
    np.testing.assert_array_equal(model.robot_velocity(robot, robot.velocity, state),
                                  [[0.0, 1.0]])  # the human is beyond 1 m
    near = OrcaModel().robot_velocity(robot, robot.velocity, state)
    assert abs(near[0, 0]) > 0.05


# -- interface, determinism ------------------------------------------------------------


def test_registered_and_rollout_shapes():
    assert MODELS["orca"] is OrcaModel
    init = crowd(np.random.default_rng(0).uniform(-3, 3, (4, 2)), np.zeros((4, 2)))
    out = rollout("orca", init, 7, DT)
    assert out["position"].shape == (8, 4, 2) and out["heading"].shape == (8, 4)
    batched = rollout("orca", {k: np.stack([v, v]) for k, v in init.items()}, 7, DT)
    assert batched["position"].shape == (8, 2, 4, 2)
    np.testing.assert_array_equal(batched["position"][:, 1], out["position"])


@pytest.mark.parametrize("params", [
    {"backend": "cuda"}, {"control": "force"}, {"pref_speed": "fast"},
    {"max_neighbors": 2.5}, {"neighbor_dist": -1.0}, {"time_horizon": 0.0},
    {"radius_inflation": float("nan")}, {"timehorizon": 5.0},
])
def test_bad_parameters_are_rejected(params):
    with pytest.raises(ValueError):
        make_model("orca", params)


def test_missing_pyrvo_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyrvo", None)  # makes ``import pyrvo`` fail
    with pytest.raises(ImportError, match=r"socialzoo\[rvo2\]"):
        make_model("orca", {"backend": "rvo2"})


def test_many_crowds_in_parallel_equal_serial():
    """B >= 8 crowds are split across threads: same bits as one crowd at a time."""
    rng = np.random.default_rng(3)
    b, n = 9, 6
    position = rng.uniform(-3, 3, (b, n, 2))
    inside = np.all(np.abs(position) < 1.0 + R, axis=-1)  # start everyone outside the box
    position[inside, 0] += np.where(position[inside, 0] < 0, -2.0, 2.0)
    init = {"position": position, "velocity": np.zeros((b, n, 2)),
            "goal": rng.uniform(-3, 3, (b, n, 2)), "radius": np.full((b, n), R),
            "v_max": np.ones((b, n))}
    walls = [{"type": "polygon", "vertices": [(-1, -1), (1, -1), (1, 1), (-1, 1)]}]
    together = rollout("orca", init, 60, DT, obstacles=walls)
    for k in (0, 8):
        alone = rollout("orca", {key: v[k] for key, v in init.items()}, 60, DT,
                        obstacles=walls)
        np.testing.assert_array_equal(together["position"][:, k], alone["position"])


# -- properties -------------------------------------------------------------------------

OBSTACLE_SETS = [
    None,
    [{"type": "segment", "a": (-4.0, -1.0), "b": (4.0, -1.0)}],
    [{"type": "polygon", "vertices": [(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)]},
     {"type": "circle", "center": (-1.5, 1.0), "radius": 0.4}],
]


@st.composite
def situations(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    m = draw(st.integers(0, 8))
    return {
        "position": rng.uniform(-2.5, 2.5, 2),
        "velocity": rng.uniform(-1.0, 1.0, 2),
        "pref": rng.uniform(-1.5, 1.5, 2),
        "radius": rng.uniform(0.2, 0.5),
        "max_speed": rng.uniform(0.3, 1.5),
        "others": rng.uniform(-3.0, 3.0, (m, 2)),
        "others_vel": rng.uniform(-1.2, 1.2, (m, 2)),
        "others_rad": rng.uniform(0.2, 0.5, m),
        "obstacles": OBSTACLE_SETS[draw(st.integers(0, len(OBSTACLE_SETS) - 1))],
    }


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=situations())
def test_velocity_is_finite_bounded_and_admissible(case):
    sol = orca_solve(case["position"], case["velocity"], case["pref"], case["radius"],
                     case["max_speed"], case["others"], case["others_vel"],
                     case["others_rad"], obstacles=case["obstacles"], dt=DT)
    assert np.all(np.isfinite(sol.velocity)) and np.all(np.isfinite(sol.lines))
    assert np.linalg.norm(sol.velocity) <= case["max_speed"] * (1 + 1e-12) + 1e-15
    if sol.feasible:
        scale = 1.0 + np.abs(sol.lines[:, :2]).max(initial=0.0)
        assert np.all(violation(sol.lines, sol.velocity) <= 1e-12 * scale)
