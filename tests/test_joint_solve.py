"""The exact fully overlapped joint solve (decomposition.joint_solve, decomposition.linear).

Guards: Omega_0 and phi_0^-1 recovered exactly from arbitrary movements of an exact basis, from
the fewest movements that determine them (53); the recursive updates equal the batch solve;
the joint solve applies only to components linear in their parameters.
"""

import numpy as np
import pytest
from oracles import NumpyPuma, OracleOmega0, OraclePhi0Inverse
from sklearn.base import clone
from sklearn.linear_model import LinearRegression, Ridge
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import PolynomialFeatures

from decomposition import DecomposedIK, train
from decomposition import linear as linear_module
from decomposition.joint_solve import JointSolve
from decomposition.linear import LeastSquares, is_linear
from ik_env import PUMA560, make_workspace, rotation_from_rotvec
from learners import KinematicBasis, exact_decomposition

WORKSPACE = make_workspace("paper-psom", PUMA560)


def _samples(n, seed, position_noise=0.0, orientation_noise=0.0):
    rng = np.random.default_rng(seed)
    q = WORKSPACE.sample(n, rng)
    pose = NumpyPuma(workspace="paper-psom").move(q)
    rotation = rotation_from_rotvec(rng.normal(0.0, orientation_noise, (n, 3))) @ pose.rotation
    position = pose.position + rng.normal(0.0, position_noise, (n, 3))
    return np.hstack([position, rotation.reshape(n, 9)]), q


def _component_errors(ik, n=200):
    q = WORKSPACE.sample(n, np.random.default_rng(99))
    omega0 = np.abs(ik.omega0_.predict(q[:, :3]) - OracleOmega0(PUMA560, ik.theta0_).predict(q[:, :3])).max()
    phi0_inverse = np.abs(ik.phi0_inverse_.predict(q[:, 3:]) - OraclePhi0Inverse(PUMA560, ik.theta0_).predict(q[:, 3:]))
    return omega0, phi0_inverse.max()


def test_the_joint_solve_recovers_omega0_and_phi0_inverse_exactly_from_arbitrary_movements():
    X, y = _samples(100, 0)
    ik = exact_decomposition(PUMA560.joint_limits).fit(X, y)
    assert ik.solve_ is not None and ik.memory_ is None and ik.consistency_ == [] and ik.changes_ == []
    assert max(_component_errors(ik)) < 1e-9
    np.testing.assert_allclose(ik.tool_offset_, [0.0, 0.0, 0.05625], atol=1e-12)  # t: d_6 along z_6
    queries, _ = _samples(20, 5)
    answered = NumpyPuma(workspace="paper-psom").move(ik.predict(queries))
    assert np.abs(answered.position - queries[:, :3]).max() < 1e-8  # m: tau and phi_0 invert exactly


def test_53_movements_are_the_fewest_that_determine_both():
    """162 unknowns per row problem, a 3-dimensional gauge, 3 equations per movement: (162 - 3) / 3."""
    errors = {}
    for n in (50, 53):
        X, y = _samples(n, 1)
        errors[n] = max(_component_errors(exact_decomposition().fit(X, y)))
    assert errors[53] < 1e-7 and errors[50] > 1e-4


def test_recursive_updates_equal_the_batch_solve_on_noisy_movements():
    X, y = _samples(300, 2, position_noise=1e-4, orientation_noise=1e-3)
    batch = exact_decomposition().fit(X, y)
    online = exact_decomposition().set_params(theta0=batch.theta0_).fit(X[:60], y[:60])
    for start in range(60, 300, 37):  # chunks that straddle the refactorisations
        online.partial_fit(X[start : start + 37], y[start : start + 37])
    assert online.changes_ == [] and online.movements_ == 300
    q = WORKSPACE.sample(50, np.random.default_rng(3))
    for name, inputs in (("omega0_", q[:, :3]), ("phi0_inverse_", q[:, 3:])):
        np.testing.assert_allclose(
            getattr(online, name).predict(inputs), getattr(batch, name).predict(inputs), atol=1e-9
        )
    forward = [ik.tau_.forward_.predict(q[:, :3]) for ik in (online, batch)]
    np.testing.assert_allclose(forward[0], forward[1], atol=1e-10)  # m
    np.testing.assert_allclose(online.tool_offset_, batch.tool_offset_, atol=1e-10)
    assert np.abs(batch.omega0_.predict(q[:, :3]) - OracleOmega0(PUMA560, batch.theta0_).predict(q[:, :3])).max() > 1e-5


