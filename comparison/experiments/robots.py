"""``robots``: every catalogue arm on its reference box, 1-NN decomposed vs standard and the exact decomposition.

Each arm of ``ik_env.ROBOTS`` (the offset-wrist arms included: the UR family, CRX, GoFa, HC10) learns on its
``"reference"`` workspace with three procedures: 1-NN components trained by the partially
overlapped strategy (``DecomposedIK``), 1-NN over all six joints trained by the standard one
(``DirectIK``), and the structure-aware ``learners.exact_decomposition`` within the arm's joint
limits. The arms whose wrist is not spherical (the Universal Robots, the CRX, the GoFa, the HC10) also
learn with ``decomposition.OffsetWristIK``, exact and with 1-NN halves (``OFFSET_PROCEDURES``),
where the spherical-wrist learners warn (``WristOffsetWarning``). Precisions are relative to the
arm's size where they are positions (a share of its reach), so that a 0.7 m and a 2.65 m arm are
held to the same standard.
"""

from __future__ import annotations

from comparison.experiments._robots_report import report
from comparison.experiments._robots_runs import (
    EXACT_BUDGETS,
    EXACT_TARGET,
    NN_BUDGETS,
    OFFSET_NN_LARGEST,
    OFFSET_PROCEDURES,
    PROCEDURES,
    QUERIES,
    QUERY_SEED,
    QUICK_EXACT_BUDGETS,
    QUICK_NN_BUDGETS,
    QUICK_ROBOTS,
    RESULT,
    check_result,
    run,
    specs,
)

# The experiment in two rooms: its runs (_robots_runs: specs, run, budgets, targets) and its report
# (_robots_report). Both are importable from here, as the CLI and the tests find an experiment.
__all__ = [
    "DEFAULT_SEEDS",
    "EXACT_BUDGETS",
    "EXACT_TARGET",
    "HELP",
    "NAME",
    "NN_BUDGETS",
    "OFFSET_NN_LARGEST",
    "OFFSET_PROCEDURES",
    "PROCEDURES",
    "QUERIES",
    "QUERY_SEED",
    "QUICK_EXACT_BUDGETS",
    "QUICK_NN_BUDGETS",
    "QUICK_ROBOTS",
    "RESULT",
    "check_result",
    "report",
    "run",
    "specs",
]

NAME = "robots"
HELP = (
    "every catalogue arm on its reference box: 1-NN decomposed vs standard (40 to 20000 movements) and the exact "
    "decomposition (40 to 400)"
)
DEFAULT_SEEDS = 3
