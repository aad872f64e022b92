"""``paper-nn``: Sec. IV-A, 1-NN standard against decomposed (partially overlapped), Figs. 3-6."""

from __future__ import annotations

from argparse import Namespace
from typing import Any

from comparison.experiments._curves import check_result as check_result  # the experiment's result check
from comparison.experiments._curves import curve_specs, report_curves
from comparison.experiments._curves import run as run  # the experiment's run function
from comparison.learner_spec import DEFAULT_LEARNER
from comparison.reporting import Report

NAME = "paper-nn"
HELP = "Sec. IV-A: 1-NN, decomposed (partially overlapped) vs standard on paper-nn, 40 to 45000 movements (Figs. 3-6)"
BUDGETS = (40, 70, 100, 160, 280, 400, 700, 1100, 2000, 4000, 7000, 12000, 20000, 30000, 45000)
QUICK_BUDGETS = (40, 100, 280, 700, 2000)
TARGETS = {"position": (50.0, 30.0, 20.0), "orientation": (0.1, 0.05, 0.04)}
# The paper's Sec. IV-A figures, as movements (decomposed, standard). It prints 0.4 rad for the
# last; the standard's 35000 movements make clear that 0.04 is meant.
PAPER = {
    ("position", 50.0): ("40", "280"),
    ("position", 20.0): ("400", "45000"),
    ("orientation", 0.1): ("90", "440"),
    ("orientation", 0.04): ("1100", "35000"),
}
FIGURES = {
    "needed_position": "fig3_movements_for_position",
    "needed_orientation": "fig4_movements_for_orientation",
    "ratio_position": "fig5_ratio_position",
    "ratio_orientation": "fig6_ratio_orientation",
}
DEFAULT_SEEDS = 5


def specs(options: Namespace) -> list[dict[str, Any]]:
    """One run per (budget, strategy, seed) of 1-NN on paper-nn, partially overlapped vs standard.

    Parameters
    ----------
    options : argparse.Namespace
        ``quick`` (``QUICK_BUDGETS``) and ``seeds``.

    Returns
    -------
    list of dict
        As ``_curves.curve_specs`` makes them.
    """
    budgets = QUICK_BUDGETS if options.quick else BUDGETS
    return curve_specs(
        ("partially-overlapped", "standard"),
        budgets,
        options.seeds,
        workspace="paper-nn",
        queries=200,
        learner=DEFAULT_LEARNER,
        params={"n_neighbors": 1},
    )


def report(rows: list[dict[str, Any]], options: Namespace) -> Report:
    """The Markdown report: the movements needed for the paper's targets beside the paper's figures (Sec. IV-A).

    Parameters
    ----------
    rows : list of dict
        Each spec with what `run` returned (errors in mm and rad).
    options : argparse.Namespace
        The experiment's options (``quick`` and ``seeds``); the rows hold what the report needs.

    Returns
    -------
    Report
        ``results.md``'s text and Figs. 3 to 6 (``FIGURES``).
    """
    return report_curves(
        rows,
        title="Sec. IV-A: nearest neighbour on paper-nn, decomposed vs standard",
        targets=TARGETS,
        paper=PAPER,
        figure_names=FIGURES,
        ratio_of=("standard", "partially-overlapped"),
    )
