"""Analytic forward kinematics and the pose helpers."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ik_env import (
    PUMA560,
    Perturbation,
    Pose,
    cross_point,
    forward_kinematics,
    geodesic_angle,
    make_workspace,
    orientation_five,
    pose_array,
    project_to_so3,
)


def _dh(theta, d, a, alpha):
    """Textbook DH matrix for one joint, built from elementary transforms."""
    rz = np.eye(4)
    rz[:2, :2] = [[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]]
    tz, tx, rx = np.eye(4), np.eye(4), np.eye(4)
    tz[2, 3], tx[0, 3] = d, a
    rx[1:3, 1:3] = [[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]]
    return rz @ tz @ tx @ rx


def test_fk_matches_elementary_transforms(rng):
    geometry = PUMA560.perturbed(Perturbation(joint_offset=[0.1, 0, 0, 0, 0.2, 0], tool_translation=[0, 0, 0.1]))
    q = rng.uniform(-2, 2, size=(20, 6))
    pose = forward_kinematics(geometry, q)
    for row in range(len(q)):
        T = np.eye(4)
        for i in range(6):
            T = T @ _dh(q[row, i] + geometry.theta_offset[i], geometry.d[i], geometry.a[i], geometry.alpha[i])
        np.testing.assert_allclose(pose.rotation[row], T[:3, :3], atol=1e-12)
        np.testing.assert_allclose(pose.position[row], T[:3, 3] + T[:3, 2] * 0.1, atol=1e-12)


def test_nominal_cross_point_is_flange_minus_d6_z6(rng):
    q = make_workspace("full", PUMA560).sample(50, rng)
    pose = forward_kinematics(PUMA560, q)
    expected = pose.position - PUMA560.d[5] * pose.rotation[:, :, 2]
    np.testing.assert_allclose(pose.cross_point, expected, atol=1e-12)
    np.testing.assert_allclose(cross_point(PUMA560, q), expected, atol=1e-12)


def test_cross_point_does_not_move_with_the_wrist(rng):
    q = rng.uniform(-1, 1, size=(30, 6))
    moved = q.copy()
    moved[:, 3:] = rng.uniform(-1, 1, size=(30, 3))
    np.testing.assert_allclose(cross_point(PUMA560, q), cross_point(PUMA560, moved), atol=1e-12)


def test_pose_array_round_trip_and_layout(rng):
    pose = forward_kinematics(PUMA560, rng.uniform(-1, 1, size=(5, 6)))
    X = pose.to_array()
    assert X.shape == (5, 12)
    np.testing.assert_array_equal(X[:, :3], pose.position)
    np.testing.assert_array_equal(X[:, 3:6], pose.rotation[:, 0, :])  # row-major
    back = Pose.from_array(X)
    np.testing.assert_array_equal(back.rotation, pose.rotation)
    np.testing.assert_array_equal(pose_array(pose.position, pose.rotation), X)
    with pytest.raises(ValueError, match=r"shape \(12,\) or \(n, 12\)"):
        Pose.from_array(np.zeros((2, 11)))


def test_orientation_five_is_last_column_then_last_row():
    R = Rotation.from_euler("xyz", [0.3, -0.2, 0.9]).as_matrix()
    five = orientation_five(R)
    assert five.shape == (1, 5)
    np.testing.assert_array_equal(five[0], [R[0, 2], R[1, 2], R[2, 2], R[2, 0], R[2, 1]])


@pytest.mark.parametrize("angle", [1e-9, 1e-5, 0.3, 2.0, np.pi - 1e-6])
def test_geodesic_angle_is_accurate_at_every_size(angle):
    R1 = Rotation.from_euler("zyx", [0.4, 0.1, -0.7]).as_matrix()
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    R2 = R1 @ Rotation.from_rotvec(angle * axis).as_matrix()
    assert geodesic_angle(R1, R2)[0] == pytest.approx(angle, rel=1e-6, abs=1e-15)


def test_project_to_so3_returns_the_nearest_rotation(rng):
    R = Rotation.random(10, random_state=1).as_matrix()
    noisy = R + rng.normal(0, 0.01, R.shape)
    P = project_to_so3(noisy)
    np.testing.assert_allclose(P @ np.swapaxes(P, 1, 2), np.broadcast_to(np.eye(3), P.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(P), 1.0, atol=1e-12)
    assert np.all(geodesic_angle(P, R) < 0.05)
    np.testing.assert_allclose(project_to_so3(R), R, atol=1e-12)
    reflection = np.diag([1.0, 1.0, -1.0])
    assert np.linalg.det(project_to_so3(reflection)[0]) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("joints", "error", "match"),
    [
        (np.zeros(5), ValueError, r"shape \(6,\) or \(n, 6\)"),
        (np.full((2, 6), np.nan), ValueError, "finite"),
        ("up", TypeError, "numeric"),
    ],
)
def test_fk_rejects_bad_joints(joints, error, match):
    with pytest.raises(error, match=match):
        forward_kinematics(PUMA560, joints)


def _dh_product(geometry, q):
    """The DH product as written before arms other than DH existed: the oracle of bit-identity."""
    q = q + geometry.theta_offset
    n = len(q)
    T = np.empty((n, 7, 4, 4))
    T[:, 0] = np.eye(4)
    for i in range(6):
        ct, st = np.cos(q[:, i]), np.sin(q[:, i])
        ca, sa, a, d = np.cos(geometry.alpha[i]), np.sin(geometry.alpha[i]), geometry.a[i], geometry.d[i]
        A = np.zeros((n, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -st * ca, st * sa, a * ct
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ct * ca, -ct * sa, a * st
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa, ca, d
        A[:, 3, 3] = 1.0
        T[:, i + 1] = T[:, i] @ A
    return T


def test_the_pumas_poses_are_bit_identical_to_the_dh_product(rng):
    """Regression: the general chain must not move the PUMA's poses by a single bit."""
    geometry = PUMA560.perturbed(Perturbation(joint_offset=[0.1, 0, 0.2, 0, 0, 0], a=[0, 0.01, 0, 0, 0, 0]))
    for arm in (PUMA560, geometry):
        q = rng.uniform(-3, 3, size=(500, 6))
        T = _dh_product(arm, q)
        pose = forward_kinematics(arm, q)
        np.testing.assert_array_equal(pose.position, T[:, 6, :3, 3])
        np.testing.assert_array_equal(pose.rotation, T[:, 6, :3, :3])
        np.testing.assert_array_equal(pose.cross_point, T[:, 4, :3, 3])  # the origin of DH frame 4
