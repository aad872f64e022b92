"""Learning from the nominal model (decomposition.residual): nominal components, and what they buy."""

import pickle

import numpy as np
import pytest
from oracles import NumpyPuma
from sklearn.base import clone
from sklearn.neighbors import KNeighborsRegressor

from comparison.perturbations import PERTURBATIONS
from decomposition import DecomposedIK, NominalComponent, Residual, evaluate, train
from decomposition.residual import _zyz
from ik_env import PUMA560, ROBOTS, cross_point, forward_kinematics, make_workspace, orientation_five
from learners import InverseByForward

WORKSPACE = make_workspace("paper-psom", PUMA560)
THETA0 = WORKSPACE.center[:3]


@pytest.fixture
def joints():
    return WORKSPACE.sample(50, np.random.default_rng(3))


def _closest(candidates, truth):
    wrapped = np.angle(np.exp(1j * (candidates - truth[:, None])))
    return np.linalg.norm(wrapped, axis=2).min(axis=1)


def test_the_nominal_inverses_contain_the_true_joints(joints):
    theta, nu = joints[:, :3], joints[:, 3:]
    tau = NominalComponent(PUMA560, "tau", THETA0)(cross_point(PUMA560, joints))
    assert tau.shape == (50, 4, 3)
    assert _closest(tau, theta).max() < 1e-9
    reference = forward_kinematics(PUMA560, np.hstack([np.broadcast_to(THETA0, (50, 3)), nu])).rotation
    for orientation, features in (("five", orientation_five(reference)), ("matrix", reference.reshape(50, 9))):
        phi0 = NominalComponent(PUMA560, "phi0", THETA0, orientation)(features)
        assert phi0.shape == (50, 2, 3)
        assert _closest(phi0, nu).max() < 1e-9


def test_the_nominal_forward_components_are_the_decomposition_of_the_arm(joints):
    theta, nu = joints[:, :3], joints[:, 3:]
    at_theta0 = np.hstack([np.broadcast_to(THETA0, (50, 3)), nu])
    omega0 = NominalComponent(PUMA560, "omega0", THETA0)(theta)[:, 0].reshape(50, 3, 3)
    rotation = forward_kinematics(PUMA560, joints).rotation
    reference = forward_kinematics(PUMA560, at_theta0).rotation
    np.testing.assert_allclose(omega0 @ rotation, reference, atol=1e-12)  # Omega_0(theta) Omega = Omega(theta_0, nu)
    at_reference = NominalComponent(PUMA560, "omega0", THETA0)(THETA0[None])[0, 0].reshape(3, 3)
    np.testing.assert_allclose(at_reference, np.eye(3), atol=1e-12)
    inverse = NominalComponent(PUMA560, "phi0_inverse", THETA0)(nu)[:, 0]
    np.testing.assert_allclose(inverse, reference.reshape(50, 9), atol=1e-12)
    centre = NominalComponent(PUMA560, "tau_forward", THETA0)(theta)[:, 0]
    np.testing.assert_allclose(centre, cross_point(PUMA560, np.hstack([theta, np.zeros((50, 3))])), atol=1e-12)


def test_five_elements_give_back_the_rotation(joints):
    rotation = forward_kinematics(PUMA560, joints).rotation
    np.testing.assert_allclose(_zyz(orientation_five(rotation)), rotation, atol=1e-12)


def test_on_the_nominal_arm_the_correction_is_zero_and_the_answers_exact():
    robot = NumpyPuma(workspace="paper-psom")
    ik = train(DecomposedIK(residual=True), robot, strategy="partially-overlapped", movements=16, random_state=0)
    result = evaluate(ik, robot, n_queries=100, random_state=1)
    assert result.position_mm.max() < 1e-6
    assert result.orientation_rad.max() < 1e-9


@pytest.mark.parametrize("kind", ["encoder shift", "link length"])
def test_a_perturbed_arm_is_learned_from_fewer_movements(kind):
    # Measured (seed 0, 100 movements): 1-NN 175-180 mm, residual 1-NN 9-18 mm.
    errors = {}
    for residual in (False, True):
        robot = NumpyPuma(PERTURBATIONS[kind], workspace="paper-psom")
        ik = train(
            DecomposedIK(residual=residual), robot, strategy="partially-overlapped", movements=100, random_state=0
        )
        errors[residual] = evaluate(ik, robot, n_queries=200, random_state=1).position_mm.mean()
    assert errors[True] < errors[False] / 5, errors


def test_an_inverse_through_a_forward_model_gets_the_correction_on_its_forward_model():
    from learners.recommended import _basis

    limits = PUMA560.joint_limits
    ik = DecomposedIK(
        tau=InverseByForward(_basis(), limits=limits[:3]),
        phi0=InverseByForward(_basis(), limits=limits[3:]),
        omega0=_basis(),
        phi0_inverse=_basis(),
        normalize=False,
        residual=True,
    )
    robot = NumpyPuma(PERTURBATIONS["encoder shift"], workspace="paper-psom")
    train(ik, robot, strategy="partially-overlapped", movements=64, random_state=0)
    forward = ik.tau_.forward_
    assert isinstance(forward, Residual) and forward.folded_ is not None
    result = evaluate(ik, robot, n_queries=100, random_state=1)
    assert result.position_mm.mean() < 1e-3  # the basis spans the correction: exact, as without the nominal
    # The folded model (nominal in the basis's coefficients) is the nominal plus the correction.
    theta = WORKSPACE.sample(50, np.random.default_rng(5))[:, :3]
    folded = forward.predict(theta)
    forward.folded_ = None
    np.testing.assert_allclose(folded, forward.predict(theta), atol=1e-12)


def test_fitted_residual_learners_clone_and_pickle():
    robot = NumpyPuma(PERTURBATIONS["bent gripper"], workspace="paper-psom")
    ik = train(DecomposedIK(residual=True), robot, strategy="partially-overlapped", movements=40, random_state=0)
    X = robot.true_pose(WORKSPACE.sample(5, np.random.default_rng(0))).to_array()
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(ik)).predict(X), ik.predict(X))
    assert clone(ik).get_params()["residual"] is True


def test_bad_residual_settings_are_clear_errors():
    robot = NumpyPuma(workspace="paper-psom")
    with pytest.raises(ValueError, match="residual"):
        train(DecomposedIK(residual="yes"), robot, strategy="partially-overlapped", movements=16)
    with pytest.raises(ValueError, match="closed-form IK"):
        NominalComponent(ROBOTS["ur5"], "tau", np.zeros(3))
    with pytest.raises(ValueError, match="kind must be one of"):
        NominalComponent(PUMA560, "wrist", THETA0)
    with pytest.raises(TypeError, match="nominal must be"):
        Residual(KNeighborsRegressor(1), nominal=None).fit(np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="forward_estimator given explicitly"):
        train(DecomposedIK(tau=InverseByForward(), residual=True), robot, strategy="partially-overlapped", movements=16)
