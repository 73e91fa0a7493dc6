"""Figures, frames and animations of an episode, from plain arrays (matplotlib, Agg).

* :func:`trajectory_figure` / :func:`save_trajectory_figure`: the study's trajectory
  figure style: every path drawn as a line, every agent drawn as a circle every
  ``every`` seconds (3 s in the paper) with the time written inside, the robot
  red-filled, each human in its own colour, goals as stars, static obstacles in grey,
  equal aspect. :func:`crowd_figure` / :func:`save_crowd_figure` draw the same for a
  crowd without robot (a :func:`socialzoo.crowd.simulate_crowd` result).
* :func:`render_frame` / :class:`FrameRenderer`: one instant as a uint8 RGB image, for an
  environment's ``render_mode="rgb_array"``. The figure and its artists are cached and
  only the moving artists are redrawn over a cached background (blitting), so a frame
  costs a few milliseconds.
* :func:`save_animation`: a GIF (Pillow, always available with matplotlib) or an MP4
  (needs the ``ffmpeg`` executable) of a recorded episode.

Everything draws on :class:`matplotlib.figure.Figure` objects with an Agg canvas, never
through ``pyplot``, so it works headless and leaves pyplot's state alone (a figure from
:func:`trajectory_figure` is not registered with pyplot; pass ``ax`` to draw into a
pyplot axes). Static obstacles use the simulator's dict format::

    {"type": "circle", "center": (x, y), "radius": r}
    {"type": "polygon", "vertices": [(x, y), ...]}
    {"type": "segment", "a": (x, y), "b": (x, y)}
"""

from __future__ import annotations

from socialzoo.render.figures import (
    crowd_figure,
    save_crowd_figure,
    save_trajectory_figure,
    trajectory_figure,
)
from socialzoo.render.frames import (
    FrameRenderer,
    episode_extent,
    episode_frames,
    render_frame,
    save_animation,
)
from socialzoo.render.scene import (
    FIGURE_SUFFIXES,
    HUMAN_COLORS,
    OBSTACLE_EDGE,
    OBSTACLE_FACE,
    ROBOT_COLOR,
    human_color,
    normalize_obstacles,
)

__all__ = ["FIGURE_SUFFIXES", "HUMAN_COLORS", "OBSTACLE_EDGE", "OBSTACLE_FACE", "ROBOT_COLOR",
           "FrameRenderer", "crowd_figure", "episode_extent", "episode_frames", "human_color",
           "normalize_obstacles", "render_frame", "save_animation", "save_crowd_figure",
           "save_trajectory_figure", "trajectory_figure"]
