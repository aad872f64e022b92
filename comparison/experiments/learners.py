"""``learners``: the Sec. IV-A protocol for any regressor, decomposed vs standard."""

from __future__ import annotations

from argparse import ArgumentParser, Namespace
from typing import Any

from comparison.experiments._curves import check_result as check_result  # the experiment's result check
from comparison.experiments._curves import curve_specs, report_curves
from comparison.experiments._curves import run as run  # the experiment's run function
from comparison.learner_spec import DEFAULT_LEARNER, make_regressor, parse_params
from comparison.reporting import Report

NAME = "learners"
HELP = "decomposed vs standard for any regressor: --learner module:Class --param name=value"
BUDGETS = (40, 100, 280, 700, 2000, 5000, 12000)
QUICK_BUDGETS = (40, 280, 1000)
TARGETS = {"position": (50.0, 20.0, 10.0), "orientation": (0.1, 0.04, 0.02)}
DEFAULT_SEEDS = 3


def add_arguments(parser: ArgumentParser) -> None:
    """The experiment's own options: ``--learner``, ``--param`` (repeatable) and ``--workspace``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The experiment's subcommand parser, extended in place.
    """
    parser.add_argument("--learner", default=DEFAULT_LEARNER, help="module:Class of a regressor (default: %(default)s)")
    parser.add_argument("--param", action="append", default=[], help="name=value for the regressor; repeatable")
    parser.add_argument("--workspace", default="paper-nn", help="paper-nn, paper-psom or full (default: %(default)s)")


def specs(options: Namespace) -> list[dict[str, Any]]:
    """One run per (budget, strategy, seed) of the ``--learner`` regressor, decomposed vs standard.

    Parameters
    ----------
    options : argparse.Namespace
        ``quick``, ``seeds``, ``learner`` (``module:Class``), ``param`` (``name=value`` items) and
        ``workspace``.

    Returns
    -------
    list of dict
        As ``_curves.curve_specs`` makes them.

    Raises
    ------
    ValueError
        When the regressor cannot be made from ``learner`` and ``param`` (before any run).
    """
    params = parse_params(options.param)
    make_regressor(options.learner, params)  # fail now, not in a worker
    return curve_specs(
        ("partially-overlapped", "standard"),
        QUICK_BUDGETS if options.quick else BUDGETS,
        options.seeds,
        workspace=options.workspace,
        queries=200,
        learner=options.learner,
        params=params,
    )


def report(rows: list[dict[str, Any]], options: Namespace) -> Report:
    """The Markdown report: the movements the regressor needs, decomposed and standard, for each target.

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
    params = ", ".join(f"{k}={v!r}" for k, v in rows[0]["params"].items())
    return report_curves(
        rows,
        title=f"{rows[0]['learner']}({params}) on {rows[0]['workspace']}, decomposed vs standard",
        targets=TARGETS,
        ratio_of=("standard", "partially-overlapped"),
    )
