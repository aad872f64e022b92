"""``robots``: every catalogue arm on its reference box, 1-NN decomposed vs standard and the exact decomposition.

Each arm of ``ik_env.ROBOTS`` (the UR5 included, whose wrist is not spherical) learns on its
``"reference"`` workspace with three procedures: 1-NN components trained by the partially
overlapped strategy (``DecomposedIK``), 1-NN over all six joints trained by the standard one
(``DirectIK``), and the structure-aware ``learners.exact_decomposition`` within the arm's joint
limits. Precisions are relative to the arm's size where they are positions (a share of its
reach), so that a 0.7 m and a 2.65 m arm are held to the same standard.
"""

from __future__ import annotations

import math
import warnings
from argparse import Namespace
from typing import Any

import gymnasium as gym
import numpy as np
from matplotlib.figure import Figure
from sklearn.base import BaseEstimator
from sklearn.neighbors import KNeighborsRegressor

from comparison.experiment import COUNT, REAL, nullable, result_check
from comparison.reporting import (
    Report,
    group,
    log_axes,
    markdown_table,
    movements_for,
    plt,
    precision_curves,
    success_cell,
)
from decomposition import DecomposedIK, DirectIK, WristOffsetWarning, evaluate, train
from ik_env import ROBOTS, ArmGeometry
from learners import exact_decomposition

__all__ = ["DEFAULT_SEEDS", "HELP", "NAME", "RESULT", "check_result", "report", "run", "specs"]

NAME = "robots"
HELP = (
    "every catalogue arm on its reference box: 1-NN decomposed vs standard (40 to 20000 movements) and the exact "
    "decomposition (40 to 400)"
)
DEFAULT_SEEDS = 3
NN_BUDGETS = (40, 70, 100, 160, 280, 400, 700, 1100, 2000, 4000, 7000, 12000, 20000)
EXACT_BUDGETS = (40, 56, 64, 100, 200, 400)
QUICK_ROBOTS = ("puma560", "kuka-kr6-r700")
QUICK_NN_BUDGETS = (40, 280, 2000)
QUICK_EXACT_BUDGETS = (40, 64, 100)
QUERIES = 200
QUERY_SEED = 100_000  # queries come from seeds 100000 + seed, which no training uses
REACH_SHARES = (0.01, 0.005)  # position targets, as shares of the arm's reach
ORIENTATION_TARGETS = (0.05, 0.02)  # rad
EXACT_TARGET = (0.01, 1e-4)  # mm, rad: what counts as exact, as in the ``exact`` experiment
EXACT_AT = 100  # the budget within which the exact decomposition should be exact

PROCEDURES = ("decomposed", "standard", "exact")
LABELS = {
    "decomposed": "1-NN decomposed",
    "standard": "1-NN standard",
    "exact": "exact decomposition",
}
_STYLE = {"decomposed": "C0", "standard": "C1", "exact": "C2"}


def _learner(procedure: str, arm: ArmGeometry) -> tuple[BaseEstimator, str]:
    """The unfitted learner of ``procedure`` for ``arm`` and the strategy that trains it."""
    if procedure == "exact":
        return exact_decomposition(arm.joint_limits), "partially-overlapped"
    if procedure == "standard":
        return DirectIK(KNeighborsRegressor(n_neighbors=1)), "standard"
    return DecomposedIK(KNeighborsRegressor(n_neighbors=1)), "partially-overlapped"


def specs(options: Namespace) -> list[dict[str, Any]]:
    """One run per (arm, procedure, budget, seed).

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
        for procedure in PROCEDURES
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
    # On the UR5 every decomposed fit warns. The warning goes into the row rather than to the
    # stderr of every worker; any other warning is shown as usual.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", WristOffsetWarning)
        train(ik, env, strategy=strategy, movements=spec["movements"], random_state=spec["seed"])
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


def _curve(rows: list[dict[str, Any]], key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Budgets and, at each, the mean, smallest and largest of ``key`` over seeds."""
    by = group(rows, "movements")
    values = [np.array([r[key] for r in cell], dtype=float) for cell in by.values()]
    return (
        np.array([m for (m,) in by], dtype=float),
        np.array([v.mean() for v in values]),
        np.array([v.min() for v in values]),
        np.array([v.max() for v in values]),
    )


def _count(value: float) -> str:
    return "inf" if math.isinf(value) else f"{value:.0f}"


def _ratio(standard: float, decomposed: float, largest: float) -> str:
    """Standard / decomposed movements; a bound where one of them is not reached within ``largest``."""
    if math.isinf(standard) and math.isinf(decomposed):
        return "n/a"
    if math.isinf(standard):
        return f"> {largest / decomposed:.1f}"
    if math.isinf(decomposed):
        return f"< {standard / largest:.2g}"
    return f"{standard / decomposed:.1f}"


