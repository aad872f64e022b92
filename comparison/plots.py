"""Plots: matplotlib drawing to files only, and the axes' style of every figure in the reports.

``plt`` is ``matplotlib.pyplot`` with the ``Agg`` backend chosen before it is imported, so that
no display is assumed; experiments and tests import it from here.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only; no display is assumed
import matplotlib.pyplot as plt
from matplotlib.axes import Axes

__all__ = ["log_axes", "plt"]


def log_axes(ax: Axes, xlabel: str, ylabel: str | None = None) -> None:
    """Log-log axes with a light grid, the style of every plot here.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Set in place.
    xlabel : str
        The x axis's label, its unit in it (``"movements"``).
    ylabel : str, optional
        The y axis's label; None leaves it as it is.
    """
    ax.set(xscale="log", yscale="log", xlabel=xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
