"""Rendering written once: the matplotlib renderer base of every env and the ``render`` /
``close`` of the Gymnasium shells.

``Renderer`` owns one figure. For "rgb_array" it is a ``matplotlib.figure.Figure`` on its
own ``FigureCanvasAgg``: no pyplot state and no ``matplotlib.use`` (which would switch the
backend of the whole process); for "human" it is a pyplot window. matplotlib is imported
when a renderer is made, not with this module, so an env that never renders never loads it.
Each env's ``render`` module subclasses ``Renderer`` with a ``draw`` that ends in ``show``.
"""

from __future__ import annotations

import warnings

import numpy as np
from gymnasium import logger

__all__ = ["RenderMixin", "Renderer"]


class Renderer:
    """Draws frames for ``render_mode`` "rgb_array" (``show`` returns (H, W, 3) uint8) or
    "human" (a pyplot window; ``show`` returns None after one frame's pause).

    Args:
        render_mode: "rgb_array" or "human".
        render_fps: frames per second of a "human" window.
        figsize_in: figure size (width, height) [in]; dpi: its resolution [1/in].
    """

    def __init__(self, render_mode: str, render_fps: float, figsize_in: tuple[float, float],
                 dpi: float = 80) -> None:
        self.render_mode = render_mode
        self.pause_s = 1.0 / render_fps
        if render_mode == "human":
            import matplotlib.pyplot as plt

            self._plt = plt
            self.figure = plt.figure(figsize=figsize_in, dpi=dpi)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self._plt = None
            self.figure = Figure(figsize=figsize_in, dpi=dpi)
            FigureCanvasAgg(self.figure)

    def show(self):
        """Finish the frame drawn on ``figure``: its pixels, or None for a window."""
        fig = self.figure
        if self.render_mode == "human":
            fig.canvas.draw_idle()
            with warnings.catch_warnings():
                # A non-interactive backend (headless run) has nothing to show.
                warnings.filterwarnings("ignore", message=".*non-interactive.*")
                self._plt.pause(self.pause_s)
            return None
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        if self._plt is not None:
            self._plt.close(self.figure)


class RenderMixin:
    """``render`` and ``close`` of a Gymnasium shell whose renderer is made on first use.

    The env sets ``render_mode``, ``_state`` (None before the first reset) and
    ``_renderer = None``, and defines ``_env_name`` (for messages), ``_make_renderer()``
    (a ``Renderer``, importing the env's render module then) and ``_draw(renderer)``.
    """

    _env_name: str

    def render(self):
        if self.render_mode is None:
            logger.warn(f"{self._env_name}: render() called without a render_mode; pass "
                        f"render_mode='rgb_array' or 'human' to gym.make")
            return None
        if self._state is None:
            raise RuntimeError(f"{self._env_name}: call reset() before render()")
        if self._renderer is None:
            self._renderer = self._make_renderer()
        return self._draw(self._renderer)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
