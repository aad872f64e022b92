"""``ik_env.kernels``: the compiled OPW closed form and 3x3 pieces against their numpy originals.

Each kernel is run twice, compiled (where numba imports) and as the plain Python it is without
numba (``py_func``), and held to ``ik_env.closed_form`` (1e-12 rad, modulo 2 pi, and the same
reachable flags), ``numpy.linalg.solve``, ``ik_env.project_to_so3`` and ``ik_env.geodesic_angle``.
"""

import numpy as np
import pytest

from ik_env import ROBOTS, forward_kinematics, geodesic_angle, opw_structure, project_to_so3
from ik_env import kernels as K

OPW_ARMS = [name for name, arm in ROBOTS.items() if opw_structure(arm) is not None]


def _both(name):
    """The kernel compiled (where numba is there) and its plain Python source."""
    function = getattr(K, name)
    return [function, getattr(function, "py_func", function)]


def _pose(position, rotation):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation, position
    return T


@pytest.mark.parametrize("name", OPW_ARMS)
@pytest.mark.parametrize("variant", [0, 1], ids=["compiled", "python"])
def test_the_closed_form_is_the_opw_structure_s(name, variant):
    arm = ROBOTS[name]
    structure = opw_structure(arm)
    limits = arm.joint_limits
    rng = np.random.default_rng(5)
    joints = np.vstack([rng.uniform(-np.pi, np.pi, (40, 6)), rng.uniform(limits[:, 0], limits[:, 1], (40, 6))])
    joints[:5, 4] = 0.0  # the wrist singularity: joint 4 is set to 0 there, as solve's default
    pose = forward_kinematics(arm, joints)
    far = pose.position.copy()
    far[-3:] *= 10.0  # out of every branch's reach
    expected, reachable = structure.solve(far, pose.rotation)
    assert not reachable[-3:].any() and reachable.any()
    solve, arrays = _both("opw_solve")[variant], K.opw_arrays(structure)
    solutions, found = np.empty((8, 6)), np.empty(8, dtype=bool)
    for i in range(len(joints)):
        solve(arrays, _pose(far[i], pose.rotation[i]), solutions, found)
        np.testing.assert_array_equal(found, reachable[i])
        assert np.abs(np.angle(np.exp(1j * (solutions - expected[i])))).max() < 1e-12, i


@pytest.mark.parametrize("variant", [0, 1], ids=["compiled", "python"])
def test_the_3x3_pieces_are_their_numpy_originals(variant):
    rng = np.random.default_rng(6)
    solve3, project, angle = (_both(name)[variant] for name in ("solve3", "project_to_so3", "geodesic_angle"))
    product, determinant = _both("product3")[variant], _both("determinant3")[variant]
    step, C = np.empty(3), np.empty((3, 3))
    for _ in range(50):
        A, g = rng.normal(size=(3, 3)), rng.normal(size=3)
        assert solve3(A, g, step)
        np.testing.assert_allclose(A @ step, g, rtol=0, atol=1e-10 * np.abs(A).sum())
        product(A, g[:, None] * A, False, C)
        np.testing.assert_allclose(C, A @ (g[:, None] * A), rtol=0, atol=1e-14)
        product(A, A, True, C)
        np.testing.assert_allclose(C, A.T @ A, rtol=0, atol=1e-14)
        assert determinant(A) == pytest.approx(np.linalg.det(A), abs=1e-13)
    assert not solve3(np.zeros((3, 3)), np.ones(3), step)
    assert not solve3(np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]), np.ones(3), step)
    R = np.empty((3, 3))
    for M in [project_to_so3(rng.normal(size=(3, 3)))[0] + 1e-7 * rng.normal(size=(3, 3)), rng.normal(size=(3, 3))]:
        M = M if np.linalg.det(M) > 0 else -M
        assert project(M, R)
        np.testing.assert_allclose(R, project_to_so3(M)[0], rtol=0, atol=1e-13)
    assert not project(np.diag([1.0, 1.0, -1.0]), R)  # det < 0: no polar rotation to reach
    for _ in range(20):
        A, B = project_to_so3(rng.normal(size=(2, 3, 3)))
        assert angle(A, B) == pytest.approx(geodesic_angle(A, B)[0], abs=1e-14)
        near = project_to_so3(A + 1e-9 * rng.normal(size=(3, 3)))[0]
        assert angle(A, near) == pytest.approx(geodesic_angle(A, near)[0], abs=1e-14)


def test_opw_arrays_are_the_structure_s_fields():
    structure = opw_structure(ROBOTS["puma560"])
    lengths, base, flange, signs, offsets, theta_offset = K.opw_arrays(structure)
    np.testing.assert_array_equal(lengths, [structure.a1, structure.a2, structure.b, structure.c2, structure.c3])
    np.testing.assert_allclose(base @ structure.base, np.eye(4), rtol=0, atol=1e-15)
    np.testing.assert_allclose(flange @ structure.flange, np.eye(4), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(signs, structure.signs)
    np.testing.assert_array_equal(offsets, structure.offsets)
    np.testing.assert_array_equal(theta_offset, structure.theta_offset)
