"""The chain of six revolute joints that every arm description reduces to, and its batch FK.

An arm, whatever table or file it comes from, is a base transform, six joints and a flange:
joint ``i`` has a fixed origin (a rigid transform from the previous joint's moving frame) and
then turns about a unit axis of that origin frame; after the sixth joint a fixed transform
reaches the flange. :class:`JointChain` keeps that chain in a normalised form where every joint
turns about the local z axis (the axis is rotated onto z once, at construction), so the forward
kinematics is the same cheap product for every kind of arm, and for a standard DH table it is
the very product the DH formula gives.

Frames: frame 0 is the frame in which joint 1 turns about z; frame ``i`` (1 to 5) is the frame,
moving with joint ``i``, in which joint ``i+1`` turns about z (its origin on that axis); frame 6
is the flange.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "JointChain",
    "align_z_with",
    "line_distance",
    "rotation_about",
    "rotation_from_rpy",
    "rpy_from_rotation",
    "transform",
]

# Distances (m) and sines below this are rounding, not geometry: the frames of an exactly spherical
# wrist put its axes 1e-17 m apart.
_ROUNDING = 1e-12


def transform(rotation: ArrayLike | None = None, translation: ArrayLike | None = None) -> NDArray[np.float64]:
    """Homogeneous transform (4, 4) from a rotation (3, 3) and a translation (3,) m."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if translation is not None:
        T[:3, 3] = translation
    return T


def rotation_about(axis: ArrayLike, angle: float) -> NDArray[np.float64]:
    """Rotation (3, 3) by ``angle`` rad about the unit vector ``axis`` (Rodrigues)."""
    u = np.asarray(axis, dtype=np.float64)
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def align_z_with(axis: ArrayLike) -> NDArray[np.float64]:
    """A rotation Q (3, 3) with ``Q @ [0, 0, 1] == axis`` (unit), exact for the coordinate axes.

    The smallest rotation that does it, written without trigonometry so that axes such as
    ``(0, 1, 0)`` or ``(-1, 0, 0)`` give matrices of exact zeros and ones.
    """
    u = np.asarray(axis, dtype=np.float64)
    if u[2] < -1.0 + 1e-12:  # the half-turn: about x, like any axis normal to z
        return np.diag([1.0, -1.0, -1.0])
    v = np.array([-u[1], u[0], 0.0])  # z x u
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + (K @ K) / (1.0 + u[2])


