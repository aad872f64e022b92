"""Learning curves: error against movements for several procedures, and what they imply.

Shared by the experiments that train a fresh robot per (procedure, budget, seed) and evaluate it
on the paper's protocol: ``paper-nn``, ``strategies`` and ``learners``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from comparison.learner_spec import make_regressor
from comparison.reporting import (
    Report,
    group,
    log_axes,
    markdown_table,
    mean_sd,
    movements_for,
    plt,
    precision_curves,
)
from decomposition import DecomposedIK, DirectIK, evaluate, train
from ik_env import PumaIKEnv

__all__ = ["LABELS", "curve_specs", "report_curves", "run"]

LABELS = {
    "standard": "standard (direct)",
    "independent": "decomposed, independent",
    "partially-overlapped": "decomposed, partially overlapped",
    "fully-overlapped": "decomposed, fully overlapped",
    "sac": "SAC",
    "td3": "TD3",
    "ppo": "PPO",
    "sac-her": "SAC + HER",
}
_ERRORS = (("position_mean_mm", "position", "mm"), ("orientation_mean_rad", "orientation", "rad"))


def curve_specs(
    procedures: Iterable[str],
    budgets: Iterable[int],
    seeds: int,
    *,
    workspace: str,
    queries: int,
    learner: str,
    params: dict[str, Any],
) -> list[dict[str, Any]]:
    """One run per (budget, procedure, seed)."""
    return [
        {
            "procedure": procedure,
            "movements": int(movements),
            "seed": seed,
            "workspace": workspace,
            "queries": queries,
            "learner": learner,
            "params": params,
        }
        for movements in budgets
        for procedure in procedures
        for seed in range(seeds)
    ]


def run(spec: dict[str, Any]) -> dict[str, Any]:
    """Train a fresh robot's learner by ``spec["procedure"]`` and evaluate it."""
    env = PumaIKEnv(spec["workspace"])
    env.reset(seed=spec["seed"])
    regressor = make_regressor(spec["learner"], spec["params"])
    ik = DirectIK(regressor) if spec["procedure"] == "standard" else DecomposedIK(regressor)
    train(ik, env, strategy=spec["procedure"], movements=spec["movements"], random_state=spec["seed"])
    result = evaluate(ik, env, n_queries=spec["queries"], random_state=100_000 + spec["seed"]).as_dict()
    env.close()
    return {"spent": result.pop("movements"), **result}


def _mean_curves(rows):
    """{procedure: (budgets, {error key: (means, sds)})} over seeds."""
    curves = {}
    for (procedure,), proc_rows in group(rows, "procedure").items():
        by_budget = group(proc_rows, "movements")
        budgets = np.array([m for (m,) in by_budget])
        stats = {key: np.array([mean_sd(r, key) for r in by_budget.values()]) for key, _, _ in _ERRORS}
        curves[procedure] = (budgets, stats)
    return curves