def _targets(reach_m: float) -> list[tuple[str, str, float]]:
    """(error key, label, target) for the four precisions, positions in mm."""
    return [
        *(
            ("position_mean_mm", f"{share:.1%} of reach ({share * reach_m * 1e3:.3g} mm)", share * reach_m * 1e3)
            for share in REACH_SHARES
        ),
        *(("orientation_mean_rad", f"{target:g} rad", target) for target in ORIENTATION_TARGETS),
    ]


def _needs(by: dict[tuple, list[dict[str, Any]]], key: str, target: float) -> tuple[float, float]:
    """Movements (decomposed, standard) for ``target``, interpolated in log-log on the seed means."""
    return tuple(movements_for(*_curve(by[(p,)], key)[:2], target) for p in ("decomposed", "standard"))


def _finest_common(by: dict[tuple, list[dict[str, Any]]], key: str) -> tuple[float, float, float]:
    """The standard's mean error at its largest budget and the movements each procedure needs for it.

    Neither 1-NN curve may reach the targets within the budgets; the standard's final error is
    the finest precision both reach, where the ratio of movements can still be measured.
    """
    budgets, standard = _curve(by[("standard",)], key)[:2]
    target = float(standard[-1])
    decomposed = movements_for(*_curve(by[("decomposed",)], key)[:2], target)
    return target, decomposed, movements_for(budgets, standard, target)


def _exact_reached(exact_rows: list[dict[str, Any]]) -> float:
    """The smallest budget at which the seed means of both mean errors are within `EXACT_TARGET`."""
    reached = [
        m
        for (m,), cell in group(exact_rows, "movements").items()
        if np.mean([r["position_mean_mm"] for r in cell]) <= EXACT_TARGET[0]
        and np.mean([r["orientation_mean_rad"] for r in cell]) <= EXACT_TARGET[1]
    ]
    return float(min(reached)) if reached else math.inf


def _mean(rows: list[dict[str, Any]], key: str) -> float:
    return float(np.mean([r[key] for r in rows]))


def _arm_figure(robot: str, by: dict[tuple, list[dict[str, Any]]], reach_m: float) -> Figure:
    """Mean error against movements for the three procedures (band: smallest to largest seed)."""
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, label, unit, lines in (
        (axes[0], "position_mean_mm", "position", "mm", [s * reach_m * 1e3 for s in REACH_SHARES]),
        (axes[1], "orientation_mean_rad", "orientation", "rad", list(ORIENTATION_TARGETS)),
    ):
        for procedure in PROCEDURES:
            budgets, mean, low, high = _curve(by[(procedure,)], key)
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


def _summary_figures(by_arm: dict[str, dict[tuple, list[dict[str, Any]]]]) -> dict[str, Figure]:
    """Every arm's 1-NN curves on one plot (positions as a share of reach), and the ratio of movements."""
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
                budgets, mean = _curve(by[(procedure,)], key)[:2]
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


def _wrist_note(by: dict[tuple, list[dict[str, Any]]]) -> str:
    """One sentence on the wrist check: the warnings raised and the misfit measured."""
    decomposed = by[("decomposed",)] + by[("exact",)]
    warned = sum(r["wrist_warnings"] > 0 for r in decomposed)
    offset = decomposed[0]["wrist_offset_mm"]
    residuals = [r["wrist_residual_mm"] for r in decomposed if r["wrist_residual_mm"] is not None]
    measured = (
        f"; the movements that held the arm fit one cross-point to {np.mean(residuals):.3g} mm RMS" if residuals else ""
    )
    if not warned:
        return f"Wrist: spherical (nominal offset {offset:.3g} mm), no `WristOffsetWarning`{measured}."
    return (
        f"Wrist: **not spherical** (nominal offset {offset:.3g} mm); `WristOffsetWarning` in {warned} of "
        f"{len(decomposed)} decomposed fits (caught and counted per run){measured}."
    )


