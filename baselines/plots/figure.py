"""Figures on their own Agg canvas, written atomically: what every plot module draws on.

A figure is a ``matplotlib.figure.Figure`` with a ``FigureCanvasAgg`` attached, never a pyplot
figure: nothing is registered with pyplot, no display is needed, and the process' backend is
left as it was (no ``matplotlib.use``). ``save_figure`` writes a PNG through
``baselines.common.jsonio.atomic_path``, so a reader sees the old file or the new one, never
half a PNG. matplotlib is imported on the first figure, not with this module.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from baselines.common.jsonio import atomic_path

__all__ = ["new_figure", "save_figure", "subplots"]


def new_figure(width: float = 6.4, height: float = 4.8, **kwargs: Any):
    """A ``Figure`` of ``width`` x ``height`` [in] on its own Agg canvas; ``kwargs`` go to
    ``Figure`` (e.g. ``layout="constrained"``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), **kwargs)
    FigureCanvasAgg(fig)
    return fig


def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] = (6.4, 4.8),
             **kwargs: Any):
    """``(fig, axes)`` as ``pyplot.subplots`` returns them, on a ``new_figure``; ``kwargs`` go
    to ``Figure.subplots`` (``sharex``, ``squeeze``, ``subplot_kw``, ...)."""
    fig = new_figure(*figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def save_figure(fig, path: str | os.PathLike, **savefig_kwargs: Any) -> Path:
    """``fig.savefig`` as PNG to a temporary file beside ``path``, renamed onto it; the
    directory is created if missing. ``savefig_kwargs``: ``dpi``, ``bbox_inches``, ...

    Returns:
        ``path`` as a ``Path``.
    """
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", **savefig_kwargs)
    return Path(path)
