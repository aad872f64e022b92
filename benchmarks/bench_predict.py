"""Cost of ``predict``: decomposed 1-NN against direct 1-NN, 10,000 queries, same process.

Run: ``python benchmarks/bench_predict.py``. Target: the decomposed
``predict`` (three 3-input 1-NN lookups, an SVD projection and the compositions) takes no more
than 3x the direct 1-NN (one 8-input lookup). Both learn from the same number of movements.
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import best_seconds

from decomposition import DecomposedIK, DirectIK, train
from ik_env import PumaIKEnv


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    env = PumaIKEnv("paper-nn")
    queries = env.robot.true_pose(env.robot.workspace.sample(args.queries, np.random.default_rng(1))).to_array()
    print(f"{args.queries} queries, best of {args.repeats}")
    for movements in (400, 4000, 45000):
        env.reset(seed=0)
        decomposed = train(DecomposedIK(), env, strategy="partially-overlapped", movements=movements, random_state=0)
        env.reset(seed=0)
        direct = train(DirectIK(), env, strategy="standard", movements=movements, random_state=0)
        t_dec = best_seconds(lambda ik=decomposed: ik.predict(queries), args.repeats)
        t_dir = best_seconds(lambda ik=direct: ik.predict(queries), args.repeats)
        print(
            f"  {movements:>6} movements: decomposed {1e3 * t_dec:7.1f} ms, direct {1e3 * t_dir:7.1f} ms, "
            f"ratio {t_dec / t_dir:.2f} (target <= 3)"
        )
    env.close()


if __name__ == "__main__":
    main()
