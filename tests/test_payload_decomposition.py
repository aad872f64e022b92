"""The payload-aware decomposition: tau and Omega_0 take the payload a movement carried (the paper's future work)."""

import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from decomposition import DecomposedIK, Records, check_omega0, evaluate, train
from ik_env import PUMA560, Perturbation, SimulatedRobot
from learners import ConditionedBasis, InverseByForward, exact_decomposition

COMPLIANCE = np.array([1e-5, 1e-5, 1e-5, 5e-5, 5e-5, 5e-5])  # the calibration experiment's
MOVEMENTS = 400


def _robot(seed=0):
    return SimulatedRobot(
        PUMA560,
        workspace="paper-psom",
        perturbations=[(0, Perturbation(joint_compliance=COMPLIANCE))],
        payload_range=(0.0, 5.0),
        rng=seed,
    )


def _trained(payload, seed=0):
    robot = _robot(seed)
    ik = train(
        exact_decomposition(PUMA560.joint_limits, payload=payload),
        robot,
        strategy="partially-overlapped",
        movements=MOVEMENTS,
        random_state=seed,
    )
    return ik, robot


@pytest.fixture(scope="module")
def aware():
    ik, robot = _trained(True)
    yield ik, robot
    robot.close()


@pytest.fixture(scope="module")
def blind():
    ik, robot = _trained(False)
    yield ik, robot
    robot.close()


def test_told_the_payload_the_decomposition_beats_its_blind_twin(aware, blind):
    """On payload-varying queries (0-5 kg each), 400 partially overlapped movements, noise-free.

    Measured on seeds 0-4 (``_trained``, ``evaluate`` with 100 queries): aware 0.038-0.042 mm mean
    against blind 0.081-0.088 (2.0-2.3x); 95th percentile 0.10-0.12 against 0.19-0.22 mm.
    """
    told = evaluate(aware[0], aware[1], n_queries=100, random_state=100_000)
    not_told = evaluate(blind[0], blind[1], n_queries=100, random_state=100_000)
    assert aware[0].payload_input_ and not blind[0].payload_input_
    assert told.position_mm.mean() < not_told.position_mm.mean() / 1.7
    assert np.percentile(told.position_mm, 95) < np.percentile(not_told.position_mm, 95) / 1.4


def test_the_answer_follows_the_payload_it_is_told(aware):
    """The same pose answered for 0 and 5 kg: the joints differ by the sag the learner learned."""
    ik, robot = aware
    q = robot.workspace.sample(20, np.random.default_rng(3))
    heavy = robot.true_pose(q, payload=np.full(20, 5.0))
    for_heavy = ik.predict(heavy.to_array(), payload=5.0)
    for_none = ik.predict(heavy.to_array(), payload=np.zeros(20))
    reached = np.linalg.norm(robot.true_pose(for_heavy, payload=np.full(20, 5.0)).position - heavy.position, axis=1)
    wrong = np.linalg.norm(robot.true_pose(for_none, payload=np.full(20, 5.0)).position - heavy.position, axis=1)
    assert reached.mean() < wrong.mean() / 2
    # Its own forward models at the payload: the self-check is that of the pose it was asked.
    _, residual = ik.predict(heavy.to_array(), payload=5.0, return_residual=True)
    assert np.all(np.isfinite(residual)) and residual.max() < 1e-4
    pose = ik.predict_pose(for_heavy, payload=5.0)
    assert np.abs(pose.position - heavy.position).max() < 1e-3
    assert np.abs(pose.position - ik.predict_pose(for_heavy, payload=0.0).position).max() > 1e-5
    # One payload for all is the same as one per row; a pickled learner answers alike.
    np.testing.assert_array_equal(ik.predict(heavy.to_array(), payload=np.full(20, 5.0)), for_heavy)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(ik)).predict(heavy.to_array(), payload=5.0), for_heavy)


def test_payload_is_required_when_taken_and_refused_when_blind(aware, blind):
    X = aware[1].true_pose(np.zeros((2, 6)), payload=[1.0, 2.0]).to_array()
    with pytest.raises(ValueError, match="payload is required"):
        aware[0].predict(X)
    with pytest.raises(ValueError, match="payload is required"):
        aware[0].predict_pose(np.zeros((2, 6)))
    with pytest.raises(ValueError, match="blind to it"):
        blind[0].predict(X, payload=[1.0, 2.0])
    with pytest.raises(ValueError, match="blind to it"):
        blind[0].predict_pose(np.zeros((2, 6)), payload=1.0)


def test_the_queries_that_take_no_payload_are_refused_clearly(aware):
    ik, robot = aware
    X = robot.true_pose(np.zeros((2, 6))).to_array()
    for method in (ik.predict_all, ik.predict_weighted):
        with pytest.raises(ValueError, match="payload_input=True"):
            method(X)
    with pytest.raises(ValueError, match="takes the payload"):
        check_omega0(ik, robot, random_state=0)


@pytest.mark.parametrize("payload", [[1.0, 2.0, 3.0], [1.0, -1.0], [1.0, np.nan], [[1.0, 2.0]], "heavy", 1e6])
def test_a_bad_payload_is_named(aware, payload):
    X = aware[1].true_pose(np.zeros((2, 6))).to_array()
    with pytest.raises(ValueError, match="payload"):
        aware[0].predict(X, payload=payload)


