"""Tune the component learners with scikit-learn's GridSearchCV, every component at once.

Run: ``python examples/tune_with_gridsearch.py [--movements N]``. Nested parameters reach the
shared prototype (``estimator__...``) and each component's override (``tau__...``). The search
ranks by pose error (``decomposition.pose_error_scorer``), not by the default R^2 of the joints,
which calls an answer on the other wrist configuration wrong although it reaches the pose.
"""

from __future__ import annotations

import argparse

from sklearn.model_selection import GridSearchCV
from sklearn.neighbors import KNeighborsRegressor

from decomposition import DecomposedIK, evaluate, pose_error_scorer
from ik_env import PumaIKEnv


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=1500)
    args = parser.parse_args(argv)
    env = PumaIKEnv("paper-nn")
    env.reset(seed=0)
    robot = env.unwrapped.robot
    joints = robot.workspace.sample(args.movements, robot.np_random)
    poses = robot.move(joints).to_array()  # arbitrary movements: fit runs the fully overlapped scheme
    search = GridSearchCV(
        DecomposedIK(KNeighborsRegressor(), tau=KNeighborsRegressor()),
        {"estimator__n_neighbors": [1, 3], "tau__n_neighbors": [1, 2, 4], "tau__weights": ["uniform", "distance"]},
        scoring=pose_error_scorer(robot.geometry),  # simulation: the robot's own geometry judges the answers
        cv=3,
    ).fit(poses, joints)
    print(f"best parameters: {search.best_params_} (mean pose misfit {-1000 * search.best_score_:.2f} mm)")
    print(f"on the robot: {evaluate(search.best_estimator_, env, n_queries=100, random_state=1)}")
    env.close()
    return search.best_params_


if __name__ == "__main__":
    main()
