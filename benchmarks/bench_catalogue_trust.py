"""The catalogue's spherical-wrist arms: success rate, worst error and the self-check's honesty.

Run (from the repository root, the project installed with ``pip install -e .`` or ``PYTHONPATH=.``)::

    nice -n 10 python benchmarks/bench_catalogue_trust.py --out docs/results/catalogue-trust

The learning part of ``bench_ros_arms.py`` (its ``learn_runs``), on every arm of
``ik_env.ROBOTS`` with a spherical wrist (``has_cross_point``), through
``gym.make("ArmIK-v0", robot=name, workspace=...)``: on ``"reference"`` (the arm's own box) and on
``"full"`` (its joint limits), ``learners.exact_decomposition`` trained by the partially
overlapped strategy at 100 and 400 movements and by the fully overlapped one at 400, and
``learners.CalibratedIK`` by the standard strategy at 100 and 400; each evaluated on 200 queries,
its ``predict(X, return_residual=True)`` held against the robot (silent wrong answers: more than
1 mm or 0.01 rad off while the residual claims at most 1e-3 m). Arms with an offset wrist are
listed, not learned (the exact decomposition needs the cross-point).

Writes ``results.json`` and ``table.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np
from bench_ros_arms import CELL_LEGEND, QUERIES, QUERY_SEED, RUNS, TRAIN_SEED, WORKSPACES, _cell, learn_runs, totals
from bench_ros_arms import totals_table as _totals_table

import ik_env


def _box_deg(box: Any) -> list[list[float]]:
    """A workspace's (low, high) per joint, deg."""
    return np.round(np.degrees(np.stack([box.low, box.high], axis=1)), 2).tolist()


def table(results: dict[str, Any]) -> str:
    """The Markdown report: totals per set-up, then one row per arm and workspace."""
    arms = results["arms"]
    learned = [(name, entry["learning"]) for name, entry in arms.items() if "learning" in entry]
    lines = [
        "# The catalogue's arms: success rate, worst error, self-check",
        "",
        f"`ik_env.ROBOTS` ({len(arms)} arms; {len(learned)} with a spherical wrist learned), "
        f'`gym.make("ArmIK-v0", robot=name, workspace=...)`. {QUERIES} queries (seed {QUERY_SEED}), training '
        f"seed {TRAIN_SEED}. Runs: "
        + "; ".join(f"`{name}` {kind} {strategy} {n}" for name, (kind, strategy, n) in RUNS.items())
        + f". Packages: {', '.join(f'{k} {v}' for k, v in results['versions'].items())}.",
        "",
        "Totals (success is the mean over the arms; silent wrong answers are off on the robot while the "
        "self-check passes, flagged ones are off and flagged, false alarms are right and flagged):",
        "",
        *_totals_table(totals(learned)),
        "",
        f"Per arm: {CELL_LEGEND}.",
        "",
    ]
    header = ["arm", "wrist offset (mm)", "workspace", "box (deg)", *RUNS]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, entry in arms.items():
        if "learning" not in entry:
            row = [f"`{name}`", f"{entry['wrist_offset_mm']:.3g}", entry["skipped"], "", *[""] * len(RUNS)]
            lines.append("| " + " | ".join(row) + " |")
            continue
        first = [f"`{name}`", f"{entry['wrist_offset_mm']:.3g}"]
        for workspace in WORKSPACES:
            box = " ".join(f"{low:g}..{high:g}" for low, high in entry["boxes_deg"][workspace])
            cells = [_cell(entry["learning"].get(f"{workspace}/{run}")) for run in RUNS]
            lines.append("| " + " | ".join([*first, workspace, box, *cells]) + " |")
            first = ["", ""]
    silent = [
        (name, key, detail)
        for name, learning in learned
        for key, run in learning.items()
        for detail in run.get("silent_details", [])
    ]
    if silent:
        lines += [
            "",
            "Silent wrong answers:",
            "",
            "| arm | set-up | query | position (mm) | orientation (rad) | residual (m) |",
            "|---|---|---|---|---|---|",
        ]
        for name, key, d in silent:
            lines.append(
                f"| `{name}` | {key} | {d['query']} | {d['position_mm']:.3g} | {d['orientation_rad']:.3g} | "
                f"{d['residual_m']:.3g} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/results/catalogue-trust"))
    parser.add_argument("--robots", nargs="*", default=None, help="catalogue names (default: all)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Any] = {
        "versions": {name: version(name) for name in ("numpy", "scikit-learn", "gymnasium", "pybullet")},
        "runs": {name: list(spec) for name, spec in RUNS.items()},
        "queries": QUERIES,
        "arms": {},
    }
    for name in args.robots or list(ik_env.ROBOTS):
        arm = ik_env.ROBOTS[name]
        entry: dict[str, Any] = {"wrist_offset_mm": 1e3 * arm.wrist_offset}
        start = time.perf_counter()
        if not arm.has_cross_point:
            entry["skipped"] = "offset wrist: not learned"
        else:
            entry["boxes_deg"] = {
                workspace: _box_deg(ik_env.make_workspace(workspace, arm)) for workspace in WORKSPACES
            }
            entry["learning"] = learn_runs(name)
        entry["seconds"] = time.perf_counter() - start
        results["arms"][name] = entry
        print(f"{name}: {entry.get('skipped', 'learned')} ({entry['seconds']:.1f} s)", flush=True)
        (args.out / "results.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
        (args.out / "table.md").write_text(table(results))


if __name__ == "__main__":
    main()
