"""Query speed of the local PSOM: decomposed (two 3-D grids) and standard (one 6-D grid).

Run: ``python benchmarks/bench_psom_speed.py``. In one process, best of ``--repeats``: the time to
answer 400 queries in one batch. Target: decomposed LPSOM under 1 ms a query; the standard 6-D LPSOM
at 4096 nodes in a bounded time, which the docs report.
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import best_seconds

from decomposition import DecomposedIK, DirectIK, train
from ik_env import PumaIKEnv
from learners import LocalPSOM


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    env = PumaIKEnv("paper-psom")
    queries = env.robot.true_pose(env.robot.workspace.sample(args.queries, np.random.default_rng(1))).to_array()
    print(f"{args.queries} queries in one batch, best of {args.repeats}")
    for orientation in ("five", "matrix"):
        for movements in (128, 432, 1024):
            env.reset(seed=0)
            ik = train(
                DecomposedIK(LocalPSOM(4), orientation=orientation),
                env,
                strategy="partially-overlapped",
                movements=movements,
                sampling="grid",
            )
            seconds = best_seconds(lambda ik=ik: ik.predict(queries), args.repeats)
            print(
                f"  decomposed, {orientation:>6} inputs, {movements:>5} movements: "
                f"{1e3 * seconds / args.queries:.3f} ms a query (target < 1)"
            )
    for movements in (729, 4096):
        env.reset(seed=0)
        ik = train(DirectIK(LocalPSOM(4)), env, strategy="standard", movements=movements, sampling="grid")
        seconds = best_seconds(lambda ik=ik: ik.predict(queries), 1)
        print(
            f"  standard, 6-D grid, {movements:>5} movements: {seconds:.1f} s for the batch, "
            f"{1e3 * seconds / args.queries:.1f} ms a query"
        )
    env.close()


if __name__ == "__main__":
    main()
