"""Plug your own regressor into the decomposition and compare it with the standard procedure.

Run: ``python examples/plug_in_regressor.py [--movements N]``. Any object with ``fit(X, y)`` and
``predict(X)`` works; here a small hand-written k-nearest-neighbour average, next to scikit-learn's
``ExtraTreesRegressor``.
"""

from __future__ import annotations

import argparse

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor

from decomposition import DecomposedIK, DirectIK, evaluate, train
from ik_env import PumaIKEnv


class MeanOfNeighbours:
    """Not a scikit-learn estimator: the mean output of the k nearest training inputs."""

    def __init__(self, k: int = 2) -> None:
        self.k = k

    def fit(self, X, y):
        self.X_, self.y_ = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
        return self

    def predict(self, X):
        distances = ((np.asarray(X, dtype=float)[:, None, :] - self.X_[None]) ** 2).sum(axis=2)
        nearest = np.argsort(distances, axis=1)[:, : self.k]
        return self.y_[nearest].mean(axis=1)


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=1000)
    args = parser.parse_args(argv)
    results = {}
    for label, regressor in (
        ("mean of 2 neighbours", MeanOfNeighbours(k=2)),
        ("extra trees", ExtraTreesRegressor(n_estimators=20, random_state=0)),
    ):
        for procedure, ik in (("decomposed", DecomposedIK(regressor)), ("standard", DirectIK(regressor))):
            env = PumaIKEnv("paper-nn")
            env.reset(seed=0)
            strategy = "partially-overlapped" if procedure == "decomposed" else "standard"
            train(ik, env, strategy=strategy, movements=args.movements, random_state=0)
            result = evaluate(ik, env, n_queries=100, random_state=1)
            print(f"{label:>22}, {procedure:>10}: {result}")
            results[f"{label}, {procedure}"] = result.position_mean
            env.close()
    return results


if __name__ == "__main__":
    main()
