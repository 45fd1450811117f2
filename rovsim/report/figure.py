"""A matplotlib Figure on the Agg canvas, with no pyplot state (safe in worker processes and tests)."""

from __future__ import annotations

__all__ = ["new_figure"]


def new_figure(width: float = 8.0, height: float = 5.0):
    """A Figure of ``width`` x ``height`` inches at 110 dpi on its own Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig
