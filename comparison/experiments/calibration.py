"""``calibration``: learned or calibrated? CalibratedIK against learned IKs on geometric and non-geometric errors."""

from __future__ import annotations

from argparse import ArgumentParser, ArgumentTypeError, Namespace
from typing import Any

import numpy as np

from comparison import progress
from comparison.experiment import REAL, result_check
from comparison.experiments._calibration_figure import error_figure
from comparison.experiments._calibration_summary import mean, success_part, summary
from comparison.perturbations import PERTURBATIONS
from comparison.reporting import (
    Report,
    error_statistics,
    group,
    markdown_table,
)
from decomposition import DecomposedIK, DirectIK, OffsetWristIK, evaluate, minimum_movements, train
from ik_env import PUMA560, ROBOTS, ArmGeometry, ArmIKEnv, Perturbation, PumaIKEnv
from learners import AdaptiveIK, CalibratedDecomposition, CalibratedIK, exact_decomposition, residual_decomposition

NAME = "calibration"
HELP = "CalibratedIK against learned IKs on geometric and non-geometric errors, with and without sensor noise"
DEFAULT_SEEDS = 3
BUDGETS = (6, 12, 16, 40, 64, 400, 4000)
QUICK_BUDGETS = (12, 64)
NOISE = {"noise-free": (0.0, 0.0), "noisy": (1e-4, 1e-3)}  # position m, orientation rad (sd)
TARGETS_MM = (0.1, 0.01)
# Joint compliance of the PUMA: 1e5 N m/rad on joints 1-3, 2e4 on the wrist (docs/env.md: the
# order of magnitude, not a measured table); periodic errors of 20 and 10 arcsec once and twice a
# revolution; thermal growth of 1e-4 (about 8 K of steel) with a time constant of 1000 movements.
COMPLIANCE = np.array([1e-5, 1e-5, 1e-5, 5e-5, 5e-5, 5e-5])
KINDS: dict[str, Perturbation] = {
    **PERTURBATIONS,
    "compliance 2 kg": Perturbation(joint_compliance=COMPLIANCE, payload=2.0),
    "compliance 5 kg": Perturbation(joint_compliance=COMPLIANCE, payload=5.0),
    "periodic": Perturbation(
        periodic_amplitude=np.tile([1e-4, 5e-5], (6, 1)), periodic_phase=np.tile([0.3, 1.1], (6, 1))
    ),
    "thermal": Perturbation(thermal_growth=1e-4, thermal_time_constant=1000.0),
    "varying payload": Perturbation(joint_compliance=COMPLIANCE),
}
# The paper's future work: a payload that changes between movements, known to the learner
# (``SimulatedRobot(payload_range=...)``); each training movement and each query carries one.
PAYLOAD_RANGES = {"varying payload": (0.0, 5.0)}
PAYLOAD_BUDGET = 1000  # issue's comparison of payload-aware and payload-blind learners, added to that kind's budgets
QUICK_KINDS = ("encoder shift", "compliance 5 kg")
LEARNERS = (
    "calibrated",
    "elasto-geometric",
    "adaptive",
    "exact",
    "exact, degree 2",
    "exact, payload-aware",
    "exact, degree 2, payload-aware",
    "residual exact",
    "residual 1-NN",
    "1-NN decomposed",
    "1-NN standard",
    "elasto-geometric, payload-blind",
    "adaptive, payload-blind",
    "offset-wrist",
    "calibrated residual exact",
    "calibrated residual 1-NN",
)
# The payload-blind twins of the learners that take the payload: run where a payload varies only.
BLIND = ("elasto-geometric, payload-blind", "adaptive, payload-blind")
# The payload-aware decompositions (their blind twins are "exact" and "exact, degree 2"): likewise.
AWARE = ("exact, payload-aware", "exact, degree 2, payload-aware")
# On another arm than the PUMA (``--robot``): the geometric changes its table takes, and the learners
# that need no PUMA-specific model (masses for the elasto-geometric terms, a closed form for the
# residual components).
OTHER_ARM_LEARNERS = ("calibrated", "exact", "1-NN decomposed", "1-NN standard", "offset-wrist")
# Run on the PUMA only when named (``--learners``): its stored results predate them.
PUMA_ON_REQUEST = ("offset-wrist", "calibrated residual exact", "calibrated residual 1-NN")
STRATEGY = {
    name: "standard"
    if name in ("calibrated", "elasto-geometric", "adaptive", "1-NN standard", *BLIND)
    else "partially-overlapped"
    for name in LEARNERS
}
# At 64 movements and more the exact basis spans the correction: the residual exact learner is the
# exact one there (tests/test_residual.py), at several times its cost (a forward model without an
# analytic Jacobian).
RESIDUAL_EXACT_UP_TO = 400
# The second-harmonic basis has 125 terms a component: from 400 movements on it is determined.
DEGREE_2_FROM = 400


