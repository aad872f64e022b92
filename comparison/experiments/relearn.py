"""``relearn``: on-line (fully overlapped) learning, then a perturbation mid-run, then relearning."""

from __future__ import annotations

from argparse import Namespace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from comparison.perturbations import PERTURBATIONS
from comparison.reporting import Report, group, markdown_table, plt
from decomposition import DecomposedIK, DirectIK, check_omega0, evaluate, train
from ik_env import PumaIKEnv

NAME = "relearn"
HELP = (
    "on-line learning with a perturbation mid-run (encoder, link length, bent gripper, last links), "
    "decomposed vs standard"
)
DEFAULT_SEEDS = 3
LEARNERS = ("decomposed", "decomposed, Omega_0 suspended", "standard")
OMEGA0_SLACK = 1.5  # Omega_0 counts as still accurate if the change left its error within this factor


def specs(options: Namespace) -> list[dict[str, Any]]:
    before, after, every = (600, 900, 150) if options.quick else (3000, 6000, 500)
    kinds = ("encoder shift", "bent gripper") if options.quick else tuple(PERTURBATIONS)
    return [
        {"kind": kind, "learner": learner, "seed": seed, "before": before, "after": after, "every": every}
        for kind in kinds
        for learner in LEARNERS
        for seed in range(options.seeds)
    ]


def run(spec: dict[str, Any]) -> dict[str, Any]:
    """Learn on-line, evaluating every ``every`` movements; the robot changes at ``before``.

    At the change the learner is evaluated twice, on the robot as it was and as it is now, so the
    jump the change causes is measured apart from what learning does afterwards.
    """
    env = PumaIKEnv("paper-nn")
    env.reset(seed=spec["seed"])
    strategy = "standard" if spec["learner"] == "standard" else "fully-overlapped"
    ik = DirectIK() if strategy == "standard" else DecomposedIK()
    rng = np.random.default_rng(spec["seed"])
    end = spec["before"] + spec["after"]
    movements, position, orientation, check = [], [], [], None

    def measure() -> None:
        result = evaluate(ik, env, n_queries=200, random_state=10_000 + spec["seed"])
        movements.append(env.movements)
        position.append(result.position_mean)
        orientation.append(result.orientation_mean)

    while env.movements < end:
        budget = min(spec["every"] - env.movements % spec["every"], end - env.movements)
        if env.movements < spec["before"]:
            budget = min(budget, spec["before"] - env.movements)
        train(ik, env, strategy=strategy, movements=int(budget), random_state=rng)
        measure()
        if env.movements == spec["before"]:
            suspend = spec["learner"].endswith("suspended")
            if suspend:  # Omega_0 measured on the robot as it was (6 movements, counted)
                baseline = check_omega0(ik, env, random_state=np.random.default_rng(spec["seed"]))
            env.perturb(PERTURBATIONS[spec["kind"]])
            measure()
            change_row = len(movements) - 1
            if suspend:  # ... and as it is now, at the same arm configurations
                check = check_omega0(ik, env, random_state=np.random.default_rng(spec["seed"]))
                if check <= OMEGA0_SLACK * baseline:
                    ik.set_params(learn_omega0=False)
                check = (baseline, check)
    env.close()
    return {
        "checkpoints": movements,
        "position_mm": position,
        "orientation_rad": orientation,
        "change_row": change_row,
        "omega0_check_rad": check,
    }


def _recovery(movements: ArrayLike, errors: ArrayLike, change_row: int) -> tuple[float, float, float]:
    """Error just before the change, just after it, and movements after it until back there."""
    movements, errors = np.asarray(movements), np.asarray(errors)
    pre, post = errors[change_row - 1], errors[change_row]
    back = np.flatnonzero((np.arange(len(errors)) > change_row) & (errors <= pre))
    needed = float(movements[back[0]] - movements[change_row - 1]) if len(back) else float("inf")
    return float(pre), float(post), needed


def report(rows: list[dict[str, Any]], options: Namespace) -> Report:
    before = rows[0]["before"]
    lines = ["# Relearning after a perturbation (fully overlapped on-line learning, 1-NN, paper-nn)", ""]
    lines += [
        f"Each robot learns on-line from random movements; at movement {before} its geometry changes and it",
        f"keeps learning for {rows[0]['after']} more. 'Omega_0 suspended' measures Omega_0 (6 movements each)",
        f"just before and just after the change and stops learning it when the change left its error within "
        f"{OMEGA0_SLACK}x. Mean over "
        f"{len({r['seed'] for r in rows})} seed(s).",
        "",
    ]
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    figure, axes = plt.subplots(2, len(kinds), figsize=(4.2 * len(kinds), 7), squeeze=False)
    table = []
    for column, kind in enumerate(kinds):
        for (learner,), cell in group([r for r in rows if r["kind"] == kind], "learner").items():
            checkpoints = cell[0]["checkpoints"]
            pos = np.mean([r["position_mm"] for r in cell], axis=0)
            ori = np.mean([r["orientation_rad"] for r in cell], axis=0)
            axes[0, column].plot(checkpoints, pos, marker=".", label=learner)
            axes[1, column].plot(checkpoints, ori, marker=".", label=learner)
            p = _recovery(checkpoints, pos, cell[0]["change_row"])
            o = _recovery(checkpoints, ori, cell[0]["change_row"])
            checks = [r["omega0_check_rad"] for r in cell if r["omega0_check_rad"] is not None]
            suspended = sum(
                1
                for r in cell
                if r["omega0_check_rad"] and r["omega0_check_rad"][1] <= OMEGA0_SLACK * r["omega0_check_rad"][0]
            )
            table.append(
                [
                    kind,
                    learner,
                    f"{p[0]:.1f} -> {p[1]:.1f} -> {pos[-1]:.1f}",
                    f"{p[2]:.0f}",
                    f"{o[0]:.4f} -> {o[1]:.4f} -> {ori[-1]:.4f}",
                    f"{o[2]:.0f}",
                    (
                        f"{np.mean([c[0] for c in checks]):.4f} -> {np.mean([c[1] for c in checks]):.4f}, "
                        f"suspended in {suspended}/{len(cell)}"
                    )
                    if checks
                    else "",
                ]
            )
        for row, unit in ((0, "position error (mm)"), (1, "orientation error (rad)")):
            ax = axes[row, column]
            ax.axvline(before, color="k", ls=":", lw=1)
            ax.set(yscale="log", xlabel="movements", ylabel=f"mean {unit}", title=kind if row == 0 else None)
            ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    header = [
        "perturbation",
        "learner",
        "position mm: before -> after -> end",
        "movements to recover position",
        "orientation rad: before -> after -> end",
        "movements to recover orientation",
        "Omega_0 check (rad)",
    ]
    lines += [
        markdown_table(header, table),
        "",
        "![error against movements, perturbation at the dotted line](relearn.png)",
        "",
    ]
    lines += [
        "'movements to recover': after the change, until the error is back at its value just before "
        "(inf: not within the run).",
        "",
    ]
    return Report("\n".join(lines), {"relearn": figure})