def _introduction(by_arm: dict[str, dict[tuple, list[dict[str, Any]]]], rows: list[dict[str, Any]]) -> list[str]:
    """The title and the paragraph saying what ran: arms, seeds, queries, learners and budgets."""
    seeds = sorted({r["seed"] for r in rows})
    nn_budgets = sorted({r["movements"] for r in rows if r["procedure"] != "exact"})
    exact_budgets = sorted({r["movements"] for r in rows if r["procedure"] == "exact"})
    return [
        "# Every arm of the catalogue, on its reference box",
        "",
        f"{len(by_arm)} arm(s), {len(seeds)} seed(s), {rows[0]['queries']} queries each (query seeds "
        f"{QUERY_SEED} + seed, which no training uses). 1-NN: `DecomposedIK(KNeighborsRegressor(n_neighbors=1))`, "
        "partially overlapped strategy, against `DirectIK` 1-NN, standard strategy, at "
        f"{', '.join(map(str, nn_budgets))} movements. Exact: `learners.exact_decomposition(arm.joint_limits)`, "
        f"partially overlapped, at {', '.join(map(str, exact_budgets))} movements. Errors are the mean over the "
        "queries; curves and tables take the mean of that over seeds. Success: the share of answers within 1 mm "
        "and 0.01 rad of their query and inside the joint limits (blank where the rows lack it).",
        "",
    ]


def _nn_summary(by_arm: dict[str, dict[tuple, list[dict[str, Any]]]], largest: int) -> list[str]:
    """Across arms, the movements 1-NN decomposed and standard need for each precision and their errors at the end.

    ``largest`` is the largest 1-NN budget: a precision not reached within it makes a ratio a bound.
    """
    lines = [
        "## Summary: 1-NN, movements needed",
        "",
        "Decomposed / standard movements and the ratio standard / decomposed, interpolated in log-log between "
        f"budgets; `inf`: not reached within {largest} (a ratio is then a bound, `n/a` when neither "
        "reaches it). Then each procedure's mean errors at the largest budget, position as a share of the "
        "arm's reach, and at the standard's error there (the finest precision both reach) the movements each "
        "needs and their ratio.",
        "",
    ]
    header = [
        "arm",
        "1% of reach",
        "0.5% of reach",
        "0.05 rad",
        "0.02 rad",
        f"position at {largest}: decomposed / standard",
        f"orientation at {largest} (rad): decomposed / standard",
        "at the standard's position error",
        "at the standard's orientation error",
    ]
    table = []
    for robot, by in by_arm.items():
        reach_m = by[("decomposed",)][0]["reach_m"]
        cells = [f"`{robot}`"]
        for key, _, target in _targets(reach_m):
            decomposed, standard = _needs(by, key, target)
            cells.append(f"{_count(decomposed)} / {_count(standard)} ({_ratio(standard, decomposed, largest)})")
        for key, scale, digits in (("position_mean_mm", 0.1 / reach_m, ".2f"), ("orientation_mean_rad", 1.0, ".3f")):
            final = [_curve(by[(p,)], key)[1][-1] * scale for p in ("decomposed", "standard")]
            unit = "%" if key == "position_mean_mm" else ""
            cells.append(" / ".join(f"{value:{digits}}{unit}" for value in final))
        for key in ("position_mean_mm", "orientation_mean_rad"):
            _, decomposed, standard = _finest_common(by, key)
            cells.append(f"{_count(decomposed)} / {_count(standard)} ({_ratio(standard, decomposed, largest)})")
        table.append(cells)
    return [*lines, markdown_table(header, table), ""]


def _exact_summary(by_arm: dict[str, dict[tuple, list[dict[str, Any]]]]) -> list[str]:
    """Across arms, when the exact decomposition is exact and its errors at `EXACT_AT` movements."""
    lines = [
        "## Summary: the exact decomposition",
        "",
        f"Movements: the smallest budget at which both seed means are within {EXACT_TARGET[0]:g} mm and "
        f"{EXACT_TARGET[1]:g} rad (`inf`: at none). Exact answers: the share of queries within both.",
        "",
    ]
    header = [
        "arm",
        "wrist offset (mm)",
        "movements to 0.01 mm and 1e-4 rad",
        f"position mean at {EXACT_AT} (mm)",
        f"orientation mean at {EXACT_AT} (rad)",
        f"exact answers at {EXACT_AT} (%)",
        f"success at {EXACT_AT} (%)",
        "outside the joint limits, largest (%)",
    ]
    table = []
    for robot, by in by_arm.items():
        exact = by[("exact",)]
        at = [r for r in exact if r["movements"] == EXACT_AT]
        table.append(
            [
                f"`{robot}`",
                f"{exact[0]['wrist_offset_mm']:.3g}",
                _count(_exact_reached(exact)),
                f"{_mean(at, 'position_mean_mm'):.3g}" if at else "",
                f"{_mean(at, 'orientation_mean_rad'):.3g}" if at else "",
                f"{_mean(at, 'exact_pct'):.1f}" if at else "",
                success_cell(at),
                f"{max(r['outside_limits_pct'] for r in exact):.1f}",
            ]
        )
    return [*lines, markdown_table(header, table), ""]


