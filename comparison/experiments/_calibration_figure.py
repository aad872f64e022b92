"""The calibration experiment's figure: mean position error against movements, one panel per error kind."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from comparison.reporting import group, log_axes, plt

__all__ = ["error_figure"]


def _mean(rows: list[dict[str, Any]], key: str) -> float:
    return float(np.mean([r[key] for r in rows]))


def error_figure(rows: list[dict[str, Any]], learners: Sequence[str], targets_mm: Sequence[float]) -> Any:
    """Each kind's panel: every learner's mean position error (mm) against movements, both noises.

    Parameters
    ----------
    rows : list of dict
        The experiment's rows (``kind``, ``noise``, ``learner``, ``movements``, ``position_mean_mm``).
    learners : sequence of str
        Every learner name, in the order that fixes their colours.
    targets_mm : sequence of float
        Precisions drawn as dotted lines, mm.

    Returns
    -------
    matplotlib.figure.Figure
    """
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    # Two panels a row, each as wide as half the results page, so that it reads at the page's width.
    columns, rows_of_panels = min(2, len(kinds)), (len(kinds) + 1) // 2
    # The legend above the panels: four names a row over two panels, two over one.
    legend_columns = 4 if columns > 1 else 2
    legend_rows = -(-len({r["learner"] for r in rows}) // legend_columns)
    head = 1.15 + 0.22 * max(0, legend_rows - 2)  # inches above the panels: the title, the legend
    figure, axes = plt.subplots(
        rows_of_panels, columns, figsize=(5.6 * columns, 4.2 * rows_of_panels + head), squeeze=False
    )
    # matplotlib's ten colours, then more for the learners beyond them (the first ten keep theirs).
    palette = [*plt.rcParams["axes.prop_cycle"].by_key()["color"], "black", "gold", "teal", "navy", "crimson", "lime"]
    colours = dict(zip(learners, palette, strict=False))
    for ax, kind in zip(axes.flat, kinds, strict=False):
        for (noise, learner), cell in group([r for r in rows if r["kind"] == kind], "noise", "learner").items():
            by = group(cell, "movements")
            ax.plot(
                [m for (m,) in by],
                [_mean(c, "position_mean_mm") for c in by.values()],
                "-" if noise == "noise-free" else "--",
                marker="o",
                ms=3,
                color=colours[learner],
                label=learner if noise == "noise-free" else None,
            )
        for target in targets_mm:
            ax.axhline(target, color="k", ls=":", lw=1)
        ax.set_title(kind, fontsize=10)
        log_axes(ax, "movements", "mean position error (mm)")
    for ax in list(axes.flat)[len(kinds) :]:
        ax.set_visible(False)
    height = figure.get_size_inches()[1]  # inches; the title, then the legend, above the panels
    figure.suptitle(
        "Mean position error against movements\n(solid: noise-free, dashed: noisy; dotted: 0.1, 0.01 mm)",
        y=1 - 0.1 / height,
        va="top",
    )
    handles, labels = axes.flat[0].get_legend_handles_labels()
    figure.legend(
        handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1 - 0.6 / height), ncols=legend_columns, frameon=False
    )
    top = 1 - head / height
    figure.set_layout_engine("tight", rect=(0, 0, 1, top))  # kept when the report is written
    return figure