def rotation_from_rpy(rpy: ArrayLike) -> NDArray[np.float64]:
    """URDF's rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (3, 3) from ``(roll, pitch, yaw)`` rad."""
    cr, cp, cy = np.cos(rpy)
    sr, sp, sy = np.sin(rpy)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_from_rotation(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(roll, pitch, yaw)`` rad of a rotation (3, 3), inverse of :func:`rotation_from_rpy`.

    At pitch = +-90 deg roll and yaw turn about the same axis; yaw is then set to 0.
    """
    cos_pitch = np.hypot(R[0, 0], R[1, 0])
    pitch = np.arctan2(-R[2, 0], cos_pitch)
    # Below 1e-9 the general formulas lose more digits (1e-16 / cos_pitch) than the lock costs.
    if cos_pitch < 1e-9:
        return np.array([np.arctan2(-R[1, 2], R[1, 1]), pitch, 0.0])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def line_distance(p1: ArrayLike, u1: ArrayLike, p2: ArrayLike, u2: ArrayLike) -> NDArray[np.float64]:
    """Distance (m) between lines ``p1 + s u1`` and ``p2 + t u2`` (unit u), vectorised over rows.

    Parameters
    ----------
    p1, u1, p2, u2 : array-like, shape (n, 3) or (3,)

    Returns
    -------
    ndarray, shape (n,)
    """
    p1, u1, p2, u2 = (np.atleast_2d(x) for x in (p1, u1, p2, u2))
    w = p2 - p1
    normal = np.cross(u1, u2)
    norm = np.linalg.norm(normal, axis=1)
    parallel = norm < _ROUNDING
    skew = np.abs(np.einsum("ij,ij->i", w, normal)) / np.where(parallel, 1.0, norm)
    return np.where(parallel, np.linalg.norm(np.cross(w, u1), axis=1), skew)


def _closest_point_on_first(
    p1: NDArray[np.float64], u1: NDArray[np.float64], p2: NDArray[np.float64], u2: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    """The point of line 1 nearest line 2 (unit directions), or None when they are parallel."""
    b = float(u1 @ u2)
    denominator = 1.0 - b * b
    if denominator < _ROUNDING:
        return None
    w = p2 - p1
    s = (float(w @ u1) - b * float(w @ u2)) / denominator
    return p1 + s * u1


def _inverse(T: NDArray[np.float64]) -> NDArray[np.float64]:
    R, t = T[:3, :3], T[:3, 3]
    return transform(R.T, -R.T @ t)


@dataclass(frozen=True, eq=False)
class JointChain:
    """Six revolute joints about local z axes, in normalised form (see the module docstring).

    Build one with :meth:`from_joints`; arm descriptions hold theirs as ``geometry.chain``.

    Attributes
    ----------
    base : ndarray, shape (4, 4)
        Frame 0 in the world (m).
    links : ndarray, shape (6, 4, 4)
        ``links[i]``: frame ``i+1`` seen from joint ``i+1``'s rotated frame (m).
    wrist_point : ndarray, shape (3,), m
        The wrist centre in frame 5: the point of axis 6 nearest to axis 5 (where the last
        three axes cross, for a spherical wrist). It lies on axis 6, so it is fixed in the
        flange frame too; where axes 5 and 6 are parallel it is frame 5's origin.
    """

    base: NDArray[np.float64]
    links: NDArray[np.float64]
    wrist_point: NDArray[np.float64]

    @classmethod
    def from_joints(
        cls, origins: NDArray[np.float64], axes: NDArray[np.float64], flange: NDArray[np.float64]
    ) -> JointChain:
        """The normalised chain of joints given as origin transforms and axes.

        Parameters
        ----------
        origins : ndarray, shape (6, 4, 4)
            ``origins[i]``: joint ``i+1``'s frame seen from joint ``i``'s rotated frame (from the
            world for joint 1), m.
        axes : ndarray, shape (6, 3)
            Unit axis of each joint in its own frame; the joint turns by the right-hand rule.
        flange : ndarray, shape (4, 4)
            The flange seen from joint 6's rotated frame, m.
        """
        Q = [transform(align_z_with(axis)) for axis in axes]
        base = origins[0] @ Q[0]
        links = np.empty((6, 4, 4))
        for i in range(6):
            after = origins[i + 1] @ Q[i + 1] if i < 5 else flange
            links[i] = Q[i].T @ after
        for array in (base, links):
            array.flags.writeable = False
        wrist = cls._wrist_point(links)
        wrist.flags.writeable = False
        return cls(base, links, wrist)

    @staticmethod
    def _wrist_point(links: NDArray[np.float64]) -> NDArray[np.float64]:
        # In frame 5, axis 6 is the z axis through the origin; axis 5 is frame 4's z axis, which
        # frame 5 sees through the inverse of links[4] (joint 5's turn keeps that line in place).
        to_frame5 = _inverse(links[4])
        point = _closest_point_on_first(np.zeros(3), np.array([0.0, 0.0, 1.0]), to_frame5[:3, 3], to_frame5[:3, 2])
        return np.zeros(3) if point is None else point

    def frames(self, joints: NDArray[np.float64]) -> NDArray[np.float64]:
        """World transforms of frames 0 to 6 at true joint angles (n, 6) rad; shape (n, 7, 4, 4)."""
        n = joints.shape[0]
        if n == 1:  # the env's reset: 2-D arrays and np.dot, whose dgemm call is matmul's (the same bits)
            return self._one_frames(joints[0])[None]
        # Joint-major (6, n, 1): the six links' matrices in a few whole-array operations, not six
        # rounds of them.
        c, s = np.cos(joints).T[:, :, None, None], np.sin(joints).T[:, :, None, None]
        L = self.links[:, None]  # (6, 1, 4, 4)
        T = np.empty((n, 7, 4, 4))
        T[:, 0] = self.base
        A = np.empty((6, n, 4, 4))
        # Rz(q) @ L written out: with a DH link these are the DH matrix's own products.
        turned_c, turned_s = c * L[:, :, :2], s * L[:, :, :2]  # both rows of L times cos and sin at once
        A[:, :, 0] = turned_c[:, :, 0] - turned_s[:, :, 1]
        A[:, :, 1] = turned_s[:, :, 0] + turned_c[:, :, 1]
        A[:, :, 2:] = L[:, :, 2:]
        for i in range(6):
            np.matmul(T[:, i], A[i], out=T[:, i + 1])
        return T

    @cached_property
    def _link_rows(self) -> NDArray[np.float64]:
        """The first two rows of each link, (6, 2, 4), contiguous: the rows ``Rz(q)`` turns."""
        return np.ascontiguousarray(self.links[:, :2])

    def _one_frames(self, angles: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`frames` of one row of true joint angles (6,) rad, the same operations: shape (7, 4, 4)."""
        c, s = np.cos(angles)[:, None, None], np.sin(angles)[:, None, None]
        turned_c, turned_s = c * self._link_rows, s * self._link_rows
        A = self.links.copy()
        A[:, 0] = turned_c[:, 0] - turned_s[:, 1]
        A[:, 1] = turned_s[:, 0] + turned_c[:, 1]
        T = np.empty((7, 4, 4))
        T[0] = self.base
        for i in range(6):
            np.dot(T[i], A[i], out=T[i + 1])
        return T

    def wrist_centres(self, frames: NDArray[np.float64]) -> NDArray[np.float64]:
        """The wrist centre (n, 3) m in the world, from :meth:`frames` output (n, 7, 4, 4)."""
        return frames[:, 5, :3, 3] + frames[:, 5, :3, :3] @ self.wrist_point

    @property
    def wrist_in_flange(self) -> NDArray[np.float64]:
        """The wrist centre in the flange frame, shape (3,), m (constant: it lies on axis 6)."""
        flange = self.links[5]  # at joint 6 = 0; the point is on the axis, so any angle gives it
        return flange[:3, :3].T @ (self.wrist_point - flange[:3, 3])

    def wrist_offset(self) -> float:
        """The largest distance (m) between two of the last three joint axes; 0 for a spherical wrist.

        Axes 4 and 5, and axes 5 and 6, keep their distance whatever the joints do; axes 4 and
        6 are measured at joint 5 angles 0.5 deg apart around the full turn. Distances below
        1e-12 m are rounding and count as 0.
        """
        z = np.array([0.0, 0.0, 1.0])
        origin = np.zeros(3)
        # Everything in frame 4, where axis 5 is the z axis through the origin.
        axis4 = _inverse(self.links[3])
        d45 = line_distance(axis4[:3, 3], axis4[:3, 2], origin, z)[0]
        angles = np.radians(np.arange(0.0, 360.0, 0.5))
        c, s = np.cos(angles), np.sin(angles)
        L = self.links[4]
        # Axis 6 in frame 4 at each joint 5 angle: Rz(angle) applied to links[4]'s origin and z axis.
        point6 = np.stack([c * L[0, 3] - s * L[1, 3], s * L[0, 3] + c * L[1, 3], np.full_like(c, L[2, 3])], axis=1)
        axis6 = np.stack([c * L[0, 2] - s * L[1, 2], s * L[0, 2] + c * L[1, 2], np.full_like(c, L[2, 2])], axis=1)
        d56 = line_distance(origin, z, point6[0], axis6[0])[0]
        d46 = line_distance(axis4[:3, 3], axis4[:3, 2], point6, axis6).max()
        worst = float(max(d45, d56, d46))
        return 0.0 if worst < _ROUNDING else worst

    def same_body(self, other: JointChain) -> bool:
        """True when both chains have the same fixed transforms (the same simulated body)."""
        return bool(np.array_equal(self.base, other.base) and np.array_equal(self.links, other.links))

    @property
    def lengths(self) -> NDArray[np.float64]:
        """Length (m) of each fixed translation: base, then the six links; shape (7,)."""
        return np.linalg.norm(np.concatenate([self.base[None, :3, 3], self.links[:, :3, 3]]), axis=1)
