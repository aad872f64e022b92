"""The experiments: each a module with ``NAME``, ``HELP``, ``DEFAULT_SEEDS``, ``specs(options)``,
``run(spec)`` (one independent, seeded run) and ``report(rows, options, out)``; optionally
``add_arguments(parser)`` for its own options. Adding an experiment is adding a module here.
"""

from comparison.experiments import exact, learners, paper_nn, paper_psom, relearn, rl, strategies

EXPERIMENTS = {module.NAME: module for module in (paper_nn, paper_psom, strategies, relearn, learners, rl, exact)}

__all__ = ["EXPERIMENTS"]
