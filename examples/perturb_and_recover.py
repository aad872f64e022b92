"""Perturb the robot in the middle of its life and watch an on-line learner recover.

Run: ``python examples/perturb_and_recover.py [--before N] [--after N]``. The robot's encoders
shift at movement ``before`` (a scheduled perturbation the learner is not told about); the
decomposed learner keeps learning on-line (fully overlapped) from the movements that follow.
"""

from __future__ import annotations

import argparse

import numpy as np

from decomposition import DecomposedIK, evaluate, train
from ik_env import Perturbation, PumaIKEnv


def main(argv: list[str] | None = None) -> list[tuple[int, float, float]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=int, default=1500)
    parser.add_argument("--after", type=int, default=3000)
    parser.add_argument("--every", type=int, default=500)
    args = parser.parse_args(argv)
    shift = Perturbation(joint_offset=[0.04, 0.05, -0.04, 0.03, 0.0, 0.0])
    env = PumaIKEnv("paper-nn", perturbations=[(args.before, shift)])
    env.reset(seed=0)
    ik, rng = DecomposedIK(), np.random.default_rng(0)
    curve = []
    while env.robot.movements < args.before + args.after:
        train(ik, env, strategy="fully-overlapped", movements=args.every, random_state=rng)
        result = evaluate(ik, env, n_queries=100, random_state=1)
        changed = "  (robot changed)" if env.robot.movements >= args.before else ""
        print(f"{env.robot.movements:>6} movements: {result}{changed}")
        curve.append((env.robot.movements, result.position_mean, result.orientation_mean))
    env.close()
    return curve


if __name__ == "__main__":
    main()