def make_learner(name: str, arm: ArmGeometry = PUMA560) -> Any:
    """An unfitted learner by its name in ``LEARNERS``.

    Parameters
    ----------
    name : str
        One of ``LEARNERS``.
    arm : ArmGeometry
        The robot's nominal description.

    Returns
    -------
    Any
        A ``CalibratedIK``, ``DecomposedIK`` or ``DirectIK`` as that name sets it up.

    Raises
    ------
    ValueError
        For a name not in ``LEARNERS``.
    """
    limits = arm.joint_limits
    if name == "calibrated":
        return CalibratedIK(arm)
    if name == "elasto-geometric":
        return AdaptiveIK(arm, correction=False, harmonics=0)
    if name == "adaptive":
        return AdaptiveIK(arm)
    if name == "elasto-geometric, payload-blind":
        return AdaptiveIK(arm, correction=False, harmonics=0, use_payload=False)
    if name == "adaptive, payload-blind":
        return AdaptiveIK(arm, use_payload=False)
    if name == "exact":
        return exact_decomposition(limits)
    if name == "exact, degree 2":
        return exact_decomposition(limits, degree=2)
    if name in AWARE:
        return exact_decomposition(limits, degree=2 if "degree 2" in name else 1, payload=True)
    if name == "residual exact":
        return residual_decomposition(limits)
    if name == "residual 1-NN":
        return DecomposedIK(residual=True)
    if name.startswith("calibrated residual"):  # the residual decompositions learned from the calibrated model
        return CalibratedDecomposition(arm, decomposition=None if "exact" in name else DecomposedIK(residual=True))
    if name == "1-NN decomposed":
        return DecomposedIK()
    if name == "1-NN standard":
        return DirectIK()
    if name == "offset-wrist":
        return OffsetWristIK()
    raise ValueError(f"learner must be one of {LEARNERS}, got {name!r}")


def _budget(text: str) -> int:
    """A ``--budgets`` value: a positive number of movements."""
    value = int(text)
    if value < 1:
        raise ArgumentTypeError(f"a budget is a positive number of movements, got {text!r}")
    return value


def add_arguments(parser: ArgumentParser) -> None:
    """The experiment's own options: ``--learners`` (names of ``LEARNERS``; default all), ``--kinds``,
    ``--budgets`` and ``--robot``."""
    parser.add_argument(
        "--learners",
        nargs="+",
        choices=LEARNERS,
        default=None,
        metavar="LEARNER",
        help="the learners to run, of: " + "; ".join(LEARNERS) + " (default: all; quote names with spaces)",
    )
    parser.add_argument(
        "--kinds",
        nargs="+",
        choices=tuple(KINDS),
        default=None,
        metavar="KIND",
        help="the errors to run, of: " + "; ".join(KINDS) + " (default: all, or the quick ones with --quick)",
    )
    parser.add_argument(
        "--budgets",
        nargs="+",
        type=_budget,
        default=None,
        metavar="M",
        help=f"the movement budgets, every learner at each it can start from (default {BUDGETS}, where "
        f"`residual exact` stops at {RESIDUAL_EXACT_UP_TO})",
    )
    parser.add_argument(
        "--robot",
        choices=sorted(ROBOTS),
        default="puma560",
        help="the arm (default the PUMA 560 on paper-psom; others on their reference box, with the geometric "
        "changes their table takes and the learners " + ", ".join(OTHER_ARM_LEARNERS) + ")",
    )


def _learners(options: Namespace) -> tuple[str, ...]:
    """The learners ``--learners`` names, in ``LEARNERS``' order (all when it names none)."""
    on_puma = getattr(options, "robot", "puma560") == "puma560"
    usable = LEARNERS if on_puma else OTHER_ARM_LEARNERS
    default = tuple(name for name in usable if not (on_puma and name in PUMA_ON_REQUEST))
    chosen = getattr(options, "learners", None) or default
    return tuple(name for name in LEARNERS if name in chosen and name in usable)


