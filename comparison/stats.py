"""Statistics of runs: error summaries for a row, means over seeds, movements needed for a precision."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition import Evaluation

__all__ = ["error_statistics", "mean_sd", "movements_for", "precision_curves"]

_STATISTICS = {
    "mean": np.mean,
    "median": np.median,
    "p95": lambda values: np.percentile(values, 95),
    "max": np.max,
}


def error_statistics(
    evaluation: Evaluation, statistics: Sequence[str] = ("mean", "median", "p95", "max")
) -> dict[str, float]:
    """An ``Evaluation``'s position (mm) and orientation (rad) errors summarised for a run's row.

    Parameters
    ----------
    evaluation : decomposition.Evaluation
        Its ``position_mm`` (mm) and ``orientation_rad`` (rad) errors, one per query.
    statistics : sequence of {"mean", "median", "p95", "max"}
        The statistics to take, in this order.

    Returns
    -------
    dict of str to float
        Keys ``position_<statistic>_mm`` (mm) then ``orientation_<statistic>_rad`` (rad), for
        each of ``statistics`` in that order.
    """
    rows = {}
    for quantity, values, unit in (
        ("position", evaluation.position_mm, "mm"),
        ("orientation", evaluation.orientation_rad, "rad"),
    ):
        for statistic in statistics:
            rows[f"{quantity}_{statistic}_{unit}"] = float(_STATISTICS[statistic](values))
    return rows


def mean_sd(rows: list[dict[str, Any]], key: str) -> tuple[float, float]:
    """Mean and standard deviation of ``key`` over rows (over seeds).

    Parameters
    ----------
    rows : list of dict
        Rows of one table cell, each with a real ``key``.
    key : str
        The entry, in its own units (``position_mean_mm``: mm).

    Returns
    -------
    mean, sd : float
        In ``key``'s units; the population standard deviation (``ddof=0``).
    """
    values = np.array([row[key] for row in rows], dtype=float)
    return float(values.mean()), float(values.std())


def movements_for(movements: Sequence[float], errors: Sequence[float], target: float) -> float:
    """Movements at which an error curve first reaches ``target``, interpolated in log-log.

    Parameters
    ----------
    movements : sequence of float, shape (n,)
        The budgets, increasing, > 0.
    errors : sequence of float, shape (n,)
        The error at each budget (mm or rad, > 0).
    target : float
        The precision, in the errors' units, > 0.

    Returns
    -------
    float
        Movements; ``inf`` when the curve never reaches ``target``, the smallest budget when it
        starts below (an upper bound).
    """
    m, e = np.asarray(movements, dtype=float), np.asarray(errors, dtype=float)
    below = np.flatnonzero(e <= target)
    if not len(below):
        return float("inf")
    i = below[0]
    if i == 0:
        return float(m[0])
    x0, x1, y0, y1 = np.log(m[i - 1]), np.log(m[i]), np.log(e[i - 1]), np.log(e[i])
    return float(np.exp(x0 + (np.log(target) - y0) * (x1 - x0) / (y1 - y0)))


def precision_curves(
    movements: Sequence[float], curves: dict[str, Sequence[float]], points: int = 40
) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    """Movements each curve needs for a log-spaced range of precisions all of them reach.

    Parameters
    ----------
    movements : sequence of float, shape (n,)
        The budgets, increasing, > 0, shared by the curves.
    curves : dict of str to sequence of float, shape (n,)
        Error curves by name (mm or rad, > 0), at each budget.
    points : int
        How many precisions.

    Returns
    -------
    levels : ndarray, shape (points,)
        The precisions, from the coarsest every curve starts below to the finest every curve
        reaches, in the errors' units.
    needed : dict of str to ndarray, shape (points,)
        Per curve, the movements it needs for each level (`movements_for`).
    """
    finest = max(float(np.min(c)) for c in curves.values())
    coarsest = min(float(np.max(c)) for c in curves.values())
    levels = np.geomspace(coarsest, finest, points)
    return levels, {name: np.array([movements_for(movements, c, p) for p in levels]) for name, c in curves.items()}
