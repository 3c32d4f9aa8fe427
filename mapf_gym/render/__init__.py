"""Rendering: numpy ``rgb_array`` frames, animated GIFs and self-contained HTML replays.

* :func:`render_frame` / :class:`FrameRenderer`: one frame as a ``[H, W, 3]`` uint8 array.
* :func:`save_gif`: a whole :class:`~mapf_gym.sim.trajectory.Trajectory` as an animated GIF.
* :func:`save_html`: a whole run as one offline HTML file (canvas, time slider, play/pause).
"""

from mapf_gym.render.colors import robot_colors
from mapf_gym.render.frames import DEFAULT_PIXELS_PER_METRE, FrameRenderer, render_frame
from mapf_gym.render.gif import save_gif
from mapf_gym.render.html import save_html

__all__ = [
    "DEFAULT_PIXELS_PER_METRE",
    "FrameRenderer",
    "render_frame",
    "robot_colors",
    "save_gif",
    "save_html",
]
