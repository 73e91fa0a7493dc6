"""ORCA against RVO2 itself (pyrvo, the reference's float32 library, a dev extra).

The reference drives RVO2 like this (spec "ORCA"): one simulator (dt, neighbour distance
10, max neighbours 10, horizons 5 and 5, radius r + 0.01, max speed v0); agents added at
their start, obstacles added and processed; each substep the preferred velocities are
set from the read-back positions, then do_step. ``drive_reference`` below does exactly
that, independently of the ``"rvo2"`` backend.
"""

from __future__ import annotations

import numpy as np
import pytest

from socialzoo.scenarios import make_scenario
from socialzoo.sim import CrowdState, RobotState, make_model, rollout
from socialzoo.sim.obstacles import pack_obstacles
from socialzoo.sim.orca import orca_solve, orca_velocity
from socialzoo.sim.orca_obstacles import build_orca_obstacles

pyrvo = pytest.importorskip("pyrvo")

DT = 0.01
R = 0.3
WALLS = [{"type": "segment", "a": (-9.0, -3.2), "b": (9.0, -3.2)},
         {"type": "segment", "a": (9.0, 3.2), "b": (-9.0, 3.2)}]
BOXES = [{"type": "polygon", "vertices": [(-1.0, -0.5), (0.0, -0.5), (0.0, 0.5), (-1.0, 0.5)]},
         {"type": "circle", "center": (2.5, 0.8), "radius": 0.5},
         {"type": "polygon", "vertices": [(-4.0, 1.0), (-3.0, 1.2), (-3.5, 2.0)]}]


def new_simulator(init, polygons, dt=DT):
    sim = pyrvo.RVOSimulator(dt, 10.0, 10, 5.0, 5.0, R + 0.01, 1.0)
    for p, v, r, vmax in zip(init["position"], init["velocity"], init["radius"],
                             init["v_max"], strict=True):
        sim.add_agent(tuple(p), 10.0, 10, 5.0, 5.0, float(r) + 0.01, float(vmax), tuple(v))
    for poly in polygons:
        sim.add_obstacle([tuple(vertex) for vertex in poly])
    sim.process_obstacles()
    return sim


def preferred(position, goal):
    offset = goal - position
    dist = np.linalg.norm(offset, axis=1, keepdims=True)
    return np.where(dist > 1.0, offset / np.where(dist > 1.0, dist, 1.0), offset)


def drive_reference(init, steps, polygons, dt=DT):
    """Positions [steps + 1, N, 2] from RVO2 driven as the reference software does."""
    sim = new_simulator(init, polygons, dt)
    n = len(init["position"])
    pos = np.array(init["position"], dtype=np.float64)
    out = [pos]
    for _ in range(steps):
        for i, pref in enumerate(preferred(pos, init["goal"])):
            sim.set_agent_pref_velocity(i, tuple(pref))
        sim.do_step()
        pos = np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])
        out.append(pos)
    return np.array(out)


def random_crowd(seed, n, walls, boxes, overlapping_pairs=0):
    """n agents (>= 0.7 m apart) in [-5.5, 5.5] x [-2.5, 2.5] heading to their mirror image
    across x = 0 (everybody crosses), optionally with walls, box obstacles and pairs
    placed overlapping (centres 0.3 - 0.58 m apart, radii 0.3)."""
    rng = np.random.default_rng(seed)
    obstacles = (WALLS if walls else []) + (BOXES if boxes else [])

    def blocked(p):
        return boxes and ((-1.4 < p[0] < 0.4 and -0.9 < p[1] < 0.9)
                          or np.hypot(p[0] - 2.5, p[1] - 0.8) < 0.9
                          or (-4.4 < p[0] < -2.6 and 0.6 < p[1] < 2.4))

    pos: list[np.ndarray] = []
    while len(pos) < n:
        p = rng.uniform([-5.5, -2.5], [5.5, 2.5])
        if not blocked(p) and all(np.linalg.norm(p - q) >= 0.7 for q in pos):
            pos.append(p)
    position = np.array(pos)
    for k in range(overlapping_pairs):
        angle = rng.uniform(0, 2 * np.pi)
        q = position[2 * k] + rng.uniform(0.3, 0.58) * np.array([np.cos(angle), np.sin(angle)])
        if not blocked(q):
            position[2 * k + 1] = q
    init = {"position": position, "velocity": np.zeros((n, 2)),
            "goal": position * np.array([-1.0, 1.0]), "radius": np.full(n, R),
            "v_max": np.ones(n)}
    return init, obstacles


