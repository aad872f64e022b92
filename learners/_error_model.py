"""The error model of ``CalibratedIK``: a nominal chain with a small rigid error at every fixed transform.

A local product-of-exponentials error model: after the base, each of the first five links and
the tool, a rigid transform of three translations and a rotation vector, plus an encoder offset
per joint (48 parameters). It stays regular where DH is not (parallel consecutive axes) and
represents any nearby 6R chain exactly. Also here: the analytic pose Jacobian of the parameters,
the residuals, and the choice of the identifiable parameters.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import qr
from scipy.spatial.transform import Rotation

from ik_env import ArmGeometry, ChainGeometry, rotation_from_rotvec

__all__ = ["PARAMETER_NAMES", "ErrorModel", "hat", "identifiable", "residuals"]

_COMPONENTS = ("tx", "ty", "tz", "rx", "ry", "rz")
_ERROR_FRAMES = ("base", *(f"link[{i}]" for i in range(5)), "tool")
PARAMETER_NAMES: tuple[str, ...] = (
    *(f"joint_offset[{i}]" for i in range(6)),
    *(f"{frame}.{component}" for frame in _ERROR_FRAMES for component in _COMPONENTS),
)
"""The 48 error parameters, in the order of ``CalibratedIK.parameters_``: the six encoder offsets
(rad), then ``tx, ty, tz`` (m) and ``rx, ry, rz`` (a rotation vector, rad) of the error transform
of the base, after each of the first five links, and of the tool."""


def _preference() -> NDArray[np.float64]:
    """Weights (48,) by which the identifiability analysis prefers to keep a parameter (``CalibratedIK`` Notes)."""
    weights = []
    for name in PARAMETER_NAMES:
        frame, _, component = name.partition(".")
        if not component:  # an encoder offset
            weights.append(4.0)
        elif frame == "tool":
            weights.append(2.0)
        else:  # a turn or slide along the next joint's axis is that joint's to take
            weights.append(0.5 if component in ("tz", "rz") else 1.0)
    return np.array(weights)


_PREFERENCE = _preference()


def hat(v: NDArray) -> NDArray[np.float64]:
    """Cross-product matrices of vectors (..., 3), shape (..., 3, 3)."""
    zero = np.zeros(v.shape[:-1])
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)


def _left_jacobian(r: NDArray) -> NDArray[np.float64]:
    """SO(3) left Jacobian (3, 3) of a rotation vector (3,): ``Rot(r + d) = exp(J d) Rot(r)`` to first order."""
    angle = float(np.linalg.norm(r))
    K = hat(r)
    if angle < 1e-6:  # the series: the closed form's coefficients lose all digits near 0
        return np.eye(3) + K / 2.0 + K @ K / 6.0
    return np.eye(3) + (1.0 - np.cos(angle)) / angle**2 * K + (angle - np.sin(angle)) / angle**3 * (K @ K)


def _right_jacobian_inverse(phi: NDArray) -> NDArray[np.float64]:
    """Inverse SO(3) right Jacobians (n, 3, 3): ``log(exp(phi) exp(d)) = phi + J^-1 d`` to first order."""
    angle = np.linalg.norm(phi, axis=1)
    K = hat(phi)
    small = angle < 1e-6
    safe = np.where(small, 1.0, angle)
    sine = np.where(small, 1.0, np.sin(safe))
    coefficient = np.where(small, 1.0 / 12.0, 1.0 / safe**2 - (1.0 + np.cos(safe)) / (2.0 * safe * sine))
    return np.eye(3) + K / 2.0 + coefficient[:, None, None] * (K @ K)


def _rigid(translation: NDArray, rotvec: NDArray) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation_from_rotvec(rotvec)[0], translation
    return T


def _turn(theta: NDArray, link: NDArray) -> NDArray[np.float64]:
    """``Rz(theta) @ link`` for angles (n,) and one transform (4, 4), shape (n, 4, 4)."""
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    A = np.empty((len(theta), 4, 4))
    A[:, 0], A[:, 1], A[:, 2], A[:, 3] = c * link[0] - s * link[1], s * link[0] + c * link[1], link[2], link[3]
    return A


class ErrorModel:
    """The nominal chain with an error transform at each fixed transform and an offset per joint.

    ``T(q) = base E_b Rz(t_1) L_1 E_1 ... Rz(t_5) L_5 E_5 Rz(t_6) L_6 Tool E_t``, with ``t = q +
    theta_offset + joint offsets``, ``L_i`` the chain's links (:mod:`ik_env.chain`) and each ``E``
    the rigid transform ``x -> Rot(r) x + t`` of its six parameters (see :data:`PARAMETER_NAMES`).
    """

    def __init__(self, nominal: ArmGeometry) -> None:
        chain = nominal.chain
        tool = _rigid(nominal.tool_translation, nominal.tool_rotation)
        self.base = np.array(chain.base)
        self.links = np.array(chain.links)
        self.links[5] = self.links[5] @ tool  # the tool error follows the tool
        self.theta_offset = np.array(nominal.theta_offset)

    def fixed(self, p: NDArray) -> list[NDArray]:
        """The seven fixed transforms between the joints (4, 4): base, the five links, flange and tool."""
        errors = [_rigid(p[6 + 6 * k : 9 + 6 * k], p[9 + 6 * k : 12 + 6 * k]) for k in range(7)]
        return [self.base @ errors[0], *(self.links[i] @ errors[i + 1] for i in range(6))]

    def geometry(self, p: NDArray, nominal: ArmGeometry) -> ChainGeometry:
        """The model with parameters ``p`` as an arm description (so every ik_env tool takes it)."""
        fixed = self.fixed(p)
        return ChainGeometry(
            origins=np.stack(fixed[:6]),
            axes=np.tile([0.0, 0.0, 1.0], (6, 1)),
            flange=fixed[6],
            joint_limits=nominal.joint_limits,
            theta_offset=self.theta_offset + p[:6],
            name=f"{nominal.name}-calibrated",
            reference=nominal.reference,
        )

    def pose_jacobian(self, p: NDArray, q: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """Tool poses at joints q (n, 6) and their derivatives with respect to the 48 parameters.

        Returns
        -------
        position : ndarray, shape (n, 3), m
        rotation : ndarray, shape (n, 3, 3)
        jacobian : ndarray, shape (n, 6, 48)
            Rows: the position's derivative (m per unit), then the world angular velocity of the
            tool (rad per unit).
        """
        n = len(q)
        theta = q + self.theta_offset + p[:6]
        errors = [_rigid(p[6 + 6 * k : 9 + 6 * k], p[9 + 6 * k : 12 + 6 * k]) for k in range(7)]
        acting = [np.broadcast_to(self.base, (n, 4, 4))]  # the world frame each error acts in
        joints = []  # the world frame each joint turns about z of
        T = acting[0] @ errors[0]
        for i in range(6):
            joints.append(T)
            T = T @ _turn(theta[:, i], self.links[i])
            acting.append(T)
            T = T @ errors[i + 1]
        position, rotation = T[:, :3, 3], T[:, :3, :3]
        J = np.zeros((n, 6, 48))
        for i, W in enumerate(joints):
            axis = W[:, :3, 2]
            J[:, :3, i], J[:, 3:, i] = np.cross(axis, position - W[:, :3, 3]), axis
        for k, P in enumerate(acting):
            start = 6 + 6 * k
            t, r = p[start : start + 3], p[start + 3 : start + 6]
            J[:, :3, start : start + 3] = P[:, :3, :3]
            omega = P[:, :3, :3] @ _left_jacobian(r)  # (n, 3, 3): one angular velocity per column
            pivot = P[:, :3, 3] + P[:, :3, :3] @ t
            J[:, :3, start + 3 : start + 6] = np.cross(omega, (position - pivot)[:, :, None], axis=1)
            J[:, 3:, start + 3 : start + 6] = omega
        return position, rotation, J


def residuals(model: ErrorModel, p: NDArray, X: NDArray, q: NDArray, length_scale: float) -> tuple[NDArray, NDArray]:
    """Weighted residuals (6n,) of poses X (n, 12) at joints q, and their Jacobian (6n, 48).

    Position residual ``X_position - model`` (m), orientation residual ``length_scale *
    rotvec(R_measured R_model^T)`` (m), per sample.
    """
    position, rotation, J = model.pose_jacobian(p, q)
    measured = X[:, 3:].reshape(-1, 3, 3)
    phi = Rotation.from_matrix(measured @ np.swapaxes(rotation, 1, 2)).as_rotvec()
    residual = np.hstack([X[:, :3] - position, length_scale * phi])
    # R_model -> exp(w) R_model turns the error into R_err exp(-w): d phi = -J_r^-1(phi) w.
    jacobian = -np.concatenate([J[:, :3], length_scale * _right_jacobian_inverse(phi) @ J[:, 3:]], axis=1)
    return residual.ravel(), jacobian.reshape(-1, 48)


def identifiable(J: NDArray, rcond: float) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """The parameters to estimate, and the singular values of J (m, 48), columns already scaled.

    The rank is the number of singular values above ``rcond`` times the largest; that many
    parameters are chosen by subset selection (Golub, Klema & Stewart, "Rank degeneracy and least
    squares problems", 1976; Golub & Van Loan, "Matrix Computations", subset selection using the
    SVD): QR with column pivoting of the identifiable right singular vectors, weighted by
    :data:`_PREFERENCE`. It keeps the columns farthest from dependence, so
    the chosen ones represent the others with small coefficients: a choice among truly redundant
    columns (an encoder offset and the turn of the transform before the joint) follows the weights.
    """
    _, singular, Vt = np.linalg.svd(J, full_matrices=False)
    rank = int(np.sum(singular > rcond * singular[0]))
    _, _, pivots = qr(Vt[:rank] * _PREFERENCE, mode="economic", pivoting=True)
    return np.sort(pivots[:rank]), singular