def report_curves(
    rows: list[dict[str, Any]],
    *,
    title: str,
    targets: dict[str, tuple[float, ...]],
    paper: dict[tuple[str, float], tuple[str, str]] | None = None,
    figure_names: dict[str, str] | None = None,
    ratio_of: tuple[str, str] | None = None,
) -> Report:
    """The Markdown report of learning curves and its plots.

    ``targets`` lists, per error ("position", "orientation"), the precisions to tabulate;
    ``paper`` maps (error, precision) to the paper's movements for (decomposed, standard);
    ``ratio_of`` names the (numerator, denominator) procedures of the ratio plots.
    """
    names = {"errors": "error_vs_movements", **(figure_names or {})}
    curves = _mean_curves(rows)
    seeds = sorted({r["seed"] for r in rows})
    queries = rows[0]["queries"]
    lines = [f"# {title}", "", f"{len(seeds)} seed(s), {queries} queries each; mean +- sd over seeds.", ""]
    figures = {}

    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, (key, label, unit) in zip(axes, _ERRORS, strict=True):
        for procedure, (budgets, stats) in curves.items():
            mean, sd = stats[key][:, 0], stats[key][:, 1]
            ax.errorbar(budgets, mean, yerr=sd, marker="o", ms=3, capsize=2, label=LABELS.get(procedure, procedure))
        log_axes(ax, "movements", f"mean {label} error ({unit})")
    axes[0].legend()
    figure.suptitle(title)
    figures[names["errors"]] = figure
    lines += [f"![error against movements]({names['errors']}.png)", ""]

    header = ["movements"] + [f"{LABELS.get(p, p)} {label} ({unit})" for p in curves for _, label, unit in _ERRORS]
    budgets_all = sorted({r["movements"] for r in rows})
    table_rows = []
    for m in budgets_all:
        cells = [m]
        for budgets, stats in curves.values():
            for key, _, unit in _ERRORS:
                where = np.flatnonzero(budgets == m)
                if not len(where):
                    cells.append("")
                    continue
                mean, sd = stats[key][where[0]]
                cells.append(f"{mean:.2f} +- {sd:.2f}" if unit == "mm" else f"{mean:.4f} +- {sd:.4f}")
        table_rows.append(cells)
    lines += ["## Error against movements", "", markdown_table(header, table_rows), ""]

    lines += [
        "## Movements needed for a precision",
        "",
        "Interpolated in log-log between budgets; `inf`: not reached.",
        "",
    ]
    header = ["precision"] + [LABELS.get(p, p) for p in curves]
    if ratio_of:
        header.append(f"ratio {LABELS.get(ratio_of[0], ratio_of[0])} / {LABELS.get(ratio_of[1], ratio_of[1])}")
    if paper:
        header.append("paper (decomposed / standard)")
    need_rows = []
    for key, label, unit in _ERRORS:
        for target in targets.get(label, ()):
            needs = {p: movements_for(b, s[key][:, 0], target) for p, (b, s) in curves.items()}
            cells = [f"{target:g} {unit}"] + [f"{v:.0f}" for v in needs.values()]
            if ratio_of:
                cells.append(f"{needs[ratio_of[0]] / needs[ratio_of[1]]:.1f}")
            if paper:
                cells.append(" / ".join(paper[(label, target)]) if (label, target) in paper else "")
            need_rows.append(cells)
    lines += [markdown_table(header, need_rows), ""]

    for key, label, unit in _ERRORS:
        curve_means = {p: s[key][:, 0] for p, (_, s) in curves.items()}
        budgets = next(iter(curves.values()))[0]
        if any(len(b) != len(budgets) for b, _ in curves.values()):
            continue
        levels, needed = precision_curves(budgets, curve_means)
        figure, ax = plt.subplots(figsize=(5.5, 4.2))
        for procedure, values in needed.items():
            ax.plot(levels, values, marker=".", label=LABELS.get(procedure, procedure))
        if paper:
            points = [(p, float(v)) for (kind, p), pair in paper.items() if kind == label for v in pair]
            if points:
                ax.plot(*zip(*points, strict=True), "kx", ms=8, label="paper (decomposed, standard)")
        log_axes(ax, f"{label} precision ({unit})", "movements needed")
        ax.set_title(f"Movements needed for a {label} precision", fontsize=10)
        ax.invert_xaxis()
        ax.legend()
        name = names.get(f"needed_{label}", f"movements_for_{label}")
        figures[name] = figure
        lines += [f"![movements needed for each {label} precision]({name}.png)", ""]
        if ratio_of:
            figure, ax = plt.subplots(figsize=(5.5, 4.2))
            ax.plot(levels, needed[ratio_of[0]] / needed[ratio_of[1]], marker=".")
            log_axes(ax, f"{label} precision ({unit})", f"movements {LABELS[ratio_of[0]]} / {LABELS[ratio_of[1]]}")
            ax.invert_xaxis()
            name = names.get(f"ratio_{label}", f"ratio_{label}")
            figures[name] = figure
            lines += [f"![ratio of movements, {label}]({name}.png)", ""]
    return Report("\n".join(lines), figures)
