"""The ``robots`` report's figures: every arm's error curves, and all arms' 1-NN curves and ratios."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from comparison.experiments._robots_runs import EXACT_TARGET, PROCEDURES
from comparison.reporting import group, log_axes, plt, precision_curves

__all__ = ["LABELS", "ORIENTATION_TARGETS", "REACH_SHARES", "arm_figure", "seed_curve", "summary_figures"]

REACH_SHARES = (0.01, 0.005)  # position targets, as shares of the arm's reach
ORIENTATION_TARGETS = (0.05, 0.02)  # rad
LABELS = {
    "decomposed": "1-NN decomposed",
    "standard": "1-NN standard",
    "exact": "exact decomposition",
}
_STYLE = {"decomposed": "C0", "standard": "C1", "exact": "C2"}


def seed_curve(rows: list[dict[str, Any]], key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Budgets and, at each, the mean, smallest and largest of ``key`` over seeds.

    Parameters
    ----------
    rows : list of dict
        One procedure's rows on one arm.
    key : str
        An error entry: ``position_mean_mm`` (mm) or ``orientation_mean_rad`` (rad).

    Returns
    -------
    budgets, mean, low, high : ndarray, shape (n,)
        Movements in first-seen order, then ``key`` in its units.
    """
    by = group(rows, "movements")
    values = [np.array([r[key] for r in cell], dtype=float) for cell in by.values()]
    return (
        np.array([m for (m,) in by], dtype=float),
        np.array([v.mean() for v in values]),
        np.array([v.min() for v in values]),
        np.array([v.max() for v in values]),
    )


def arm_figure(robot: str, by: dict[tuple, list[dict[str, Any]]], reach_m: float) -> Figure:
    """Mean error against movements for the three procedures (band: smallest to largest seed).

    Parameters
    ----------
    robot : str
        The arm's catalogue name, for the title.
    by : dict of (procedure,) to list of dict
        The arm's rows by procedure.
    reach_m : float
        The arm's reach (m): the position targets are shares of it, drawn in mm.

    Returns
    -------
    matplotlib.figure.Figure
        Position (mm) and orientation (rad) errors against movements, log-log.
    """
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, label, unit, lines in (
        (axes[0], "position_mean_mm", "position", "mm", [s * reach_m * 1e3 for s in REACH_SHARES]),
        (axes[1], "orientation_mean_rad", "orientation", "rad", list(ORIENTATION_TARGETS)),
    ):
        for procedure in PROCEDURES:
            budgets, mean, low, high = seed_curve(by[(procedure,)], key)
            ax.plot(budgets, mean, marker="o", ms=3, color=_STYLE[procedure], label=LABELS[procedure])
            ax.fill_between(budgets, low, high, color=_STYLE[procedure], alpha=0.2, lw=0)
        for level in lines:
            ax.axhline(level, color="k", ls=":", lw=1)
        ax.axhline(EXACT_TARGET[0] if unit == "mm" else EXACT_TARGET[1], color="C2", ls=":", lw=1)
        log_axes(ax, "movements", f"mean {label} error ({unit})")
    axes[0].legend(fontsize=8)
    figure.suptitle(
        f"{robot} on its reference box (dotted: 1% and 0.5% of reach, 0.05 and 0.02 rad; green: 0.01 mm, 1e-4 rad)",
        fontsize=10,
    )
    return figure


def summary_figures(by_arm: dict[str, dict[tuple, list[dict[str, Any]]]]) -> dict[str, Figure]:
    """Every arm's 1-NN curves on one plot (positions as a share of reach), and the ratio of movements.

    Parameters
    ----------
    by_arm : dict of str to dict of (procedure,) to list of dict
        Each arm's rows by procedure.

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        ``summary_errors`` (errors in % of reach and rad) and ``summary_ratio`` (standard /
        decomposed movements against precision).
    """
    errors, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ratios, ratio_axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for i, (robot, by) in enumerate(by_arm.items()):
        reach_mm = by[("decomposed",)][0]["reach_m"] * 1e3
        for ax, ratio_ax, key, scale in (
            (axes[0], ratio_axes[0], "position_mean_mm", 100.0 / reach_mm),
            (axes[1], ratio_axes[1], "orientation_mean_rad", 1.0),
        ):
            curves = {}
            for procedure, style in (("decomposed", "-"), ("standard", "--")):
                budgets, mean = seed_curve(by[(procedure,)], key)[:2]
                curves[procedure] = mean * scale
                # One legend entry per arm: the title says which line style is which procedure.
                label = robot if procedure == "decomposed" else None
                ax.plot(budgets, mean * scale, style, marker=".", color=f"C{i}", label=label)
            levels, needed = precision_curves(budgets, curves)
            ratio_ax.plot(levels, needed["standard"] / needed["decomposed"], marker=".", color=f"C{i}", label=robot)
    log_axes(axes[0], "movements", "mean position error (% of reach)")
    log_axes(axes[1], "movements", "mean orientation error (rad)")
    axes[0].legend(fontsize=8, loc="lower left")
    errors.suptitle("1-NN on every arm's reference box: decomposed (solid) vs standard (dashed)", fontsize=10)
    log_axes(ratio_axes[0], "position precision (% of reach)", "movements standard / decomposed")
    log_axes(ratio_axes[1], "orientation precision (rad)", "movements standard / decomposed")
    for ax in ratio_axes:
        ax.invert_xaxis()
    ratio_axes[0].legend(fontsize=8)
    ratios.suptitle(
        "How many times more movements the standard procedure needs, at the precisions both reach", fontsize=10
    )
    return {"summary_errors": errors, "summary_ratio": ratios}
