"""The fitted kinematic basis and its linear map as plain functions, for ``InverseByForward``'s searches.

``learners.kinematic`` and ``learners.conditioned`` evaluate a forward model ``coef @ basis(y) +
intercept`` and its Jacobian in one call (:class:`BasisModel`), without the pipeline's dispatch.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.pipeline import Pipeline

__all__ = ["BasisModel", "LinearBasisJacobian"]


class LinearBasisJacobian:
    """d/dX of a fitted basis (``KinematicBasis``, ``ConditionedBasis``) and linear map: coef times d basis / d X.

    A class rather than a closure so that a fitted ``InverseByForward`` holding it pickles.
    """

    def __init__(self, basis: Any, coef: NDArray[np.float64]) -> None:
        self.basis = basis
        self.coef = coef

    def __call__(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.einsum("dk,nkm->ndm", self.coef, self.basis.jacobian(X))


class BasisModel:
    """f(y) and df/dy together of a fitted ``KinematicBasis`` + linear pipeline, for the searches.

    The tensor product of the per-joint factors {1, cos, sin, ...} is formed once per call for
    f and once for each joint with that joint's factors differentiated: m + 1 products of m
    factors, one matrix product with the coefficients; the same numbers as ``trig_basis`` and
    ``trig_basis_jacobian`` (to the rounding of the matrix product), in a fraction of the calls.
    """

    pipeline: Pipeline
    harmonics: NDArray[np.float64]
    width: int
    linear: Any
    joint: NDArray[np.int_]
    derived: NDArray[np.int_]

    def __init__(self, pipeline: Pipeline, degree: int, joints: int, linear: Any) -> None:
        self.pipeline = pipeline
        self.harmonics = np.arange(1, degree + 1, dtype=np.float64)
        self.width = 2 * degree + 1
        self.linear = linear  # its coefficients are read at each call: an update in place is seen
        # Row 0 takes every joint's values, row 1 + mu joint mu's derivatives: index (m + 1, m).
        self.joint = np.broadcast_to(np.arange(joints), (joints + 1, joints))
        self.derived = np.vstack([np.zeros(joints, dtype=int), np.eye(joints, dtype=int)])

    def __call__(self, Y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n, m = Y.shape
        angle = Y[:, :, None] * self.harmonics
        cos, sin = np.cos(angle), np.sin(angle)
        factors = np.empty((n, m, 2, self.width))
        factors[:, :, 0, 0], factors[:, :, 1, 0] = 1.0, 0.0
        factors[:, :, 0, 1::2], factors[:, :, 0, 2::2] = cos, sin
        factors[:, :, 1, 1::2], factors[:, :, 1, 2::2] = -self.harmonics * sin, self.harmonics * cos
        rows = factors[:, self.joint, self.derived]  # (n, m + 1, m, width)
        product = rows[:, :, 0]
        for j in range(1, m):
            product = (product[..., :, None] * rows[:, :, j, None, :]).reshape(n, m + 1, -1)
        out = product @ np.atleast_2d(self.linear.coef_).T  # (n, m + 1, d)
        return out[:, 0] + self.linear.intercept_, np.swapaxes(out[:, 1:], 1, 2)
