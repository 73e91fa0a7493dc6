"""Tests of socialzoo.render: figure content, frame pixels, files written."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon
from PIL import Image

from socialzoo import render
from socialzoo.metrics import EpisodeRecord

DT = 0.25
R = 0.3
OBSTACLES = [
    {"type": "circle", "center": (2.0, 2.0), "radius": 0.8},
    {"type": "polygon", "vertices": [(-3.0, 1.0), (-2.0, 1.0), (-2.0, 2.0)]},
    {"type": "segment", "a": (-6.0, -5.0), "b": (-4.0, -5.0)},
]


def crossing_record(t: int = 28, n: int = 3) -> EpisodeRecord:
    """Robot up the y axis at 1 m/s from (0, -7); n humans walking across from the left."""
    time = np.arange(t + 1) * DT
    robot = np.stack([np.zeros(t + 1), -7.0 + time], axis=1)
    vel = np.tile([0.0, 1.0], (t + 1, 1))
    vel[0] = 0.0
    heights = np.linspace(-3.0, 3.0, n)
    humans = np.stack([np.broadcast_to(-6.0 + time[:, None], (t + 1, n)),
                       np.broadcast_to(heights, (t + 1, n))], axis=2)
    return EpisodeRecord(dt=DT, robot_position=robot, robot_velocity=vel,
                         human_position=humans, human_radius=np.full(n, R), robot_radius=R,
                         robot_start=robot[0], robot_goal=np.array([0.0, 7.0]),
                         rewards=np.zeros(t), min_step_distance=np.full(t, 1.0),
                         outcome="timeout")


def circles(ax) -> list[Circle]:
    return [p for p in ax.patches if isinstance(p, Circle)]


def test_trajectory_figure_draws_the_study_style():
    rec = crossing_record(t=28, n=3)  # 7 s: marks at 0, 3 and 6 s
    fig = render.trajectory_figure(rec, human_goals=np.array([[6.0, -3.0], [6.0, 0.0],
                                                              [6.0, 3.0]]),
                                   obstacles=OBSTACLES, title="CC")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    agents = [c for c in circles(ax) if c.get_radius() == pytest.approx(R)]
    assert len(agents) == 3 * (3 + 1)
    robot = [c for c in agents if np.allclose(c.get_facecolor()[:3], (1.0, 0.0, 0.0))]
    assert len(robot) == 3
    assert sorted(tuple(np.round(c.center, 6)) for c in robot) == [(0.0, -7.0), (0.0, -4.0),
                                                                   (0.0, -1.0)]
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == sorted(["0", "3", "6"] * 4)
    # humans each in its own colour, none of them red
    edges = {tuple(np.round(c.get_edgecolor()[:3], 3)) for c in agents if c not in robot}
    assert len(edges) == 3 and (1.0, 0.0, 0.0) not in edges
    # goals as stars: 3 human goals + the robot goal
    stars = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert len(stars) == 4
    # obstacles in grey: one circle of radius 0.8, one polygon, one thick segment
    assert [c.get_radius() for c in circles(ax)].count(0.8) == 1
    assert sum(isinstance(p, Polygon) for p in ax.patches) == 1
    assert any(ln.get_linewidth() == 3 for ln in ax.lines)
    assert ax.get_aspect() == 1.0
    assert ax.get_title() == "CC"


def test_marks_follow_every():
    rec = crossing_record(t=28, n=2)
    ax = render.trajectory_figure(rec, every=1.0).axes[0]
    assert sorted({t.get_text() for t in ax.texts}, key=float) == [str(k) for k in range(8)]
    ax = render.trajectory_figure(rec, every=2.6).axes[0]  # nearest robot samples
    assert sorted({t.get_text() for t in ax.texts}, key=float) == ["0", "2.5", "5.25"]
    with pytest.raises(ValueError, match="every"):
        render.trajectory_figure(rec, every=0.0)


def test_attention_sets_edge_width():
    rec = crossing_record(t=12, n=3)  # 3 s: marks at 0 and 3 s
    att = np.tile([0.1, 0.6, 0.3], (13, 1))
    ax = render.trajectory_figure(rec, attention=att).axes[0]
    humans = [c for c in circles(ax) if c.get_facecolor()[:3] != (1.0, 0.0, 0.0)]
    at_start = [c for c in humans if c.center[0] == pytest.approx(-6.0)]
    widths = sorted(c.get_linewidth() for c in at_start)
    assert widths == pytest.approx([1.0 + 2.5 / 6, 1.0 + 2.5 / 2, 3.5])
    with pytest.raises(ValueError, match="attention"):
        render.trajectory_figure(rec, attention=np.ones((12, 3)))


def test_draws_into_a_given_axes_and_breaks_respawn_jumps():
    rec = crossing_record(t=8, n=1)
    rec.human_position[5:, 0, 0] += 12.0  # a PT-style respawn between samples 4 and 5
    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    assert render.trajectory_figure(rec, ax=ax) is fig
    human_path = ax.lines[0]
    assert np.isnan(human_path.get_xdata()).sum() == 1
    full = render.trajectory_figure(rec, jump_threshold=None).axes[0].lines[0]
    assert not np.isnan(full.get_xdata()).any()


def test_bad_obstacles_and_goals():
    rec = crossing_record(t=4, n=2)
    with pytest.raises(ValueError, match="unknown type"):
        render.trajectory_figure(rec, obstacles=[{"type": "wall"}])
    with pytest.raises(ValueError, match="radius"):
        render.trajectory_figure(rec, obstacles=[{"type": "circle", "center": (0, 0)}])
    with pytest.raises(ValueError, match="human_goals"):
        render.trajectory_figure(rec, human_goals=[(1.0, 1.0)])
    # a list of per-human goal lists is accepted
    ax = render.trajectory_figure(rec, human_goals=[[(1, 1), (2, 2)], (3, 3)]).axes[0]
    stars = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert sorted(len(s.get_xdata()) for s in stars) == [1, 1, 2]


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF")])
def test_save_trajectory_figure(tmp_path, suffix, magic):
    out = render.save_trajectory_figure(crossing_record(), tmp_path / f"traj{suffix}",
                                        obstacles=OBSTACLES, dpi=60)
    data = out.read_bytes()
    assert len(data) > 1000 and data.startswith(magic)


def test_save_trajectory_figure_rejects_other_suffixes(tmp_path):
    with pytest.raises(ValueError, match="suffix"):
        render.save_trajectory_figure(crossing_record(), tmp_path / "traj.jpg")


def red_mask(frame: np.ndarray) -> np.ndarray:
    return (frame[..., 0] > 200) & (frame[..., 1] < 60) & (frame[..., 2] < 60)


def test_render_frame_shape_and_content():
    humans = np.array([[2.0, 0.0], [-2.0, 1.0]])
    kw = dict(robot_radius=R, human_position=humans, human_radius=[R, R],
              robot_goal=(0.0, 7.0), obstacles=OBSTACLES, extent=(-8, 8, -8, 8))
    a = render.render_frame((0.0, -5.0), time=0.0, **kw)
    assert a.shape == (512, 512, 3) and a.dtype == np.uint8
    rows_a = np.flatnonzero(red_mask(a).any(axis=1))
    b = render.render_frame((0.0, 5.0), time=2.5, **kw)
    rows_b = np.flatnonzero(red_mask(b).any(axis=1))
    # the red robot moved up the image (rows count downwards); the goal star stays on top
    assert rows_b.max() < rows_a.max()
    assert not np.array_equal(a, b)
    # blitting leaves no trace of the previous frame: the same instant, the same pixels
    assert np.array_equal(render.render_frame((0.0, -5.0), time=0.0, **kw), a)
    grey = (np.abs(a.astype(int) - 166).max(axis=2) < 6).sum()
    assert grey > 500  # the grey obstacles are in the background


def test_render_frame_size_no_humans_and_auto_extent():
    f = render.render_frame((0.0, 0.0), R, np.zeros((0, 2)), [], (3.0, 0.0),
                            size=(320, 240))
    assert f.shape == (240, 320, 3)
    assert red_mask(f).sum() > 20
    with pytest.raises(ValueError, match="human_radius"):
        render.render_frame((0.0, 0.0), R, np.zeros((2, 2)), [R], (3.0, 0.0))
    with pytest.raises(ValueError, match="extent"):
        render.render_frame((0.0, 0.0), R, np.zeros((0, 2)), [], (3.0, 0.0),
                            extent=(1, 0, 0, 1))


def test_frame_renderer_changes_humans_and_scene():
    renderer = render.FrameRenderer(size=(160, 160))
    one = renderer.render((0, 0), R, [[1.0, 1.0]], [R], (3, 3), extent=(-4, 4, -4, 4))
    three = renderer.render((0, 0), R, [[1.0, 1.0], [-1, -1], [2, -2]], [R, R, R], (3, 3),
                            extent=(-4, 4, -4, 4))
    assert len(renderer.humans) == 3
    again = renderer.render((0, 0), R, [[1.0, 1.0]], [R], (3, 3), extent=(-4, 4, -4, 4))
    assert len(renderer.humans) == 1
    assert np.array_equal(one, again) and not np.array_equal(one, three)
    with_obstacle = renderer.render((0, 0), R, [[1.0, 1.0]], [R], (3, 3),
                                    obstacles=OBSTACLES[:1], extent=(-4, 4, -4, 4))
    assert not np.array_equal(with_obstacle, one)


def test_save_animation_gif(tmp_path):
    rec = crossing_record(t=6, n=2)
    out = render.save_animation(rec, tmp_path / "ep.gif", fps=4, obstacles=OBSTACLES,
                                size=(160, 160))
    assert out.stat().st_size > 1000
    with Image.open(out) as im:
        assert im.n_frames == rec.n_steps + 1
        assert im.size == (160, 160)
        assert im.info["duration"] == 250


def test_save_animation_mp4_or_clear_error(tmp_path):
    rec = crossing_record(t=4, n=1)
    path = tmp_path / "ep.mp4"
    if shutil.which("ffmpeg") is None:
        with pytest.raises(RuntimeError, match=r"\.gif"):
            render.save_animation(rec, path, size=(160, 160))
        assert not path.exists()
    else:
        render.save_animation(rec, path, size=(160, 160))
        assert path.stat().st_size > 0
    with pytest.raises(ValueError, match="suffix"):
        render.save_animation(rec, tmp_path / "ep.avi")
    with pytest.raises(ValueError, match="fps"):
        render.save_animation(rec, tmp_path / "ep.gif", fps=0)


def test_line_artists_are_lines():
    # the segment obstacle is a Line2D, the circle and polygon are patches
    fig = render.trajectory_figure(crossing_record(t=4, n=1), obstacles=OBSTACLES[2:])
    segs = [ln for ln in fig.axes[0].lines if isinstance(ln, Line2D) and ln.get_linewidth() == 3]
    assert len(segs) == 1
    assert np.allclose(segs[0].get_xdata(), [-6.0, -4.0])


def test_figure_without_humans():
    t = 8
    rec = EpisodeRecord(dt=DT, robot_position=np.stack([np.arange(t + 1) * DT,
                                                        np.zeros(t + 1)], axis=1),
                        robot_velocity=np.zeros((t + 1, 2)),
                        human_position=np.zeros((t + 1, 0, 2)), human_radius=np.zeros(0),
                        robot_radius=R, robot_start=np.zeros(2), robot_goal=np.array([2.0, 0]),
                        rewards=np.zeros(t), min_step_distance=np.full(t, np.inf),
                        outcome="success")
    ax = render.trajectory_figure(rec, every=1.0, attention=np.zeros((t + 1, 0))).axes[0]
    assert sorted(t.get_text() for t in ax.texts) == ["0", "1", "2"]
    assert len(circles(ax)) == 3


def test_crowd_figure_without_robot(tmp_path):
    t, n = 16, 2
    time = np.arange(t + 1) * DT
    pos = np.stack([np.broadcast_to(time[:, None] - 2.0, (t + 1, n)),
                    np.broadcast_to([-1.0, 1.0], (t + 1, n))], axis=2).copy()
    pos[10:, 1, 0] -= 6.0  # human 1 respawns at sample 10
    respawned = np.zeros((t + 1, n), dtype=bool)
    respawned[10, 1] = True
    goal = np.broadcast_to([[5.0, -1.0], [5.0, 1.0]], (t + 1, n, 2)).copy()
    goal[8:, 0] = (-5.0, -1.0)  # human 0 switches goal: two stars
    crowd = {"time": time, "position": pos, "radius": np.full(n, R), "goal": goal,
             "respawned": respawned, "obstacles": OBSTACLES[:1]}
    ax = render.crowd_figure(crowd, every=2.0, title="crowd").axes[0]
    assert sorted(t.get_text() for t in ax.texts) == sorted(["0", "2", "4"] * n)
    assert not any(np.allclose(c.get_facecolor()[:3], (1, 0, 0)) for c in circles(ax))
    stars = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert sorted(len(s.get_xdata()) for s in stars) == [1, 2]
    paths = [ln for ln in ax.lines if ln.get_marker() != "*" and ln.get_linewidth() == 1.0]
    assert [int(np.isnan(p.get_xdata()).sum()) for p in paths] == [0, 1]
    out = render.save_crowd_figure(crowd, tmp_path / "crowd.png", dpi=50)
    assert out.read_bytes().startswith(b"\x89PNG")
    with pytest.raises(ValueError, match="radius"):
        render.crowd_figure(dict(crowd, radius=np.full(3, R)))
