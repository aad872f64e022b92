"""Fitted learners persist: pickle and joblib round trips answer identically in a fresh process."""

import pathlib
import pickle
import subprocess
import sys

import gymnasium as gym
import joblib
import numpy as np
import pytest
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import make_pipeline

from decomposition import STRATEGIES, DecomposedIK, DirectIK, train
from ik_env import PUMA560, PumaIKEnv, cross_point, make_workspace
from learners import (
    PSOM,
    CalibratedIK,
    InverseByForward,
    KinematicBasis,
    LocalPSOM,
    PolicyIK,
    exact_decomposition,
    exact_direct,
    residual_decomposition,
)

WORKSPACE = make_workspace("paper-nn", PUMA560)
TESTS = pathlib.Path(__file__).resolve().parent


class StandInPolicy:
    """A policy without torch: the action depends on the robot's state and the desired goal."""

    num_timesteps = 64

    def __init__(self, seed: int) -> None:
        self.weights = np.random.default_rng(seed).normal(size=(12, 6))

    def predict(self, observation, deterministic=True):
        state = observation["observation"][:, :6].astype(np.float64)
        return np.tanh(observation["desired_goal"].astype(np.float64) @ self.weights + state), None


def _basis():
    return make_pipeline(KinematicBasis(), LinearRegression())


def _arm(theta):
    return np.hstack([theta, np.broadcast_to(WORKSPACE.center[3:], (len(theta), 3))])


def _components():
    """Each learner on its own, fitted on a component's data, with queries in and far out of its range."""
    axes = [np.linspace(lo, hi, 4) for lo, hi in zip(WORKSPACE.low[:3], WORKSPACE.high[:3], strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    points = cross_point(PUMA560, _arm(grid))
    rng = np.random.default_rng(3)
    theta = rng.uniform(WORKSPACE.low[:3], WORKSPACE.high[:3], size=(30, 3))
    queries = cross_point(PUMA560, _arm(theta))
    angles = np.vstack([theta, 3.0 * theta])  # some beyond the grid
    places = np.vstack([queries, 3.0 * queries])
    return {
        "psom-forward": (PSOM().fit(grid, points), angles),
        "psom-inverse": (PSOM().fit(points, grid), places),
        "local-psom-inverse": (LocalPSOM().fit(points, grid), places),
        "local-psom-forward": (LocalPSOM().fit(grid, points), angles),
        "kinematic-basis": (_basis().fit(grid, points), angles),
        "inverse-by-forward": (InverseByForward(_basis()).fit(points, grid), places),
        "inverse-by-forward-psom": (InverseByForward(PSOM()).fit(points, grid), places),
    }


@pytest.fixture(scope="module")
def learners():
    env = PumaIKEnv("paper-nn")
    env.reset(seed=0)
    poses = env.robot.true_pose(WORKSPACE.sample(40, np.random.default_rng(5))).to_array()
    far = poses.copy()
    far[:, :3] += 2.0 * far[:, :3] / np.linalg.norm(far[:, :3], axis=1, keepdims=True)
    queries = np.vstack([poses, far])
    # Fewer for the searches that take a second on a query out of reach (every start fails there).
    few = np.vstack([poses[:8], far[:8]])
    fitted = _components()
    for strategy in STRATEGIES:  # each strategy's result, the default 1-NN learner
        ik = DirectIK() if strategy == "standard" else DecomposedIK()
        fitted[strategy] = (train(ik, env, strategy=strategy, movements=200, random_state=0), queries)
    for name, ik, strategy, sampling, movements in (
        ("decomposed-local-psom", DecomposedIK(LocalPSOM()), "partially-overlapped", "grid", 128),
        ("decomposed-exact", exact_decomposition(), "partially-overlapped", "random", 200),
        ("decomposed-residual", DecomposedIK(residual=True), "partially-overlapped", "random", 200),
        ("residual-decomposition", residual_decomposition(), "partially-overlapped", "random", 200),
        ("direct-local-psom", DirectIK(LocalPSOM()), "standard", "grid", 64),
        ("exact-direct", exact_direct(), "standard", "random", 800),
        ("calibrated", CalibratedIK(PUMA560), "standard", "random", 60),
    ):
        trained = train(ik, env, strategy=strategy, movements=movements, sampling=sampling, random_state=0)
        fitted[name] = (trained, few if name in ("exact-direct", "calibrated") else queries)
    env.close()
    probe = gym.make("PumaIK-v0", workspace="paper-nn")
    probe.reset(seed=0)
    probe.unwrapped.robot.move(WORKSPACE.sample(1, np.random.default_rng(9)))  # a state of its own to observe
    fitted["policy"] = (PolicyIK(StandInPolicy(0), probe), queries)
    yield fitted
    probe.close()


# Loads each learner both ways and saves what it answers; run in a fresh interpreter.
_LOAD = """
import pickle, sys
from pathlib import Path
import joblib
import numpy as np
directory = Path(sys.argv[1])
sys.path.insert(0, sys.argv[2])  # the stand-in policy's module
for path in sorted(directory.glob("*.queries.npy")):
    name = path.name.removesuffix(".queries.npy")
    queries = np.load(path)
    with open(directory / f"{name}.pkl", "rb") as file:
        loaded = {"pickle": pickle.load(file), "joblib": joblib.load(directory / f"{name}.joblib")}
    for how, learner in loaded.items():
        np.save(directory / f"{name}.{how}.predict.npy", learner.predict(queries))
        if hasattr(learner, "outside"):
            np.save(directory / f"{name}.{how}.outside.npy", learner.outside(queries))
"""


def test_every_fitted_learner_answers_alike_after_loading_in_a_fresh_process(learners, tmp_path):
    for name, (learner, queries) in learners.items():
        np.save(tmp_path / f"{name}.queries.npy", queries)
        with open(tmp_path / f"{name}.pkl", "wb") as file:
            pickle.dump(learner, file)
        joblib.dump(learner, tmp_path / f"{name}.joblib")
    done = subprocess.run([sys.executable, "-c", _LOAD, str(tmp_path), str(TESTS)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    for name, (learner, queries) in learners.items():
        expected = {"predict": learner.predict(queries)}
        if isinstance(learner, DecomposedIK | DirectIK | CalibratedIK):  # what they say is outside persists too
            expected["outside"] = learner.outside(queries)
        for how in ("pickle", "joblib"):
            for method, answer in expected.items():
                loaded = np.load(tmp_path / f"{name}.{how}.{method}.npy")
                np.testing.assert_array_equal(loaded, answer, err_msg=f"{name}, {how}, {method}")


def test_the_queries_cover_the_workspace_and_beyond(learners):
    """The round trip is checked where the learners clip and flag, not only where they interpolate."""
    ik, queries = learners["partially-overlapped"]
    assert ik.outside(queries).sum() == len(queries) // 2
    psom, angles = learners["psom-forward"]
    low, high = (np.array([axis[end] for axis in psom.axes_]) for end in (0, -1))
    assert np.any((angles < low) | (angles > high), axis=1).sum() == len(angles) // 2
