"""The experiments: each a module satisfying `comparison.experiment.Experiment` (``NAME``,
``HELP``, ``DEFAULT_SEEDS``, ``specs(options)``, ``run(spec)`` for one independent, seeded run
and ``report(rows, options)`` returning a `~comparison.reporting.Report`; optionally
``add_arguments(parser)`` for its own options). Adding an experiment is adding a module here;
each is checked against the protocol as it is registered.
"""

from comparison.experiment import Experiment, check_experiment
from comparison.experiments import (
    calibration,
    exact,
    learners,
    measurements,
    paper_nn,
    paper_psom,
    relearn,
    rl,
    robots,
    strategies,
)

EXPERIMENTS: dict[str, Experiment] = {
    experiment.NAME: experiment
    for experiment in map(
        check_experiment,
        (paper_nn, paper_psom, strategies, relearn, learners, rl, exact, robots, calibration, measurements),
    )
}

__all__ = ["EXPERIMENTS"]
