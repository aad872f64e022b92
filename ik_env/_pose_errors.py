"""Position and geodesic orientation errors of pose arrays: batched, and one pair on Python floats.

:class:`ik_env.IKTask` scores every step of the env, a single pair of (12,) poses each time; the
batched form's dozen numpy calls cost more than the arithmetic. Both forms here do the same IEEE
operations in the same order (products, then sums left to right, no matrix product whose BLAS
kernel may fuse them), so a pair scored alone gives the batch's numbers bit for bit: the env's
step reward is the one HER recomputes from a batch of stored goals.

The orientation error is the angle of ``R1^T R2``, ``atan2(|vee(M - M^T)| / 2, (trace(M) - 1) / 2)``,
as :func:`ik_env.geodesic_angle` computes it (accurate for small angles, where ``arccos`` of the
trace loses half the digits); its ``arctan2`` is numpy's on arrays in both forms, since numpy's
vectorised ``arctan2`` and ``math.atan2`` may differ in the last bit.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["one_pose_errors", "pose_errors"]

# The columns of the products summed into M_ij = sum_k A_ki B_kj for the vee of M - M^T:
# (i, j) = (2, 1), (0, 2), (1, 0) for its first terms, (1, 2), (2, 0), (0, 1) for those subtracted.
_FIRST_I, _FIRST_J = [2, 0, 1], [1, 2, 0]


def pose_errors(achieved: NDArray[np.float64], desired: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Position error (m) and orientation error (rad) of pose arrays of one shape (..., 12).

    Parameters
    ----------
    achieved, desired : ndarray of float64, shape (..., 12)
        Position (m), then the rotation row-major; the same shape.

    Returns
    -------
    position_error, orientation_error : ndarray, shape (...)
    """
    shape = achieved.shape[:-1]
    a, d = achieved.reshape(-1, 12), desired.reshape(-1, 12)
    step = a[:, :3] - d[:, :3]
    squares = step * step
    position = np.sqrt((squares[:, 0] + squares[:, 1]) + squares[:, 2])
    A, B = a[:, 3:].reshape(-1, 3, 3), d[:, 3:].reshape(-1, 3, 3)
    products = A * B  # products[:, k, i] = A_ki B_ki: M's diagonal summed over k
    diagonal = (products[:, 0] + products[:, 1]) + products[:, 2]
    trace = (diagonal[:, 0] + diagonal[:, 1]) + diagonal[:, 2]
    first = A[:, :, _FIRST_I] * B[:, :, _FIRST_J]
    second = A[:, :, _FIRST_J] * B[:, :, _FIRST_I]
    vee = ((first[:, 0] + first[:, 1]) + first[:, 2]) - ((second[:, 0] + second[:, 1]) + second[:, 2])
    vee = vee * vee
    sine = 0.5 * np.sqrt((vee[:, 0] + vee[:, 1]) + vee[:, 2])
    orientation = np.arctan2(sine, 0.5 * (trace - 1.0))
    return position.reshape(shape), orientation.reshape(shape)


def one_pose_errors(achieved: list[float], desired: list[float]) -> tuple[float, float]:
    """:func:`pose_errors` of one pair of poses given as 12 Python floats each, the same numbers.

    Parameters
    ----------
    achieved, desired : list of float, length 12
        Position (m), then the rotation row-major.

    Returns
    -------
    position_error : float, m
    orientation_error : float, rad
    """
    dx, dy, dz = achieved[0] - desired[0], achieved[1] - desired[1], achieved[2] - desired[2]
    position = math.sqrt((dx * dx + dy * dy) + dz * dz)
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = achieved[3:]
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = desired[3:]
    trace = ((a00 * b00 + a10 * b10) + a20 * b20 + ((a01 * b01 + a11 * b11) + a21 * b21)) + (
        (a02 * b02 + a12 * b12) + a22 * b22
    )
    x = ((a02 * b01 + a12 * b11) + a22 * b21) - ((a01 * b02 + a11 * b12) + a21 * b22)
    y = ((a00 * b02 + a10 * b12) + a20 * b22) - ((a02 * b00 + a12 * b10) + a22 * b20)
    z = ((a01 * b00 + a11 * b10) + a21 * b20) - ((a00 * b01 + a10 * b11) + a20 * b21)
    sine = 0.5 * math.sqrt((x * x + y * y) + z * z)
    orientation = np.arctan2(np.array((sine,)), np.array((0.5 * (trace - 1.0),)))[0]
    return position, float(orientation)
