"""Which configuration branch ``CalibratedIK`` answers on: the training data's, over four OPW arms.

Run: ``python benchmarks/bench_branch_choice.py [--seeds N] [--workspace reference|full]
[--save FILE] [--compare FILE]``. For each of the four OPW arms of ``tests/test_calibration.py``'s
exactness test (the PUMA 560 with its DH change, the others with a change of every joint frame and
a bent gripper), ``CalibratedIK`` is fitted on 12 noise-free movements of the perturbed arm in the
workspace and asked 300 poses of it, for each seed: how many answers are not exact (1e-9 m and
rad), the worst position error, and the fraction inside the workspace box (the training data's
branch: the closed-form starts are ordered to find it first). ``--save`` keeps the answers (and
whether each is in the box) as ``.npy``; ``--compare`` reads such a file of another code version,
run with the same arguments, and counts the answers that differ (more than 1e-9 rad, angles mod
2 pi) and how many of those each version has inside the box.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ik_env import ROBOTS, forward_kinematics, geodesic_angle, make_workspace
from learners import CalibratedIK

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_calibration import ANY_CHANGE, PUMA_CHANGE  # the test's changes, not copies

ARMS = (
    ("puma560", PUMA_CHANGE),
    ("abb-irb2400", ANY_CHANGE),
    ("kuka-kr6-r700", ANY_CHANGE),
    ("fanuc-r2000ib-210f", ANY_CHANGE),
)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=40)
    parser.add_argument("--workspace", default="reference")
    parser.add_argument("--save", type=Path)
    parser.add_argument("--compare", type=Path)
    args = parser.parse_args(argv)
    start, rows = time.perf_counter(), []
    print(f"CalibratedIK from 12 noise-free movements, {args.seeds} seeds x 300 queries, workspace {args.workspace!r}")
    for name, change in ARMS:
        arm = ROBOTS[name]
        true, box = arm.perturbed(change), make_workspace(args.workspace, arm)
        wrong, worst, inside, n = 0, 0.0, 0, 0
        for seed in range(args.seeds):
            rng = np.random.default_rng(seed)
            q = box.sample(12, rng)
            ik = CalibratedIK(arm).fit(forward_kinematics(true, q).to_array(), q)
            queries = forward_kinematics(true, box.sample(300, rng))
            answers = ik.predict(queries.to_array())
            reached = forward_kinematics(true, answers)
            position = np.linalg.norm(reached.position - queries.position, axis=1)
            exact = (position < 1e-9) & (geodesic_angle(reached.rotation, queries.rotation) < 1e-9)
            in_box = box.contains(answers)
            wrong, worst, inside, n = (
                wrong + int((~exact).sum()),
                max(worst, position.max()),
                inside + in_box.sum(),
                n + 300,
            )
            rows.append(np.hstack([answers, in_box[:, None]]))
        print(f"- {name}: {wrong} of {n} not exact (worst {1e3 * worst:.3g} mm), {inside / n:.4f} inside the box")
    found = np.concatenate(rows)
    print(f"all: {found[:, 6].mean():.4f} inside the box; {time.perf_counter() - start:.0f} s")
    if args.save is not None:
        np.save(args.save, found)
    if args.compare is not None:
        other = np.load(args.compare)
        differ = np.abs(np.angle(np.exp(1j * (found[:, :6] - other[:, :6])))).max(axis=1) > 1e-9
        print(
            f"against {args.compare.name}: {int(differ.sum())} of {len(found)} answers differ; of those, "
            f"{int(found[differ, 6].sum())} inside the box here, {int(other[differ, 6].sum())} there"
        )


if __name__ == "__main__":
    main()
