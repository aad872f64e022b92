"""The ``robots`` experiment's runs: the arms, procedures and budgets (`specs`) and one run (`run`).

:mod:`comparison.experiments.robots` is the experiment; it reports what these runs return.
"""

from __future__ import annotations

import warnings
from argparse import Namespace
from typing import Any

import gymnasium as gym
import numpy as np
from sklearn.base import BaseEstimator
from sklearn.neighbors import KNeighborsRegressor

from comparison import progress
from comparison.experiment import COUNT, REAL, nullable, result_check
from decomposition import DecomposedIK, DirectIK, OffsetWristIK, WristOffsetWarning, evaluate, train
from ik_env import ROBOTS, ArmGeometry
from learners import exact_decomposition

__all__ = [
    "EXACT_BUDGETS",
    "EXACT_TARGET",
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
    "run",
    "specs",
]

NN_BUDGETS = (40, 70, 100, 160, 280, 400, 700, 1100, 2000, 4000, 7000, 12000, 20000)
EXACT_BUDGETS = (40, 56, 64, 100, 200, 400)
QUICK_ROBOTS = ("puma560", "kuka-kr6-r700")
QUICK_NN_BUDGETS = (40, 280, 2000)
QUICK_EXACT_BUDGETS = (40, 64, 100)
QUERIES = 200
QUERY_SEED = 100_000  # queries come from seeds 100000 + seed, which no training uses
EXACT_TARGET = (0.01, 1e-4)  # mm, rad: what counts as exact, as in the ``exact`` experiment
PROCEDURES = ("decomposed", "standard", "exact")
OFFSET_PROCEDURES = ("offset-wrist", "offset-wrist-nn")
"""Run on the arms whose wrist is not spherical: ``OffsetWristIK`` exact, and with 1-NN halves."""
OFFSET_NN_LARGEST = 4000
"""The largest budget of ``OffsetWristIK`` with 1-NN halves: its pair search costs n_arm tree queries a
query (about 1.5 min a run at 12000 movements, 200 queries), and ``benchmarks/bench_offset_wrist.py``
measured it matching the standard's errors at 20000 movements from 600."""


def _learner(procedure: str, arm: ArmGeometry) -> tuple[BaseEstimator, str]:
    """The unfitted learner of ``procedure`` for ``arm`` and the strategy that trains it."""
    if procedure == "exact":
        return exact_decomposition(arm.joint_limits), "partially-overlapped"
    if procedure == "offset-wrist":
        return OffsetWristIK(), "partially-overlapped"
    if procedure == "offset-wrist-nn":
        return OffsetWristIK(KNeighborsRegressor(n_neighbors=1)), "partially-overlapped"
    if procedure == "standard":
        return DirectIK(KNeighborsRegressor(n_neighbors=1)), "standard"
    return DecomposedIK(KNeighborsRegressor(n_neighbors=1)), "partially-overlapped"


def specs(options: Namespace) -> list[dict[str, Any]]:
    """One run per (arm, procedure, budget, seed); `OFFSET_PROCEDURES` only on offset-wrist arms (1-NN to 4000).

    Parameters
    ----------
    options : argparse.Namespace
        ``quick`` (2 arms, 3 + 3 budgets) and ``seeds``.

    Returns
    -------
    list of dict
        ``robot``, ``procedure``, ``movements``, ``seed``, ``workspace`` and ``queries``.
    """
    robots = QUICK_ROBOTS if options.quick else tuple(ROBOTS)
    budgets = {
        "decomposed": QUICK_NN_BUDGETS if options.quick else NN_BUDGETS,
        "standard": QUICK_NN_BUDGETS if options.quick else NN_BUDGETS,
        "exact": QUICK_EXACT_BUDGETS if options.quick else EXACT_BUDGETS,
    }
    budgets["offset-wrist"] = budgets["exact"]
    budgets["offset-wrist-nn"] = tuple(m for m in budgets["decomposed"] if m <= OFFSET_NN_LARGEST)
    return [
        {
            "robot": robot,
            "procedure": procedure,
            "movements": int(movements),
            "seed": seed,
            "workspace": "reference",
            "queries": QUERIES,
        }
        for robot in robots
        for procedure in PROCEDURES + (OFFSET_PROCEDURES if ROBOTS[robot].wrist_offset > 0 else ())
        for movements in budgets[procedure]
        for seed in range(options.seeds)
    ]


def run(spec: dict[str, Any]) -> dict[str, Any]:
    """Train a fresh arm's learner by ``spec["procedure"]`` and evaluate it on fresh queries.

    Parameters
    ----------
    spec : dict
        As `specs` makes them.

    Returns
    -------
    dict
        Movements spent; mean, median and largest position (mm) and orientation (rad) errors;
        the share of answers within `EXACT_TARGET` and outside the joint limits (%); the arm's
        reach (m) and nominal wrist offset (mm); how many ``WristOffsetWarning`` the run raised
        and the wrist misfit the decomposition measured (mm, None for the standard procedure);
        ``evaluate``'s success rate (within 1 mm and 0.01 rad, inside the joint limits).
    """
    arm = ROBOTS[spec["robot"]]
    env = gym.make("ArmIK-v0", robot=spec["robot"], workspace=spec["workspace"])
    env.reset(seed=spec["seed"])
    ik, strategy = _learner(spec["procedure"], arm)
    progress.follow(spec["movements"], lambda: env.unwrapped.robot.movements)
    progress.stage("learning")
    # On the UR5 every decomposed fit warns. The warning goes into the row rather than to the
    # stderr of every worker; any other warning is shown as usual.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", WristOffsetWarning)
        train(ik, env, strategy=strategy, movements=spec["movements"], random_state=spec["seed"])
        progress.stage("evaluating")
        result = evaluate(ik, env, n_queries=spec["queries"], random_state=QUERY_SEED + spec["seed"])
    env.close()
    wrist = [w for w in caught if issubclass(w.category, WristOffsetWarning)]
    for w in caught:
        if not issubclass(w.category, WristOffsetWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)
    residual = getattr(ik, "wrist_residual_", None)
    p, o = result.position_mm, result.orientation_rad
    return {
        "spent": result.movements,
        "position_mean_mm": float(p.mean()),
        "position_median_mm": float(np.median(p)),
        "position_max_mm": float(p.max()),
        "orientation_mean_rad": float(o.mean()),
        "orientation_median_rad": float(np.median(o)),
        "orientation_max_rad": float(o.max()),
        "exact_pct": 100.0 * float(np.mean((p <= EXACT_TARGET[0]) & (o <= EXACT_TARGET[1]))),
        "outside_limits_pct": 100.0 * result.n_outside_limits / len(p),
        "success_rate": result.success_rate,
        "reach_m": float(arm.reach),
        "wrist_offset_mm": 1000.0 * float(arm.wrist_offset),
        "wrist_warnings": len(wrist),
        "wrist_residual_mm": None if residual is None else 1000.0 * float(residual),
    }


RESULT = {
    "spent": COUNT,
    **{
        f"{quantity}_{statistic}_{unit}": REAL
        for quantity, unit in (("position", "mm"), ("orientation", "rad"))
        for statistic in ("mean", "median", "max")
    },
    "exact_pct": REAL,
    "outside_limits_pct": REAL,
    "success_rate": REAL,
    "reach_m": REAL,
    "wrist_offset_mm": REAL,
    "wrist_warnings": COUNT,
    "wrist_residual_mm": nullable(REAL),
}
"""What `run` returns; results saved before ``evaluate`` counted successes lack ``success_rate``."""


check_result = result_check(RESULT)
"""The experiment's check of a result (``comparison.experiment.result_check``)."""