def _arm_needs(by: dict[tuple, list[dict[str, Any]]], reach_m: float, largest: int) -> str:
    """One arm's table of the movements 1-NN decomposed and standard need for each precision."""
    table = []
    for key, label, target in _targets(reach_m):
        decomposed, standard = _needs(by, key, target)
        table.append([label, _count(decomposed), _count(standard), _ratio(standard, decomposed, largest)])
    return markdown_table(["precision", "decomposed", "standard", "ratio standard / decomposed"], table)


def _arm_nn_errors(by: dict[tuple, list[dict[str, Any]]], nn_budgets: list[int]) -> str:
    """One arm's table of the 1-NN mean errors and success rates at each budget, decomposed and standard."""
    table = []
    for m in nn_budgets:
        cells = [m]
        for procedure in ("decomposed", "standard"):
            cell = [r for r in by[(procedure,)] if r["movements"] == m]
            cells += [
                f"{_mean(cell, 'position_mean_mm'):.1f}",
                f"{_mean(cell, 'orientation_mean_rad'):.3f}",
                success_cell(cell),
            ]
        table.append(cells)
    header = [
        "movements",
        "decomposed position (mm)",
        "decomposed orientation (rad)",
        "decomposed success (%)",
        "standard position (mm)",
        "standard orientation (rad)",
        "standard success (%)",
    ]
    return markdown_table(header, table)


def _arm_exact_errors(by: dict[tuple, list[dict[str, Any]]]) -> str:
    """One arm's table of the exact decomposition's error statistics at each budget."""
    table = [
        [
            m,
            f"{_mean(cell, 'position_mean_mm'):.3g}",
            f"{_mean(cell, 'position_median_mm'):.3g}",
            f"{max(r['position_max_mm'] for r in cell):.3g}",
            f"{_mean(cell, 'orientation_mean_rad'):.3g}",
            f"{_mean(cell, 'orientation_median_rad'):.3g}",
            f"{max(r['orientation_max_rad'] for r in cell):.3g}",
            f"{_mean(cell, 'exact_pct'):.1f}",
            success_cell(cell),
            f"{_mean(cell, 'outside_limits_pct'):.1f}",
        ]
        for (m,), cell in group(by[("exact",)], "movements").items()
    ]
    header = [
        "exact: movements",
        "position mean (mm)",
        "median",
        "max",
        "orientation mean (rad)",
        "median",
        "max",
        "exact answers (%)",
        "success (%)",
        "outside the joint limits (%)",
    ]
    return markdown_table(header, table)


def _arm_section(
    robot: str, by: dict[tuple, list[dict[str, Any]]], nn_budgets: list[int], largest: int
) -> tuple[list[str], Figure]:
    """One arm's section of the report (its wrist, figure and three tables) and its figure."""
    reach_m = by[("decomposed",)][0]["reach_m"]
    name = f"errors_{robot}"
    lines = [
        f"## `{robot}`",
        "",
        f"Reach {reach_m:.3f} m. {_wrist_note(by)}",
        "",
        f"![error against movements, {robot}]({name}.png)",
        "",
        _arm_needs(by, reach_m, largest),
        "",
        _arm_nn_errors(by, nn_budgets),
        "",
        _arm_exact_errors(by),
        "",
    ]
    return lines, _arm_figure(robot, by, reach_m)


def report(rows: list[dict[str, Any]], options: Namespace) -> Report:
    """The Markdown report: summary tables across arms, then each arm's curves and tables.

    Parameters
    ----------
    rows : list of dict
        Each spec with what `run` returned.
    options : argparse.Namespace
        The experiment's options (unused: everything is in the rows).

    Returns
    -------
    Report
        ``results.md``'s text and the figures ``summary_errors``, ``summary_ratio`` and
        ``errors_<arm>`` for each arm.
    """
    by_arm = {robot: group(arm_rows, "procedure") for (robot,), arm_rows in group(rows, "robot").items()}
    nn_budgets = sorted({r["movements"] for r in rows if r["procedure"] != "exact"})
    largest = nn_budgets[-1]
    lines = [*_introduction(by_arm, rows), *_nn_summary(by_arm, largest), *_exact_summary(by_arm)]
    figures = _summary_figures(by_arm)
    lines += [
        "![1-NN error against movements, every arm](summary_errors.png)",
        "",
        "![ratio of movements, every arm](summary_ratio.png)",
        "",
    ]
    for robot, by in by_arm.items():
        section, figures[f"errors_{robot}"] = _arm_section(robot, by, nn_budgets, largest)
        lines += section
    return Report("\n".join(lines), figures)
