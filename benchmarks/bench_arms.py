"""Cost of a movement on every catalogue arm (and a URDF one) against the PUMA 560's.

Run: ``python benchmarks/bench_arms.py [--movements N] [--repeats N]``.

The same loop as ``bench_env.py``'s: ``move(q)`` one row at a time and batched, on the env's
robot in its ``full`` workspace, best of several repeats. Target: every arm within 1.2x of the
PUMA (all bodies are generated from the same kind of chain, so they should cost alike).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from _timing import best_seconds

from ik_env import ROBOTS, ArmIKEnv, load_urdf

_URDF = Path(__file__).parent.parent / "tests" / "data" / "kuka_kr6r700sixx_ros_industrial.urdf"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    arms = {**ROBOTS, "urdf:kr6r700sixx": load_urdf(_URDF)}
    n = args.movements
    print(f"movements per run: {n}, best of {args.repeats}")
    baseline = None
    for name, arm in arms.items():
        env = ArmIKEnv("full", robot=arm)
        env.reset(seed=0)
        q = env.robot.workspace.sample(n, np.random.default_rng(0))
        single = best_seconds(lambda env=env, q=q: [env.robot.move(row) for row in q], args.repeats)
        batched = best_seconds(lambda env=env, q=q: env.robot.move(q), args.repeats)
        env.close()
        if baseline is None:
            baseline = (single, batched)
        print(
            f"{name:20s} one at a time {1e6 * single / n:6.2f} us ({single / baseline[0]:.2f}x PUMA)   "
            f"batched {1e6 * batched / n:6.2f} us ({batched / baseline[1]:.2f}x PUMA)"
        )


if __name__ == "__main__":
    main()