RANDOM_CROWDS = [  # (seed, agents, walls, boxes, overlapping pairs)
    (seed, 5 + (7 * seed) % 36, seed % 2 == 1, seed % 4 >= 2, seed % 3) for seed in range(24)
]


def test_random_crowds_agree_with_rvo2_after_2s():
    """24 random crowds (5-40 agents, with and without walls and boxes, a third of them
    with no, one or two initially overlapping pairs): after 2 s, positions agree to
    <= 1e-4 m in most crowds and for most agents of every crowd.

    Not in all: RVO2 is float32, and crowded ORCA keeps agents on degenerate vertices
    (an agent at max speed with two half-planes through its velocity, two discs pressed
    to contact) where one rounding decides between two branches; the one-step test
    below shows our step agrees with RVO2's from the same state everywhere else. The
    median agent agrees to the float32 floor (a lone walker drifts ~3e-5 m in 2 s)."""
    errors = []
    for seed, n, walls, boxes, pairs in RANDOM_CROWDS:
        init, obstacles = random_crowd(seed, n, walls, boxes, pairs)
        if pairs:
            first = np.linalg.norm(init["position"][0] - init["position"][1])
            assert first < 2 * R  # this crowd starts overlapping
        ref = drive_reference(init, 200, pack_obstacles(obstacles).polygons)
        ours = rollout("orca", init, 200, DT, obstacles=obstacles)["position"]
        err = np.linalg.norm(ours[-1] - ref[-1], axis=1)
        assert np.median(err) <= 1e-4
        errors.append(err)
    crowds_ok = sum(bool(err.max() <= 1e-4) for err in errors)
    assert crowds_ok >= 0.75 * len(RANDOM_CROWDS)  # measured: 19 of 24
    agents = np.concatenate(errors)
    assert np.mean(agents <= 1e-4) >= 0.95  # measured: 97 %
    assert agents.max() <= 0.05


STUDY_SCENES = [("cc", 5), ("cc", 25), ("ccso", 15), ("pt", 25), ("cn", 15), ("rc", 25)]


@pytest.mark.parametrize(("scenario", "n"), STUDY_SCENES)
def test_study_scenes_agree_with_rvo2_after_2s(scenario, n):
    """The study's scenarios (as generated for an episode, obstacles included)."""
    layout = make_scenario(scenario).sample(n, np.random.default_rng(1000))
    init = {"position": layout.position, "velocity": np.zeros((n, 2)), "goal": layout.goal,
            "radius": layout.radius, "v_max": layout.v_max}
    ref = drive_reference(init, 200, pack_obstacles(layout.obstacles).polygons)
    ours = rollout("orca", init, 200, DT, obstacles=layout.obstacles)["position"]
    assert np.abs(ours - ref).max() <= 1e-4


