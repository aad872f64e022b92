"""Vectorised forward kinematics of any arm description and the pose helpers used everywhere.

A pose is a position (m) and a rotation matrix; stacked poses travel as a ``Pose`` or as the
12-column pose array ``[x, y, z, R00, R01, R02, R10, ..., R22]`` (position, then the rotation
row-major) that learners take as input.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from ik_env.geometry import ArmGeometry, real_array

__all__ = [
    "Pose",
    "as_joints",
    "cross_point",
    "forward_kinematics",
    "frames",
    "geodesic_angle",
    "orientation_five",
    "pose_array",
    "project_to_so3",
    "rotation_from_rotvec",
]


def as_joints(joints: ArrayLike, name: str = "joints", *, check_finite: bool = True) -> NDArray[np.float64]:
    """Validate joint angles and return them as a float64 array of shape (n, 6).

    Parameters
    ----------
    joints : array-like, shape (6,) or (n, 6), rad
        Joint angles.
    name : str
        Argument name quoted in error messages.
    check_finite : bool
        Reject NaN and infinite entries (callers that test bounds anyway may skip this).

    Returns
    -------
    ndarray, shape (n, 6)
        A view of ``joints`` when it already is a plain float64 array, a new array otherwise.

    Raises
    ------
    TypeError
        For complex, string, bool or time values (they would convert silently).
    ValueError
        For a wrong shape or, with ``check_finite``, NaN or infinite entries.
    """
    if type(joints) is np.ndarray and joints.dtype == np.float64:
        q = joints  # the hot path of ``move``: nothing to convert or refuse
    else:
        q = real_array(joints, name, "numeric joint angles of shape (6,) or (n, 6) in rad")
    if q.ndim == 1:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != 6:
        raise ValueError(f"{name} must have shape (6,) or (n, 6) in rad, got shape {np.shape(joints)}")
    if check_finite and not np.isfinite(q).all():
        bad = np.argwhere(~np.isfinite(q))[0]
        raise ValueError(f"{name} must be finite, got {q[tuple(bad)]} at row {bad[0]}, joint {bad[1]}")
    return q


@dataclass(frozen=True)
class Pose:
    """Stacked poses of the gripper (and, where measured, the cross-point).

    Attributes
    ----------
    position : ndarray, shape (n, 3), m
        Gripper point in the world (the arm's base frame; DH frame 0).
    rotation : ndarray, shape (n, 3, 3)
        Gripper orientation; columns are the gripper axes in world coordinates.
    cross_point : ndarray, shape (n, 3), m, or None
        The wrist centre, where the last three axes cross (see :func:`cross_point`); None
        when not measured.
    """

    position: NDArray[np.float64]
    rotation: NDArray[np.float64]
    cross_point: NDArray[np.float64] | None = None

    def __len__(self) -> int:
        return len(self.position)

    def __getitem__(self, index: int | slice | NDArray[np.integer[Any]] | NDArray[np.bool_]) -> Pose:
        cross = None if self.cross_point is None else np.atleast_2d(self.cross_point[index])
        return Pose(np.atleast_2d(self.position[index]), self.rotation[index].reshape(-1, 3, 3), cross)

    def to_array(self) -> NDArray[np.float64]:
        """The 12-column pose array, shape (n, 12): position (m), then rotation row-major."""
        return pose_array(self.position, self.rotation)

    @classmethod
    def from_array(cls, poses: ArrayLike) -> Pose:
        """Build a ``Pose`` from a pose array of shape (12,) or (n, 12)."""
        X = np.asarray(poses, dtype=np.float64)
        if X.ndim == 1:
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != 12:
            raise ValueError(f"poses must have shape (12,) or (n, 12), got shape {np.shape(poses)}")
        return cls(X[:, :3].copy(), X[:, 3:].reshape(-1, 3, 3).copy())


def frames(geometry: ArmGeometry, joints: ArrayLike) -> NDArray[np.float64]:
    """World transforms of the chain's frames 0 to 6 (frame 6 is the flange, before the tool).

    For a standard DH table these are the DH frames 0 to 6. In general frame ``i`` (0 to 5) is
    the frame in which joint ``i+1`` turns about z, moving with joint ``i`` (see
    :mod:`ik_env.chain`).

    Parameters
    ----------
    geometry : ArmGeometry
        Any arm description (``DHGeometry``, ``ModifiedDHGeometry``, ``OPWGeometry``, ``ChainGeometry``).
    joints : array-like, shape (6,) or (n, 6), rad
        Commanded joint angles; ``geometry.theta_offset`` is added to them.

    Returns
    -------
    ndarray, shape (n, 7, 4, 4)
    """
    return geometry.chain.frames(as_joints(joints) + geometry.theta_offset)


def forward_kinematics(geometry: ArmGeometry, joints: ArrayLike) -> Pose:
    """Pose of the gripper (and the wrist centre) for each row of joint angles.

    Parameters
    ----------
    geometry : ArmGeometry
        Any arm description.
    joints : array-like, shape (6,) or (n, 6), rad
        Commanded joint angles.

    Returns
    -------
    Pose
        ``position`` (n, 3) m, ``rotation`` (n, 3, 3) and ``cross_point`` (n, 3) m: the wrist
        centre (see :func:`cross_point`).
    """
    T = frames(geometry, joints)
    flange_R, flange_p = T[:, 6, :3, :3], T[:, 6, :3, 3]
    tool_R = geometry.tool_rotation_matrix
    position = flange_p + flange_R @ geometry.tool_translation
    return Pose(position, flange_R @ tool_R, geometry.chain.wrist_centres(T))


def cross_point(geometry: ArmGeometry, joints: ArrayLike) -> NDArray[np.float64]:
    """The wrist centre, shape (n, 3), m: where the last three axes cross.

    Where they do not (``geometry.wrist_offset > 0``), the point of axis 6 nearest to axis 5,
    which keeps the centre fixed in the flange frame (the paper's estimate from steps of
    joints 6 and 5 finds it too). For a standard DH table with a spherical wrist it is the
    origin of DH frame 4.
    """
    return geometry.chain.wrist_centres(frames(geometry, joints))


def orientation_five(rotation: ArrayLike) -> NDArray[np.float64]:
    """The paper's five-element orientation vector: last column, then last row of R.

    Parameters
    ----------
    rotation : array-like, shape (3, 3) or (n, 3, 3)

    Returns
    -------
    ndarray, shape (n, 5)
        ``[R02, R12, R22, R20, R21]``; it determines R except where R22 = +-1.
    """
    R = np.asarray(rotation, dtype=np.float64).reshape(-1, 3, 3)
    return np.column_stack([R[:, 0, 2], R[:, 1, 2], R[:, 2, 2], R[:, 2, 0], R[:, 2, 1]])


def pose_array(position: ArrayLike, rotation: ArrayLike) -> NDArray[np.float64]:
    """Flatten positions (n, 3) m and rotations (n, 3, 3) into the pose array (n, 12)."""
    p = np.asarray(position, dtype=np.float64).reshape(-1, 3)
    R = np.asarray(rotation, dtype=np.float64).reshape(-1, 9)
    if len(p) != len(R):
        raise ValueError(f"position and rotation must have the same number of rows, got {len(p)} and {len(R)}")
    return np.hstack([p, R])


def geodesic_angle(R1: ArrayLike, R2: ArrayLike) -> NDArray[np.float64]:
    """Angle of the rotation ``R1^T R2``, shape (n,), rad in [0, pi].

    Computed as ``atan2(|vee(M - M^T)| / 2, (trace(M) - 1) / 2)``, which stays accurate for
    small angles where ``arccos`` of the trace loses half the digits.
    """
    A = np.asarray(R1, dtype=np.float64).reshape(-1, 3, 3)
    B = np.asarray(R2, dtype=np.float64).reshape(-1, 3, 3)
    M = np.swapaxes(A, 1, 2) @ B
    # The norm and the trace summed in their own order (x^2 + y^2, then + z^2), without the calls
    # that stacking and np.linalg.norm cost a single pose in the env's step (the same numbers).
    x, y, z = M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0], M[:, 1, 0] - M[:, 0, 1]
    trace = M[:, 0, 0] + M[:, 1, 1] + M[:, 2, 2]
    return np.arctan2(0.5 * np.sqrt(x * x + y * y + z * z), 0.5 * (trace - 1.0))


def project_to_so3(matrices: ArrayLike) -> NDArray[np.float64]:
    """Nearest rotation (Frobenius norm) to each 3x3 matrix, by SVD; shape (n, 3, 3)."""
    M = np.asarray(matrices, dtype=np.float64).reshape(-1, 3, 3)
    U, _, Vt = np.linalg.svd(M)
    sign = np.sign(np.linalg.det(U @ Vt))
    sign[sign == 0] = 1.0
    U[:, :, 2] *= sign[:, None]
    return U @ Vt


def rotation_from_rotvec(rotvec: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices from rotation vectors (n, 3) rad; shape (n, 3, 3)."""
    return Rotation.from_rotvec(np.array(rotvec, dtype=np.float64).reshape(-1, 3)).as_matrix()


def _harmonics(q: NDArray, degree: int) -> tuple[NDArray, NDArray]:
    """Per-joint factors [1, cos q, sin q, ..., cos dq, sin dq] and their derivatives, (n, m, 2d+1)."""
    k = np.arange(1, degree + 1)
    angle = q[:, :, None] * k
    values = np.concatenate(
        [np.ones((*q.shape, 1)), np.stack([np.cos(angle), np.sin(angle)], -1).reshape(*q.shape, -1)], -1
    )
    slopes = np.stack([-k * np.sin(angle), k * np.cos(angle)], -1).reshape(*q.shape, -1)
    return values, np.concatenate([np.zeros((*q.shape, 1)), slopes], -1)


def _check_basis_input(joints: ArrayLike, degree: int) -> NDArray[np.float64]:
    q = np.asarray(joints, dtype=np.float64)
    if q.ndim != 2:
        raise ValueError(f"joints must have shape (n, m), got shape {q.shape}")
    if isinstance(degree, bool) or not isinstance(degree, int | np.integer) or degree < 1:
        raise ValueError(f"degree must be an int >= 1, got {degree!r}")
    return q


def trig_basis(joints: ArrayLike, degree: int = 1) -> NDArray[np.float64]:
    """Tensor-product basis of {1, cos q_i, sin q_i} (and higher harmonics) over the joints.

    Every entry of the pose of a chain of revolute joints is a linear combination of the
    ``degree=1`` products, whatever the link lengths, twists, encoder offsets or tool.

    Parameters
    ----------
    joints : array-like, shape (n, m), rad
    degree : int
        Harmonics per joint: {1, cos kq, sin kq for k = 1..degree}.

    Returns
    -------
    ndarray, shape (n, (2 degree + 1)**m)
        Columns ordered with the first joint's factor varying slowest.
    """
    q = _check_basis_input(joints, degree)
    values, _ = _harmonics(q, degree)
    basis = np.ones((len(q), 1))
    for j in range(q.shape[1]):
        basis = (basis[:, :, None] * values[:, j, None, :]).reshape(len(q), -1)
    return basis


def trig_basis_jacobian(joints: ArrayLike, degree: int = 1) -> NDArray[np.float64]:
    """d trig_basis / d joints, shape (n, (2 degree + 1)**m, m)."""
    q = _check_basis_input(joints, degree)
    values, slopes = _harmonics(q, degree)
    n, m = q.shape
    out = np.empty((n, (2 * degree + 1) ** m, m))
    for mu in range(m):
        basis = np.ones((n, 1))
        for j in range(m):
            factor = slopes[:, j] if j == mu else values[:, j]
            basis = (basis[:, :, None] * factor[:, None, :]).reshape(n, -1)
        out[:, :, mu] = basis
    return out