def _kinds(options: Namespace) -> tuple[str, ...]:
    """The error kinds: all (``QUICK_KINDS`` quick) on the PUMA; on another arm the geometric ones its table takes."""
    chosen = getattr(options, "kinds", None)
    kinds = tuple(k for k in KINDS if k in chosen) if chosen else QUICK_KINDS if options.quick else tuple(KINDS)
    robot = getattr(options, "robot", "puma560")
    if robot == "puma560":
        return kinds

    def takes(kind: str) -> bool:
        try:
            ROBOTS[robot].perturbed(KINDS[kind])
        except ValueError:
            return False
        return True

    return tuple(kind for kind in kinds if kind in PERTURBATIONS and takes(kind))


def specs(options: Namespace) -> list[dict[str, Any]]:
    """One run per (error kind, noise, learner, budget, seed), the budgets each learner can use.

    Parameters
    ----------
    options : argparse.Namespace
        ``quick`` (``QUICK_KINDS``, noise-free, ``QUICK_BUDGETS``), ``seeds``, ``learners``
        (names of ``LEARNERS``, or None for all) and ``kinds`` (names of ``KINDS``, or None). The
        payload-blind learners run on the varying payload only, which also runs at
        ``PAYLOAD_BUDGET`` movements.

    Returns
    -------
    list of dict
        ``kind``, ``noise``, ``learner``, ``movements`` and ``seed``.
    """
    kinds = _kinds(options)
    robot = getattr(options, "robot", "puma560")
    where = {} if robot == "puma560" else {"robot": robot}  # the PUMA's specs stay as they were
    noises = ("noise-free",) if options.quick else tuple(NOISE)
    given = getattr(options, "budgets", None)
    budgets = tuple(given) if given else QUICK_BUDGETS if options.quick else BUDGETS
    learners = _learners(options)
    return [
        {"kind": kind, "noise": noise, "learner": learner, "movements": m, "seed": s, **where}
        for kind in kinds
        for noise in noises
        for learner in learners
        for m in (sorted({*budgets, PAYLOAD_BUDGET}) if kind in PAYLOAD_RANGES and not options.quick else budgets)
        if m >= minimum_movements(STRATEGY[learner])
        and not (learner == "residual exact" and m > RESIDUAL_EXACT_UP_TO and not given)
        and not ("degree 2" in learner and m < DEGREE_2_FROM)
        and (learner not in (*BLIND, *AWARE) or kind in PAYLOAD_RANGES)
        for s in range(options.seeds)
    ]


def run(spec: dict[str, Any]) -> dict[str, Any]:
    """Train ``spec["learner"]`` on the arm (``spec["robot"]``, else the PUMA 560) with ``spec["kind"]``; evaluate it.

    Parameters
    ----------
    spec : dict
        As `specs` makes them.

    Returns
    -------
    dict
        Mean, 95th percentile and largest position (mm) and orientation (rad) errors over 200
        fresh queries, and ``evaluate``'s success rate.
    """
    position_noise, orientation_noise = NOISE[spec["noise"]]
    robot = spec.get("robot", "puma560")
    settings = {
        "position_noise": position_noise,
        "orientation_noise": orientation_noise,
        "perturbations": [(0, KINDS[spec["kind"]])],
        "payload_range": PAYLOAD_RANGES.get(spec["kind"]),
    }
    env = PumaIKEnv("paper-psom", **settings) if robot == "puma560" else ArmIKEnv("reference", robot=robot, **settings)
    env.reset(seed=spec["seed"])
    progress.follow(spec["movements"], lambda: env.robot.movements)
    progress.stage("learning")
    ik = train(
        make_learner(spec["learner"], ROBOTS[robot]),
        env,
        strategy=STRATEGY[spec["learner"]],
        movements=spec["movements"],
        random_state=spec["seed"],
    )
    # Fresh queries: a seed no run trains with.
    progress.stage("evaluating")
    result = evaluate(ik, env, n_queries=200, random_state=100_000 + spec["seed"])
    env.close()
    return {**error_statistics(result, ("mean", "p95", "max")), "success_rate": result.success_rate}


RESULT = {
    **{
        f"{quantity}_{statistic}_{unit}": REAL
        for quantity, unit in (("position", "mm"), ("orientation", "rad"))
        for statistic in ("mean", "p95", "max")
    },
    "success_rate": REAL,
}
"""What `run` returns; results saved before ``evaluate`` counted successes lack ``success_rate``."""