def _one_step_comparison(init, obstacles, steps):
    """Along RVO2's own trajectory, our one-agent step from RVO2's exact state (float32
    positions and velocities) against RVO2's step, agent by agent and substep by substep.

    Returns arrays over agent-substeps: velocity difference (m/s), whether the half-plane
    counts are equal, the largest half-plane difference (relative to 1 + the largest
    entry), whether our 2-D program was feasible, and how much closer to the preferred
    velocity our velocity is than RVO2's (m/s; > 0: ours is closer).
    """
    packed = pack_obstacles(obstacles)
    sim = new_simulator(init, packed.polygons)
    n = len(init["position"])
    pos = np.array(init["position"], dtype=np.float64)
    vel = np.array(init["velocity"], dtype=np.float64)
    rows = []
    for _ in range(steps):
        pref = preferred(pos, init["goal"])
        for i in range(n):
            sim.set_agent_pref_velocity(i, tuple(pref[i]))
        sim.do_step()
        new_vel = np.array([sim.get_agent_velocity(i).to_tuple() for i in range(n)])
        for i in range(n):
            others = np.arange(n) != i
            sol = orca_solve(pos[i], vel[i], pref[i], R, 1.0, pos[others], vel[others],
                             np.full(n - 1, R), obstacles=packed, dt=DT)
            theirs = np.array([sum(sim.get_agent_orca_line(i, k), ())
                               for k in range(sim.get_agent_num_orca_lines(i))]).reshape(-1, 4)
            theirs = theirs[:, [2, 3, 0, 1]]  # (point, direction) like ours
            same = theirs.shape == sol.lines.shape
            scale = 1.0 + np.abs(sol.lines).max(initial=0.0)  # collision lines reach 0.6 / dt
            line_diff = np.abs(theirs - sol.lines).max(initial=0.0) / scale if same else np.inf
            closer = (np.linalg.norm(new_vel[i] - pref[i])
                      - np.linalg.norm(sol.velocity - pref[i]))
            rows.append((np.abs(sol.velocity - new_vel[i]).max(), same, line_diff,
                         sol.feasible, closer))
        pos = np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])
        vel = new_vel
    return tuple(np.array(column) for column in zip(*rows, strict=True))


def test_one_step_agrees_with_rvo2_from_the_same_state():
    """Dense crowds that start overlapping (the 3-D fallback all the time; walls and
    boxes) and a small crowd that meets a degenerate vertex. Fed RVO2's exact state,
    our step builds the same half-planes as RVO2 (same count always, same values to
    float32 precision) and the same velocity to float32 precision, except where the
    feasibility of the 2-D program is decided by rounding: an agent at max speed with
    two half-planes through its current velocity leaves a one-point feasible set, which
    float32 misses and float64 keeps (or the reverse); then one of the two takes the 3-D
    fallback, the other returns the optimum, closer to the preferred velocity, and the
    velocities part by up to 0.2 m/s."""
    cases = [random_crowd(100, 40, False, False, 6), random_crowd(101, 30, True, True, 6),
             random_crowd(*RANDOM_CROWDS[16])]
    results = [_one_step_comparison(init, obstacles, 120) for init, obstacles in cases]
    err, same, line_diff, feasible, closer = (np.concatenate(column)
                                              for column in zip(*results, strict=True))
    assert same.all()
    assert np.quantile(line_diff, 0.99) <= 3e-6 and line_diff.max() <= 1e-4
    assert np.mean(err <= 1e-5) >= 0.999
    apart = err > 1e-4
    assert 1 <= apart.sum() <= 5  # the degenerate vertex met by the third crowd
    assert np.all(line_diff[apart] <= 1e-6)  # ... from the same half-planes
    # where our 2-D program succeeded we return the optimum (RVO2 fell back), else RVO2
    assert np.all(np.where(feasible[apart], closer[apart], -closer[apart]) > 0.0)
    assert err.max() <= 0.2


@pytest.mark.parametrize(("seed", "n", "walls", "boxes", "pairs"),
                         [RANDOM_CROWDS[2], RANDOM_CROWDS[7]])
def test_rvo2_backend_is_the_reference_bit_for_bit(seed, n, walls, boxes, pairs):
    """backend="rvo2" drives pyrvo as the reference does, across repeated advance calls
    (the environment's 25 substeps per robot step) on one kept simulator."""
    init, obstacles = random_crowd(seed, n, walls, boxes, pairs)
    packed = pack_obstacles(obstacles)
    ref = drive_reference(init, 200, packed.polygons)
    out = rollout("orca", init, 200, DT, params={"backend": "rvo2"}, obstacles=obstacles)
    np.testing.assert_array_equal(out["position"], ref)
    model = make_model("orca", {"backend": "rvo2"})
    state = CrowdState.from_init(init)
    model.prepare(state)
    for _ in range(8):
        model.advance(state, 25, DT, packed)
    np.testing.assert_array_equal(state.position[0], ref[-1])


