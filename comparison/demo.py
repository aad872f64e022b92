"""A short demo: learn the PUMA 560's inverse kinematics from the robot's own movements.

Run with ``python -m comparison.demo``. The robot makes random movements in the ``paper-nn``
workspace; a 1-nearest-neighbour regressor learns pose -> joints from them (the paper's
"standard" procedure), and 200 random queries measure the precision on the true robot.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

import ik_env
from ik_env import geodesic_angle


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=2000, help="robot movements to learn from")
    parser.add_argument("--queries", type=int, default=200, help="random target poses to evaluate on")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    env = gym.make("PumaIK-v0", workspace="paper-nn")
    env.reset(seed=args.seed)
    robot = env.unwrapped
    rng = np.random.default_rng(args.seed)
    q_train = robot.workspace.sample(args.movements, rng)
    observed = robot.move(q_train)
    learner = make_pipeline(StandardScaler(), KNeighborsRegressor(n_neighbors=1))
    learner.fit(observed.to_array(), q_train)

    queries = robot.true_pose(robot.workspace.sample(args.queries, rng))
    reached = robot.true_pose(learner.predict(queries.to_array()))
    position_mm = 1000.0 * np.linalg.norm(reached.position - queries.position, axis=1)
    orientation = geodesic_angle(reached.rotation, queries.rotation)
    print(f"PUMA 560, workspace {robot.workspace.name}, {robot.movements} movements, 1-NN standard procedure")
    print(f"position error    {position_mm.mean():8.2f} mm  (sd {position_mm.std():.2f})")
    print(f"orientation error {orientation.mean():8.4f} rad (sd {orientation.std():.4f})")
    env.close()


if __name__ == "__main__":
    gym.register_envs(ik_env)
    main()
