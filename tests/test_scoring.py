"""Model selection by pose error: ``decomposition.pose_error_scorer``."""

import warnings

import numpy as np
import pytest
from oracles import NumpyPuma
from sklearn.linear_model import LinearRegression
from sklearn.model_selection import GridSearchCV
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline

from decomposition import DecomposedIK, SelfCheckWarning, pose_error_scorer, pose_misfit, train
from ik_env import PUMA560, forward_kinematics, geodesic_angle, make_workspace
from learners import InverseByForward, KinematicBasis, exact_decomposition

WORKSPACE = make_workspace("paper-psom", PUMA560)


@pytest.fixture(scope="module")
def exact():
    ik = exact_decomposition(PUMA560.joint_limits)
    return train(ik, NumpyPuma(workspace="paper-psom"), strategy="partially-overlapped", movements=100, random_state=0)


def _flipped(q):
    """The other wrist configuration: the same pose by other joints (theta4 + pi, -theta5, theta6 + pi)."""
    other = q.copy()
    other[:, 3] += np.pi
    other[:, 4] *= -1
    other[:, 5] += np.pi
    return other


def test_an_exact_learner_scores_exact_where_r2_calls_it_bad(exact):
    q = WORKSPACE.sample(200, np.random.default_rng(3))
    X = forward_kinematics(PUMA560, q).to_array()
    assert np.abs(forward_kinematics(PUMA560, _flipped(q)).to_array() - X).max() < 1e-12
    # Against the other wrist configuration's joints R^2 is far from 1, every pose reached all the same.
    assert exact.score(X, _flipped(q)) < 0.5
    assert pose_error_scorer(PUMA560)(exact, X, _flipped(q)) > -1e-7
    assert pose_error_scorer()(exact, X, _flipped(q)) > -1e-7  # the learner's own forward models agree


def test_the_score_is_minus_the_mean_pose_misfit_in_metres():
    rng = np.random.default_rng(0)
    q = WORKSPACE.sample(300, rng)
    X = forward_kinematics(PUMA560, q).to_array()
    ik = DecomposedIK().fit(X, q)  # 1-NN components: a few mm off between the samples
    queries = forward_kinematics(PUMA560, WORKSPACE.sample(50, rng)).to_array()
    reached = forward_kinematics(PUMA560, ik.predict(queries))
    misfit = pose_misfit(
        np.linalg.norm(reached.position - queries[:, :3], axis=1),
        geodesic_angle(reached.rotation, queries[:, 3:].reshape(-1, 3, 3)),
    )
    score = pose_error_scorer(PUMA560)(ik, queries, None)
    assert score == pytest.approx(-misfit.mean(), rel=1e-12)
    assert score < -1e-4  # not a score that cannot fail: 1-NN is tenths of mm off or worse


def test_a_grid_search_by_pose_error_picks_the_exact_tau():
    rng = np.random.default_rng(1)
    q = WORKSPACE.sample(300, rng)
    X = forward_kinematics(PUMA560, q).to_array()
    exact_tau = InverseByForward(make_pipeline(KinematicBasis(), LinearRegression()), limits=PUMA560.joint_limits[:3])
    search = GridSearchCV(
        DecomposedIK(normalize=False),
        {"tau": [KNeighborsRegressor(n_neighbors=1), exact_tau]},
        scoring=pose_error_scorer(PUMA560),
        cv=3,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SelfCheckWarning)
        search.fit(X, q)
    assert isinstance(search.best_params_["tau"], InverseByForward)
    knn, exact = search.cv_results_["mean_test_score"]
    assert exact > knn


def test_bad_arguments_are_named(exact):
    with pytest.raises(TypeError, match=r"arm must be an ik_env\.ArmGeometry"):
        pose_error_scorer("puma560")
    q = WORKSPACE.sample(50, np.random.default_rng(0))
    X = forward_kinematics(PUMA560, q).to_array()
    with pytest.raises(ValueError, match=r"X must be poses of shape \(n, 12\)"):
        pose_error_scorer(PUMA560)(exact, X[:, :9], None)
    knn = DecomposedIK().fit(X, q)
    with pytest.raises(ValueError, match="no forward model"):
        pose_error_scorer()(knn, X, None)