check_result = result_check(RESULT)
"""The experiment's check of a result (``comparison.experiment.result_check``)."""


def report(rows: list[dict[str, Any]], options: Namespace) -> Report:
    """The Markdown report: per error kind, the movements each learner needs for each position target.

    And each learner's errors at 16 and 400 movements.

    Parameters
    ----------
    rows : list of dict
        Each spec with what `run` returned (errors in mm and rad).
    options : argparse.Namespace
        The experiment's options (``quick`` and ``seeds``); the rows hold what the report needs.

    Returns
    -------
    Report
        ``results.md``'s text and its figures.
    """
    seeds = len({r["seed"] for r in rows})
    robot = rows[0].get("robot", "puma560")
    where = "The PUMA 560 on `paper-psom`" if robot == "puma560" else f"`{robot}` on its reference box"
    nominal = "PUMA560" if robot == "puma560" else f'ROBOTS["{robot}"]'
    lines = [
        "# Learned or calibrated? CalibratedIK against learned IKs on geometric and non-geometric errors",
        "",
        f"{where}, changed from its nominal description from the first movement. Learners:",
        f"`CalibratedIK({nominal})` (identifies the kinematic parameters, standard procedure: random movements),",
        f"`elasto-geometric` (`AdaptiveIK({nominal}, correction=False, harmonics=0)`: the calibration with joint",
        f"compliance under gravity and payload identified with the geometry), `adaptive` (`AdaptiveIK({nominal})`:",
        "that, each joint's periodic error to the second harmonic, and a smooth correction of what is left; both",
        "standard procedure; on `varying payload` each movement and query carries 0-5 kg, which they take as an",
        "input, and their `payload-blind` twins do not; `payload-aware`: the exact decompositions with the",
        "payload as an input of tau and Omega_0, `exact_decomposition(payload=True)`),",
        "`exact` (`learners.exact_decomposition`), `exact, degree 2` (its basis with second harmonics, 125 terms a",
        f"component, from {DEGREE_2_FROM} movements), `residual exact` (`learners.residual_decomposition`: the exact",
        "components learning from the nominal model), `residual 1-NN` (`DecomposedIK(residual=True)`),",
        "`calibrated residual exact` and `calibrated residual 1-NN` (both learning from the calibrated model instead,",
        "`learners.CalibratedDecomposition`),",
        "`1-NN decomposed` and `1-NN standard` (the paper's), `offset-wrist` (`decomposition.OffsetWristIK()`). "
        "Decomposed learners use the partially overlapped",
        "strategy.",
        f"200 queries on a fresh seed; the mean over {seeds} seed(s) of each statistic. Noisy: sensor noise of sd",
        "0.1 mm per coordinate and 0.001 rad per rotation-vector component. Movements to a precision are",
        "interpolated in log-log on the mean position error; `-`: not run at that budget.",
        "",
    ]
    header = ["perturbation", "learner", "movements to 0.1 mm", "to 0.01 mm", "16 movements", "400 movements"]
    note = (
        "cells: mean / 95% / max position error, mean orientation error, and the share of answers that succeed: "
        "within 1 mm and 0.01 rad of their query and inside the joint limits"
    )
    for noise in [n for n in NOISE if any(r["noise"] == n for r in rows)]:
        table = markdown_table(header, summary(rows, noise, TARGETS_MM))
        lines += [f"## {noise}", "", f"Summary ({note}):", "", table, ""]
    lines += ["## Mean errors at every budget", ""]
    budgets = sorted({r["movements"] for r in rows})
    for (kind, noise), cell in group(rows, "kind", "noise").items():
        table = []
        for (learner,), learner_rows in group(cell, "learner").items():
            by = {m: c for (m,), c in group(learner_rows, "movements").items()}
            table.append(
                [learner]
                + [
                    f"{mean(by[m], 'position_mean_mm'):.3g} mm / {mean(by[m], 'orientation_mean_rad'):.2g} rad"
                    + success_part(by[m])
                    if m in by
                    else "-"
                    for m in budgets
                ]
            )
        lines += [f"### {kind}, {noise}", "", markdown_table(["learner", *map(str, budgets)], table), ""]

    figure = error_figure(rows, LEARNERS, TARGETS_MM)
    lines += ["![errors against movements](calibration.png)", ""]
    return Report("\n".join(lines), {"calibration": figure})