def test_woodbury_updates_alone_keep_p_and_the_solution_of_the_normal_equations(monkeypatch):
    monkeypatch.setattr(linear_module, "REFRESH", 10**9)
    rng = np.random.default_rng(4)
    truth = rng.normal(size=(20, 2))
    system = LeastSquares(np.zeros((20, 2)))
    rows = rng.normal(size=(200, 3, 20))
    targets = rows @ truth + 1e-3 * rng.normal(size=(200, 3, 2))
    for D, Y in zip(rows, targets, strict=True):
        system.add(D, Y, system.gain(D))
        system.solve()
    D, Y = rows.reshape(-1, 20), targets.reshape(-1, 2)
    np.testing.assert_allclose(system.inverse, np.linalg.inv(D.T @ D + linear_module.RIDGE * np.eye(20)), atol=1e-12)
    np.testing.assert_allclose(system.solution, np.linalg.lstsq(D, Y, rcond=None)[0], atol=1e-10)


def test_suspended_omega0_stays_while_phi0_inverse_keeps_learning():
    X, y = _samples(120, 6)
    ik = exact_decomposition().fit(X[:80], y[:80])
    before = ik.omega0_.predict(X[:10, :3])
    ik.set_params(learn_omega0=False).partial_fit(X[80:], y[80:])
    np.testing.assert_array_equal(ik.omega0_.predict(X[:10, :3]), before)
    assert max(_component_errors(ik)) < 1e-9


def test_a_non_linear_regressor_keeps_the_label_solver():
    X, y = _samples(150, 7)
    for ik in (DecomposedIK(), exact_decomposition().set_params(normalize=True)):
        ik.fit(X, y)
        assert ik.solve_ is None and ik.changes_ == [] and len(ik.consistency_) >= 1 and ik.memory_ is not None
        ik.partial_fit(X[:20], y[:20])
        assert ik.solve_ is None and ik.changes_ == []


def test_off_line_strategies_keep_their_exact_labels():
    ik = train(exact_decomposition(), NumpyPuma(workspace="paper-psom"), strategy="partially-overlapped", movements=64)
    assert ik.solve_ is None and ik.changes_ == []  # not every record teaches every component


@pytest.mark.parametrize(
    ("estimator", "linear"),
    [
        (make_pipeline(KinematicBasis(), LinearRegression()), True),
        (make_pipeline(PolynomialFeatures(2), LinearRegression(fit_intercept=False)), True),
        (LinearRegression(), True),
        (LinearRegression(positive=True), False),
        (make_pipeline(KinematicBasis(), Ridge()), False),
        (exact_decomposition().tau, False),
    ],
)
def test_what_declares_itself_linear(estimator, linear):
    assert is_linear(estimator) is linear


def test_an_intercept_beside_a_constant_feature_and_other_linear_pipelines_solve_as_well():
    X, y = _samples(100, 9)
    basis = make_pipeline(KinematicBasis(), LinearRegression(fit_intercept=True))
    ik = exact_decomposition().set_params(omega0=basis, phi0_inverse=clone(basis)).fit(X, y)
    assert max(_component_errors(ik)) < 1e-9
    ik = exact_decomposition().set_params(omega0=LinearRegression(), phi0_inverse=LinearRegression()).fit(X, y)
    assert isinstance(ik.solve_, JointSolve)  # linear in theta: solved jointly, though not exact
    assert np.isfinite(ik.omega0_.predict(X[:5, 6:9] * 0 + y[:5, :3])).all()
