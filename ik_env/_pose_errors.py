"""Position and geodesic orientation errors of pose arrays: batched, and one pair on Python floats.

:class:`ik_env.IKTask` scores every step of the env, a single pair of (12,) poses each time; the
batched form's dozen numpy calls cost more than the arithmetic. Both forms here do the same IEEE
operations in the same order (products, then sums left to right, no matrix product whose BLAS
kernel may fuse them), so a pair scored alone gives the batch's numbers bit for bit: the env's
step reward is the one HER recomputes from a batch of stored goals.

The orientation error is the angle of ``R1^T R2``, ``atan2(|vee(M - M^T)| / 2, (trace(M) - 1) / 2)``,
as :func:`ik_env.geodesic_angle` computes it (accurate for small angles, where ``arccos`` of the
trace loses half the digits); its ``arctan2`` is numpy's on arrays in both forms, since numpy's
vectorised ``arctan2`` and ``math.atan2`` may differ in the last bit. Against
:func:`ik_env.geodesic_angle`, whose matrix product is BLAS's, the angles agree to rounding (1e-16 rad
class; tested to 1e-12), and the position error is ``np.linalg.norm``'s to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["one_pose_errors", "pose_errors"]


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
    # Column-major (12, n): each entry below is one contiguous vector, named as in one_pose_errors
    # (a_ki: row k, column i of the achieved rotation), and the sums are one_pose_errors' own.
    a, d = achieved.reshape(-1, 12).T.copy(), desired.reshape(-1, 12).T.copy()
    dx, dy, dz = a[0] - d[0], a[1] - d[1], a[2] - d[2]
    position = np.sqrt((dx * dx + dy * dy) + dz * dz)
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = a[3:]
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = d[3:]
    trace = ((a00 * b00 + a10 * b10) + a20 * b20 + ((a01 * b01 + a11 * b11) + a21 * b21)) + (
        (a02 * b02 + a12 * b12) + a22 * b22
    )
    x = ((a02 * b01 + a12 * b11) + a22 * b21) - ((a01 * b02 + a11 * b12) + a21 * b22)
    y = ((a00 * b02 + a10 * b12) + a20 * b22) - ((a02 * b00 + a12 * b10) + a22 * b20)
    z = ((a01 * b00 + a11 * b10) + a21 * b20) - ((a00 * b01 + a10 * b11) + a20 * b21)
    sine = 0.5 * np.sqrt((x * x + y * y) + z * z)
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
