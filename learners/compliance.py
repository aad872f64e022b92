"""Joint compliance under gravity as a model linear in lumped parameters: the elasto-geometric terms.

A joint of compliance ``k_i`` (rad/(N m)) deflects by ``-k_i tau_i(q)`` under the static gravity
torque ``tau_i`` of the bodies beyond it and of the payload. That torque is linear in each body's
mass ``m_j`` and first mass moment ``m_j c_j`` (its centre of mass ``c_j`` in its own frame):

    tau_i = sum_{j >= i} z_i . ((m_j o_j + R_j (m_j c_j) - m_j o_i) x g) + m_p z_i . ((p - o_i) x g),

with ``o_i``, ``z_i`` joint i's origin and axis, ``(R_j, o_j)`` body j's frame and ``p`` the tool
point carrying the payload ``m_p``, all in the world at q. To first order the tool pose moves by
``sum_i J_i(q) (-k_i tau_i)``, ``J_i`` joint i's column of the geometric Jacobian. The products
``k_i m_j`` and ``k_i m_j c_j`` (84 of them) and ``k_i`` (the payload's, 6) are unknown but enter
linearly: each is one column of pose displacements here, to be identified by least squares with
the geometry (``learners.AdaptiveIK``), masses unknown as for a real arm. Gravity along -z of the
world unless told otherwise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env import ArmGeometry, forward_kinematics, frames

__all__ = ["GRAVITY", "compliance_columns"]

GRAVITY = np.array([0.0, 0.0, -9.81])
"""m/s^2: gravity in the world frame of the simulated arms (base upright)."""


def compliance_columns(
    geometry: ArmGeometry,
    joints: ArrayLike,
    payload: ArrayLike | None = None,
    gravity: ArrayLike = GRAVITY,
) -> NDArray[np.float64]:
    """Tool pose displacements of each lumped compliance term, shape (n, 6, 90).

    Parameters
    ----------
    geometry : ArmGeometry
        The arm model the deflections act on (the calibrated one).
    joints : array-like, shape (n, 6), rad
        Commanded joints.
    payload : array-like, shape (n,), kg, optional
        The payload at the tool point per sample; None: no payload (its six columns are zero).
    gravity : array-like, shape (3,), m/s^2
        Gravity in the world frame.

    Returns
    -------
    ndarray, shape (n, 6, 90)
        Rows: position displacement (m per unit of the term), then the tool's rotation (rad).
        Columns: for each joint i and each body j >= i, the body's mass then its three mass
        moments (84), then the payload's column of each joint (6). A unit coefficient is
        ``k_i`` times the mass (kg) or moment (kg m) of that term.
    """
    q = np.atleast_2d(np.asarray(joints, dtype=np.float64))
    n = len(q)
    g = np.asarray(gravity, dtype=np.float64)
    T = frames(geometry, q)  # (n, 7, 4, 4): joint i+1 turns about z of T[:, i]; body j rides on T[:, j]
    tool = forward_kinematics(geometry, q).position
    m = np.zeros(n) if payload is None else np.broadcast_to(np.asarray(payload, dtype=np.float64), (n,))
    axis, origin = T[:, :6, :3, 2], T[:, :6, :3, 3]  # joint i's, (n, 6, 3)
    jacobian = np.concatenate([np.cross(axis, tool[:, None] - origin), axis], axis=2)  # (n, joint, 6)
    # Joint i's torque of a force g at lever L is z_i . (L x g) = L . (g x z_i): one dot per lever.
    lever_weight = np.cross(g, axis)  # (n, joint, 3)
    at_origin = np.einsum("nik,nik->ni", origin, lever_weight)
    body_origin = np.einsum("njk,nik->nij", T[:, 1:, :3, 3], lever_weight) - at_origin[:, :, None]
    body_moment = np.einsum("njlk,nil->nijk", T[:, 1:, :3, :3], lever_weight)  # (n, joint, body, 3)
    per_body = np.concatenate([body_origin[..., None], body_moment], axis=3)  # (n, joint i, body j, 4)
    joint, body = np.triu_indices(6)  # body j rides on frame j + 1 >= i + 1: the pairs j >= i, i first
    torques = per_body[:, joint, body].reshape(n, -1)  # (n, 84): per pair, mass then the 3 moments
    payload_torque = m[:, None] * (np.einsum("nk,nik->ni", tool, lever_weight) - at_origin)  # (n, joint)
    columns = np.concatenate(
        [jacobian[:, np.repeat(joint, 4)] * torques[..., None], jacobian * payload_torque[..., None]], axis=1
    )
    # Deflections are -k tau: the sign goes with the columns, so coefficients are k times masses.
    return -np.swapaxes(columns, 1, 2)
