"""Soak: a long life of movements, scheduled rebuilds and seeded resets; memory and counts at the end.

Run: ``python benchmarks/bench_soak.py [--lives N] [--movements N]``.

Defaults: 1,000 seeded resets (robot lives) of 200 movements each, 200,000 movements in all.
A fifth of the lives run on an env whose schedule changes the links twice a life (at movements
50 and 150: 400 scheduled rebuilds of the PyBullet body), the others on an env without a
schedule. Reports the resident memory before and after (flat is the target) and checks that
every life's movement counter is exact.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from ik_env import Perturbation, PumaIKEnv


def _rss_mb() -> float:
    with open("/proc/self/statm") as file:
        return int(file.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lives", type=int, default=1000, help="seeded resets (default: %(default)s)")
    parser.add_argument("--movements", type=int, default=200, help="movements per life (default: %(default)s)")
    args = parser.parse_args(argv)
    longer = Perturbation(a=[0.0, 0.02, 0.0, 0.0, 0.0, 0.0])
    schedule = [(args.movements // 4, longer), (3 * args.movements // 4, Perturbation(a=[0.0, -0.02, 0, 0, 0, 0]))]
    scheduled, plain = PumaIKEnv("paper-nn", perturbations=schedule), PumaIKEnv("paper-nn")
    rng = np.random.default_rng(0)
    joints = scheduled.robot.workspace.sample(args.movements, rng)
    start_memory, start = _rss_mb(), time.perf_counter()
    quarters = []
    total, rebuilds, wrong = 0, 0, 0
    for life in range(args.lives):
        env = scheduled if life % 5 == 0 else plain
        env.reset(seed=life)
        for chunk in np.array_split(joints, 4):
            env.robot.move(chunk)
        wrong += env.robot.movements != args.movements
        total += env.robot.movements
        rebuilds += len(schedule) if env is scheduled else 0
        if (life + 1) % max(args.lives // 4, 1) == 0:
            quarters.append(_rss_mb() - start_memory)
    seconds = time.perf_counter() - start
    print(f"{args.lives} seeded resets, {total} movements, {rebuilds} scheduled rebuilds in {seconds:.1f} s")
    print(f"resident memory: {start_memory:.1f} MB before, {_rss_mb():.1f} MB after")
    print("growth at each quarter: " + ", ".join(f"{q:+.1f}" for q in quarters) + " MB")
    expected = args.lives * args.movements
    print(f"movement counters: {total} counted of {expected} commanded; lives with a wrong count: {wrong}")
    scheduled.close()
    plain.close()


if __name__ == "__main__":
    main()
