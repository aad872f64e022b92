"""Every solution of a pose: ``predict_all`` of the structure-aware learners, timed against the closed form.

Run: ``python benchmarks/bench_predict_all.py [--queries N]``. The exact decomposition (64
movements, partially overlapped), ``CalibratedIK`` and ``AdaptiveIK`` (100 movements, standard)
are trained on the PUMA 560's ``paper-psom`` workspace in the simulated env, then asked for every
solution of poses of joints drawn uniformly in that workspace (``--full``: over the joint limits):
one pose at a time (``predict_all`` on a (1, 12) array: median, 95th and 99th percentiles and
maximum of the wall-clock time, after five warm-up queries, and the median of the process's CPU
time, which a loaded machine inflates less), then all at once (the time per pose of the batch,
best of three). In the same process, the baselines: ``predict`` of the same learner one pose at a
time (one solution), and the nominal arm's closed form (``ik_env.opw_structure(PUMA560).solve``:
eight solutions, numpy).

Each row also reports how the solution sets compare with the closed form's reachable set: the
number of poses whose sets have the same size, and the largest angle (rad, modulo 2 pi) between a
learned solution and the nearest closed-form one. The models learn from PyBullet's float32
observations, so their solutions carry that error (1e-7 rad class), not the 1e-9 of a noise-free
fit (``tests/test_solutions.py``).

Target (issue 23): all solutions of a pose in at most 100 us median. The machine is shared: the
figures move with its load.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition import train
from ik_env import PUMA560, PumaIKEnv, forward_kinematics, opw_structure
from learners import AdaptiveIK, CalibratedIK, exact_decomposition


def _learners(env: PumaIKEnv) -> dict[str, tuple[Any, str]]:
    plans = {
        "exact decomposition": (exact_decomposition(PUMA560.joint_limits), "partially-overlapped", 64),
        "CalibratedIK": (CalibratedIK(PUMA560), "standard", 100),
        "AdaptiveIK": (AdaptiveIK(PUMA560), "standard", 100),
    }
    trained = {}
    for name, (ik, strategy, movements) in plans.items():
        env.reset(seed=0)
        trained[name] = (train(ik, env, strategy=strategy, movements=movements, random_state=0), f"{movements}")
    return trained


def _single(answer: Callable[[int], object], n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Wall-clock and CPU seconds (n,) of ``answer(i)`` for each query, after five warm-up calls."""
    for i in range(min(5, n)):  # warm-up: kernels are built on the first query
        answer(i)
    wall, cpu = np.empty(n), np.empty(n)
    for i in range(n):
        start, start_cpu = time.perf_counter(), time.process_time()
        answer(i)
        wall[i], cpu[i] = time.perf_counter() - start, time.process_time() - start_cpu
    return wall, cpu


def _batched(function: Callable[[], object], n: int) -> float:
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best / n


def _agreement(solutions: Any, poses: NDArray[np.float64]) -> tuple[int, float]:
    """Poses whose solution count equals the closed form's reachable set's, and the largest angle apart."""
    closed, reachable = opw_structure(PUMA560).solve(poses[:, :3], poses[:, 3:].reshape(-1, 3, 3))
    same, worst = 0, 0.0
    for i, found in enumerate(solutions):
        expected = []
        for row in closed[i][reachable[i]]:  # the closed form repeats a solution where branches meet
            if all(np.abs(np.angle(np.exp(1j * (row - other)))).max() > 1e-6 for other in expected):
                expected.append(row)
        reference = np.array(expected).reshape(-1, 6)
        same += len(found) == len(reference)
        if len(found) and len(reference):
            apart = np.abs(np.angle(np.exp(1j * (found.joints[:, None] - reference[None])))).max(axis=2)
            worst = max(worst, float(apart.min(axis=1).max()), float(apart.min(axis=0).max()))
    return same, worst


def _us(times: tuple[NDArray[np.float64], NDArray[np.float64]]) -> str:
    wall, cpu = times
    p50, p95, p99 = (1e6 * np.percentile(wall, q) for q in (50, 95, 99))
    return f"{p50:.0f} | {p95:.0f} | {p99:.0f} | {1e6 * wall.max():.0f} | {1e6 * np.median(cpu):.0f}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=200)
    parser.add_argument("--full", action="store_true", help="poses of joints over the joint limits")
    args = parser.parse_args(argv)
    env = PumaIKEnv("paper-psom")
    learners = _learners(env)
    rng = np.random.default_rng(1)
    if args.full:
        limits = PUMA560.joint_limits
        joints = rng.uniform(limits[:, 0], limits[:, 1], size=(args.queries, 6))
    else:
        joints = env.robot.workspace.sample(args.queries, rng)
    poses = forward_kinematics(PUMA560, joints).to_array()
    structure = opw_structure(PUMA560)
    position, rotation = poses[:, :3], poses[:, 3:].reshape(-1, 3, 3)
    closed = _single(lambda i: structure.solve(position[i : i + 1], rotation[i : i + 1]), len(poses))
    env.close()
    where = "the PUMA 560's joint limits" if args.full else "paper-psom"
    print(f"{args.queries} poses of joints uniform over {where}; times in us, one process\n")
    print(
        "| learner | predict_all p50 | p95 | p99 | max | CPU p50 | batched (us/pose) | predict p50 (one solution) "
        "| p50 / closed form | solutions / pose | sets the closed form's size | max apart (rad) | movements |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # poses beyond the training data: answers, not their warnings, are timed
        for name, (ik, movements) in learners.items():
            every = _single(lambda i, ik=ik: ik.predict_all(poses[i : i + 1]), len(poses))
            batched = _batched(lambda ik=ik: ik.predict_all(poses), len(poses))
            one, _ = _single(lambda i, ik=ik: ik.predict(poses[i : i + 1]), len(poses))
            solutions = ik.predict_all(poses)
            same, worst = _agreement(solutions, poses)
            print(
                f"| {name} | {_us(every)} | {1e6 * batched:.0f} | {1e6 * np.median(one):.0f} | "
                f"{np.median(every[0]) / np.median(closed[0]):.2g}x | {solutions.count.mean():.2f} | "
                f"{same} of {len(poses)} | {worst:.1e} | {movements} |"
            )
    print(f"| closed form, nominal (numpy, 8 solutions) | {_us(closed)} | | | 1x | | | | |")
    print(f"\nload average at the end: {' '.join(f'{x:.1f}' for x in os.getloadavg())} ({os.cpu_count()} CPUs)")


if __name__ == "__main__":
    main()