def test_rvo2_backend_follows_an_external_respawn():
    """An agent moved from outside between calls is placed there in RVO2; the others keep
    their simulator state (so the result equals a simulator where only it was moved)."""
    init, _ = random_crowd(11, 8, False, False)
    model = make_model("orca", {"backend": "rvo2"})
    state = CrowdState.from_init(init)
    packed = pack_obstacles([])
    model.advance(state, 25, DT, packed)
    state.position[0, 3] = [4.0, -2.0]
    state.velocity[0, 3] = 0.0
    sim = new_simulator({**init, "position": state.position[0], "velocity": state.velocity[0]},
                        ())
    model.advance(state, 25, DT, packed)
    for _ in range(25):
        pos = np.array([sim.get_agent_position(i).to_tuple() for i in range(8)])
        for i, pref in enumerate(preferred(pos, init["goal"])):
            sim.set_agent_pref_velocity(i, tuple(pref))
        sim.do_step()
    np.testing.assert_array_equal(state.position[0],
                                  [sim.get_agent_position(i).to_tuple() for i in range(8)])


def test_obstacle_processing_matches_rvo2():
    """Our obstacle vertices, including those RVO2 adds when its obstacle tree cuts an
    edge, their links and convexity, equal RVO2's processed obstacles."""
    obstacles = WALLS + BOXES + [{"type": "polygon",
                                  "vertices": [(5, -2), (7, -2), (6, -1.5), (7, -1), (5, -1)]}]
    packed = pack_obstacles(obstacles)
    sim = new_simulator({"position": [], "velocity": [], "radius": [], "v_max": []},
                        packed.polygons)
    ours = build_orca_obstacles(packed.polygons)
    n = sim.get_num_obstacle_vertices()
    assert n == ours.n_vertices > sum(len(p) for p in packed.polygons)  # some were cut
    theirs = np.array([sim.get_obstacle_vertex(k).to_tuple() for k in range(n)])
    np.testing.assert_allclose(ours.geom[:, :2], theirs, atol=1e-5)
    np.testing.assert_array_equal(ours.link[:, 0], [sim.get_next_obstacle_vertex(k)
                                                    for k in range(n)])
    np.testing.assert_array_equal(ours.link[:, 1], [sim.get_prev_obstacle_vertex(k)
                                                    for k in range(n)])


@pytest.mark.parametrize("control", ["velocity", "acceleration"])
def test_visible_robot_agrees_with_rvo2_backend(control):
    """The robot as one more RVO2 agent at its held velocity, in both backends."""
    init, obstacles = random_crowd(21, 15, True, True)
    robot = {}
    pos = {}
    for backend in ("numba", "rvo2"):
        model = make_model("orca", {"backend": backend, "control": control, "delta": 0.1})
        state = CrowdState.from_init(init)
        model.prepare(state)
        robot[backend] = RobotState(np.array([[-5.0, -2.0]]), np.array([[0.9, 0.5]]),
                                    np.array([0.3]))
        for _ in range(8):
            model.advance(state, 25, DT, pack_obstacles(obstacles), robot=robot[backend])
        pos[backend] = state.position.copy()
    np.testing.assert_array_equal(robot["numba"].position, robot["rvo2"].position)
    assert np.abs(pos["numba"] - pos["rvo2"]).max() <= 1e-4


def test_one_shot_robot_velocity_equals_rvo2():
    """orca_velocity (the ORCA-robot baseline) against RVO2 with the robot as agent 0."""
    rng = np.random.default_rng(8)
    for _ in range(5):
        humans = rng.uniform(-2.5, 2.5, (9, 2))
        hvel = rng.uniform(-0.8, 0.8, (9, 2))
        rp, rv, pref = np.array([0.0, -1.0]), rng.uniform(-0.7, 0.7, 2), np.array([0.0, 1.0])
        init = {"position": np.vstack([rp, humans]), "velocity": np.vstack([rv, hvel]),
                "radius": np.full(10, R), "v_max": np.ones(10)}
        sim = new_simulator(init, pack_obstacles(BOXES).polygons)
        for i in range(10):
            sim.set_agent_pref_velocity(i, tuple(pref if i == 0 else hvel[i - 1]))
        sim.do_step()
        ours = orca_velocity(rp, rv, pref, R, 1.0, humans, hvel, np.full(9, R),
                             obstacles=BOXES)
        np.testing.assert_allclose(ours, sim.get_agent_velocity(0).to_tuple(), atol=1e-5)