def test_strategies_without_exact_labels_and_residual_learning_are_refused():
    robot = _robot()
    aware = exact_decomposition(PUMA560.joint_limits, payload=True)
    with pytest.raises(ValueError, match="independent and partially overlapped"):
        train(aware, robot, strategy="fully-overlapped", movements=100, random_state=0)
    q = robot.workspace.sample(50, np.random.default_rng(0))
    with pytest.raises(ValueError, match="independent and partially overlapped"):
        clone(aware).fit(robot.move(q).to_array(), q)
    with pytest.raises(ValueError, match="residual=False"):
        train(clone(aware).set_params(residual=True), robot, strategy="partially-overlapped", movements=100)
    fitted = train(clone(aware), robot, strategy="independent", movements=200, random_state=0)
    with pytest.raises(ValueError, match="partial_fit"):
        fitted.partial_fit(robot.move(q).to_array(), q)
    robot.close()


def test_a_failed_fit_leaves_the_fitted_learner_unchanged(aware):
    ik, robot = aware
    X = robot.true_pose(robot.workspace.sample(5, np.random.default_rng(4)), payload=2.0).to_array()
    before, tau = ik.predict(X, payload=2.0), ik.tau_
    q = robot.workspace.sample(30, np.random.default_rng(5))
    arbitrary = Records.observed(q, robot.move(q), payload=robot.last_payloads)
    with pytest.raises(ValueError, match="partially overlapped"):
        ik.fit_records(arbitrary)
    assert ik.tau_ is tau
    np.testing.assert_array_equal(ik.predict(X, payload=2.0), before)


def test_get_params_and_clone_keep_payload_input():
    ik = exact_decomposition(PUMA560.joint_limits, degree=2, payload=True)
    twin = clone(ik)
    assert twin.get_params()["payload_input"] is True
    assert twin.get_params()["tau__conditions"] == 1
    assert type(twin.tau.forward_estimator.steps[0][1]) is ConditionedBasis
    assert clone(DecomposedIK()).get_params()["payload_input"] is False
    with pytest.raises(ValueError, match="payload_input"):
        DecomposedIK(payload_input="yes").fit_records(Records.observed(np.zeros((1, 6)), _pose()))


def _pose():
    robot = SimulatedRobot(PUMA560, workspace="paper-psom")
    pose = robot.true_pose(np.zeros((1, 6)))
    robot.close()
    return pose


def test_nearest_neighbour_components_take_the_payload_standardised():
    """The paper's 1-NN components with the payload column (normalize=True): trained and told, they answer."""
    robot = _robot()
    ik = train(DecomposedIK(payload_input=True), robot, strategy="partially-overlapped", movements=200, random_state=0)
    assert ik.tau_.n_features_in_ == 4 and ik.omega0_.n_features_in_ == 4 and ik.phi0_.n_features_in_ == 5
    result = evaluate(ik, robot, n_queries=20, random_state=1)
    assert np.all(np.isfinite(result.position_mm))
    robot.close()


def _forward(q, w):
    """A forward model that is f(q) + w g(q) with f and g in the kinematic basis: x (n, 3)."""
    return np.stack(
        [
            np.cos(q[:, 0]) * (0.4 + 0.01 * w) + np.sin(q[:, 1]),
            np.sin(q[:, 0]) * np.cos(q[:, 2]) + 0.002 * w * np.sin(q[:, 1]),
            np.cos(q[:, 1]) * np.sin(q[:, 2]) - 0.003 * w,
        ],
        axis=1,
    )


@pytest.mark.parametrize("wrapped", [False, True])
def test_an_inverse_with_a_condition_solves_for_the_joints_with_the_condition_held(wrapped):
    """Exact on data in its class, by the bound basis (bare) and by the generic forward model (wrapped)."""
    rng = np.random.default_rng(0)
    q, w = rng.uniform(-1, 1, (300, 3)), rng.uniform(0, 5, 300)
    steps = [FunctionTransformer()] if wrapped else []
    inverse = InverseByForward(make_pipeline(*steps, ConditionedBasis(), LinearRegression()), conditions=1)
    inverse.fit(np.column_stack([_forward(q, w), w]), q)
    queries, weights = rng.uniform(-0.8, 0.8, (40, 3)), rng.choice([0.0, 2.5, 5.0], 40)
    answers, residual = inverse.predict(np.column_stack([_forward(queries, weights), weights]), return_residual=True)
    assert np.abs(_forward(answers, weights) - _forward(queries, weights)).max() < 1e-9
    assert residual.max() < 1e-9
    # Another condition than the one the pose was made with: another answer.
    other = inverse.predict(np.column_stack([_forward(queries, weights), 5.0 - weights]))
    assert np.abs(other - answers).max() > 1e-3
    assert inverse.compiled_search() is None  # the compiled kernels take no conditions


def test_conditions_need_columns_and_the_basis_jacobian_is_its_derivative():
    with pytest.raises(ValueError, match="conditions=3"):
        InverseByForward(conditions=3).fit(np.zeros((5, 3)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="conditions"):
        InverseByForward(conditions=-1).fit(np.zeros((5, 4)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="joints besides"):
        ConditionedBasis(conditions=2).fit(np.zeros((3, 2)))
    rng = np.random.default_rng(1)
    Z = np.column_stack([rng.uniform(-1, 1, (4, 3)), rng.uniform(0, 5, (4, 2))])
    basis = ConditionedBasis(degree=2, conditions=2).fit(Z)
    assert basis.transform(Z).shape == (4, 3 * 125)
    step = 1e-6
    numeric = np.stack(
        [(basis.transform(Z + step * e) - basis.transform(Z - step * e)) / (2 * step) for e in np.eye(5)], axis=2
    )
    assert np.abs(basis.jacobian(Z) - numeric).max() < 1e-7
