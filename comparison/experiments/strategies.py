"""``strategies``: the three learning strategies side by side (1-NN, ``paper-nn``)."""

from __future__ import annotations

from argparse import Namespace
from typing import Any

from comparison.experiments._curves import check_result as check_result  # the experiment's result check
from comparison.experiments._curves import curve_specs, report_curves
from comparison.experiments._curves import run as run  # the experiment's run function
from comparison.learner_spec import DEFAULT_LEARNER
from comparison.reporting import Report

NAME = "strategies"
HELP = "independent, partially and fully overlapped learning (and standard) side by side: movements to each precision"
BUDGETS = (40, 100, 280, 700, 2000, 5000, 12000)
QUICK_BUDGETS = (40, 280, 1000)
TARGETS = {"position": (50.0, 30.0, 20.0, 10.0), "orientation": (0.1, 0.05, 0.03, 0.02)}
DEFAULT_SEEDS = 3


def specs(options: Namespace) -> list[dict[str, Any]]:
    """One run per (budget, strategy, seed) of 1-NN on paper-nn, for the four strategies.

    Parameters
    ----------
    options : argparse.Namespace
        ``quick`` (``QUICK_BUDGETS``) and ``seeds``.

    Returns
    -------
    list of dict
        As ``_curves.curve_specs`` makes them.
    """
    return curve_specs(
        ("independent", "partially-overlapped", "fully-overlapped", "standard"),
        QUICK_BUDGETS if options.quick else BUDGETS,
        options.seeds,
        workspace="paper-nn",
        queries=200,
        learner=DEFAULT_LEARNER,
        params={"n_neighbors": 1},
    )


def report(rows: list[dict[str, Any]], options: Namespace) -> Report:
    """The Markdown report: the movements each strategy needs for each position and orientation target.

    Parameters
    ----------
    rows : list of dict
        Each spec with what `run` returned (errors in mm and rad).
    options : argparse.Namespace
        The experiment's options (``quick`` and ``seeds``); the rows hold what the report needs.

    Returns
    -------
    Report
        ``results.md``'s text and the curves' figures.
    """
    return report_curves(rows, title="Learning strategies, 1-NN on paper-nn", targets=TARGETS)
