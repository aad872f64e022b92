"""A short demo: learn the PUMA 560's inverse kinematics from the robot's own movements.

Run with ``python -m comparison.demo``. On the ``paper-nn`` workspace, 1-nearest-neighbour
learners spend the same movement budget two ways: the paper's decomposition (partially
overlapped strategy) and the standard direct procedure. 200 random queries, executed on the
true robot, measure their precision.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from sklearn.neighbors import KNeighborsRegressor

import ik_env
from decomposition import DecomposedIK, DirectIK, evaluate, train


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=400, help="robot movements each learner may spend")
    parser.add_argument("--queries", type=int, default=200, help="random target poses to evaluate on")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    gym.register_envs(ik_env)
    env = gym.make("PumaIK-v0", workspace="paper-nn")
    print(f"PUMA 560, workspace paper-nn, 1-NN learners, {args.movements} movements each, {args.queries} queries")
    for name, ik, strategy in (
        ("decomposed (partially overlapped)", DecomposedIK(KNeighborsRegressor(n_neighbors=1)), "partially-overlapped"),
        ("standard (direct)", DirectIK(KNeighborsRegressor(n_neighbors=1)), "standard"),
    ):
        env.reset(seed=args.seed)
        train(ik, env, strategy=strategy, movements=args.movements, random_state=args.seed)
        result = evaluate(ik, env, n_queries=args.queries, random_state=args.seed + 1)
        print(f"  {name:<34} {result}")
    env.close()


if __name__ == "__main__":
    main()
