"""``learners.AdaptiveIK``: calibration, then the compliance and the smooth errors it leaves out."""

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sklearn.base import clone

from decomposition import evaluate, train
from ik_env import PUMA560, ROBOTS, Perturbation, PumaIKEnv, forward_kinematics, frames
from learners import AdaptiveIK, CalibratedIK, compliance_columns

COMPLIANCE = Perturbation(joint_compliance=[1e-5, 1e-5, 1e-5, 5e-5, 5e-5, 5e-5], payload=5.0)
ENCODERS = Perturbation(joint_offset=[0.0, 0.01, -0.01, 0.0, 0.02, 0.0])


def _trained(learner, perturbation, movements, noise=0.0):
    env = PumaIKEnv("paper-psom", position_noise=noise, orientation_noise=10 * noise, perturbations=[(0, perturbation)])
    env.reset(seed=0)
    train(learner, env, strategy="standard", movements=movements, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = evaluate(learner, env, n_queries=100, random_state=1)
    env.close()
    return result


def test_compliance_is_learned_where_calibration_cannot_follow_it():
    calibrated = _trained(CalibratedIK(PUMA560), COMPLIANCE, 64)
    adaptive = _trained(AdaptiveIK(PUMA560), COMPLIANCE, 64)
    # Calibration keeps the sag's non-rigid part (about 0.1 mm); the compliance terms take it.
    assert calibrated.position_mm.mean() > 0.05
    assert adaptive.position_mm.mean() < calibrated.position_mm.mean() / 20


def test_a_geometric_change_is_calibration_s_to_answer():
    calibrated = _trained(CalibratedIK(PUMA560), ENCODERS, 12)
    adaptive = _trained(AdaptiveIK(PUMA560), ENCODERS, 12)
    assert adaptive.position_mm.mean() < 0.01 and adaptive.orientation_rad.mean() < 1e-4
    assert calibrated.position_mm.mean() < 0.01


def test_answers_reach_the_model_s_own_pose():
    env = PumaIKEnv("paper-psom", perturbations=[(0, COMPLIANCE)])
    env.reset(seed=0)
    ik = train(AdaptiveIK(PUMA560), env, strategy="standard", movements=40, random_state=0)
    robot = env.unwrapped.robot
    q = robot.workspace.sample(20, np.random.default_rng(2))
    X = robot.true_pose(q).to_array()
    joints, residual = ik.predict(X, return_residual=True)
    reached = ik.predict_pose(joints)
    assert np.abs(reached.position - X[:, :3]).max() < 1e-9
    assert residual.max() < 1e-9
    # The model predicts the robot: its pose at the true joints is the observed one, to the sag's remainder.
    assert np.linalg.norm(ik.predict_pose(q).position - X[:, :3], axis=1).max() < 1e-5
    env.close()


def test_payload_and_joints_are_checked_by_name_and_a_failed_fit_keeps_the_last():
    env = PumaIKEnv("paper-psom", perturbations=[(0, ENCODERS)])
    env.reset(seed=0)
    ik = train(AdaptiveIK(PUMA560), env, strategy="standard", movements=12, random_state=0)
    X = env.unwrapped.robot.true_pose(np.zeros((3, 6))).to_array()
    with pytest.raises(ValueError, match="payload must be finite masses 0 <= m"):
        ik.predict(X, payload=[-1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"joints must be of shape \(n, 6\)"):
        ik.predict_pose(np.zeros((3, 5)))
    before = ik.calibration_
    with pytest.raises(ValueError):
        ik.fit(X, np.zeros((3, 5)))
    assert ik.calibration_ is before
    assert not hasattr(clone(ik), "calibration_") and clone(ik).get_params()["compliance"] is True
    env.close()


def test_layer_2_identifies_periodic_joint_errors_by_harmonic():
    """Gear and encoder errors: each joint's first and second harmonic, recovered to 0.2%."""
    amplitude, phase = np.tile([1e-4, 5e-5], (6, 1)), np.tile([0.3, 1.1], (6, 1))
    env = PumaIKEnv("paper-psom", perturbations=[(0, Perturbation(periodic_amplitude=amplitude, periodic_phase=phase))])
    env.reset(seed=0)
    ik = AdaptiveIK(PUMA560, harmonics=2, compliance=False, correction=False)
    train(ik, env, strategy="standard", movements=300, random_state=0)
    # A sin(k q + phi) = A cos(phi) sin(k q) + A sin(phi) cos(k q)
    truth = np.stack([amplitude * np.cos(phase), amplitude * np.sin(phase)], axis=2)
    assert ik.harmonic_coef_.shape == (6, 2, 2)
    assert np.abs(ik.harmonic_coef_ - truth).max() < 2e-3 * amplitude.max()
    assert evaluate(ik, env, n_queries=100, random_state=5).position_mm.mean() < 1e-4
    blind = train(
        AdaptiveIK(PUMA560, harmonics=0, compliance=False, correction=False),
        env,
        strategy="standard",
        movements=300,
        random_state=0,
    )
    assert evaluate(blind, env, n_queries=100, random_state=5).position_mm.mean() > 1e-3
    env.close()


@pytest.mark.parametrize("name", ["puma560", "ur5e"])
def test_compliance_columns_are_the_first_order_deflection_of_point_masses(name):
    # An independent oracle: point masses on the bodies, their gravity torques joint by joint, the
    # joints deflected by -k tau, and the tool pose's change by forward kinematics.
    geometry = ROBOTS[name]
    rng = np.random.default_rng(0)
    q, payload = rng.uniform(-2.0, 2.0, (20, 6)), rng.uniform(0.0, 5.0, 20)
    mass, centre = rng.uniform(1.0, 10.0, 6), rng.uniform(-0.1, 0.1, (6, 3))  # body j's, in frame j + 1
    k = rng.uniform(1e-8, 3e-8, 6)  # rad/(N m): deflections of microradians, second order below 1e-12
    gravity = np.array([0.0, 0.0, -9.81])
    T, tool = frames(geometry, q), forward_kinematics(geometry, q).position
    loads = [
        (m, T[:, j + 1, :3, 3] + T[:, j + 1, :3, :3] @ c) for j, (m, c) in enumerate(zip(mass, centre, strict=True))
    ]
    torque = np.zeros((len(q), 6))
    for i in range(6):
        axis, origin = T[:, i, :3, 2], T[:, i, :3, 3]
        for j, (m, point) in enumerate([*loads, (payload, tool)]):
            if j >= i:  # the bodies beyond joint i, and the payload
                torque[:, i] += np.einsum("nk,nk->n", axis, np.cross(point - origin, np.outer(m, gravity)))
    before, after = forward_kinematics(geometry, q), forward_kinematics(geometry, q - k * torque)
    coef = [k[i] * term for i in range(6) for j in range(i, 6) for term in (mass[j], *(mass[j] * centre[j]))]
    predicted = compliance_columns(geometry, q, payload, gravity) @ np.concatenate([coef, k])
    turn = Rotation.from_matrix(after.rotation @ np.swapaxes(before.rotation, 1, 2)).as_rotvec()
    np.testing.assert_allclose(predicted[:, :3], after.position - before.position, rtol=0, atol=1e-11)
    np.testing.assert_allclose(predicted[:, 3:], turn, rtol=0, atol=1e-11)
    assert np.abs(turn).max() > 1e-7  # the deflection is not vanishing
