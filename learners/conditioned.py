"""Conditions: inputs of a forward model that its inverse takes as given, such as the payload.

The payload-aware decomposition's tau maps (X*, w) -> theta: its forward model maps (theta, w) -> X*,
and the inverse searches theta with the payload w held at the query's (``InverseByForward(conditions=1)``).
:class:`ConditionedBasis` is the kinematic basis of the joints times [1, c_1, ..., c_k]: a joint
compliance deflects the joints by -C tau(q, w), the gravity torque tau linear in the payload w, so to
first order the cross-point is f(theta) + w g(theta), f and g in the kinematic basis (the compliance
terms of g closer in its second harmonics, ``degree=2``).
"""

from __future__ import annotations

from collections.abc import Callable
from numbers import Integral
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.linear_model import LinearRegression, Ridge
from sklearn.pipeline import Pipeline
from sklearn.utils.validation import check_is_fitted, validate_data

from ik_env import trig_basis, trig_basis_jacobian
from learners._basis_model import BasisModel
from learners._search import NumericInterval, validated_rows

__all__ = ["ConditionedBasis", "bound_model", "held_at"]

Function = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""A forward model or its Jacobian as a function of the inputs (n, d)."""


class ConditionedBasis(TransformerMixin, BaseEstimator):
    """Joints and conditions (n, m + k) -> the kinematic basis of the joints times [1, c_1, ..., c_k].

    The columns are the basis of the m joints (rad; ``KinematicBasis``), then that basis times the
    first condition, ..., times the k-th: (k + 1) (2 degree + 1)**m columns. A linear map of it is,
    at fixed conditions, a linear map of the kinematic basis (:func:`bound_model`).

    Parameters
    ----------
    degree : int >= 1
        Harmonics per joint (``KinematicBasis``).
    conditions : int >= 1
        The last columns of the input that are conditions (a payload in kg), not joints.
    """

    _parameter_constraints: ClassVar[dict[str, list]] = {
        "degree": [NumericInterval(Integral, 1, None, closed="left")],
        "conditions": [NumericInterval(Integral, 1, None, closed="left")],
    }

    def __init__(self, degree: int = 1, conditions: int = 1) -> None:
        self.degree = degree
        self.conditions = conditions

    def fit(self, X: ArrayLike, y: ArrayLike | None = None) -> ConditionedBasis:
        """Record the number of columns; at least one joint besides the conditions."""
        self._validate_params()
        X = validate_data(self, X, dtype=np.float64)
        if X.shape[1] <= self.conditions:
            raise ValueError(
                f"X must have joints besides its {self.conditions} condition column(s), got {X.shape[1]} column(s)"
            )
        return self

    def _split(self, X: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if not hasattr(self, "n_features_in_"):
            check_is_fitted(self)
        X = validated_rows(self, X)
        return X[:, : -self.conditions], X[:, -self.conditions :]

    def transform(self, X: ArrayLike) -> NDArray[np.float64]:
        """The basis, shape (n, (k + 1) (2 degree + 1)**m)."""
        q, c = self._split(X)
        basis = trig_basis(q, self.degree)
        return np.hstack([basis, *(basis * c[:, [j]] for j in range(c.shape[1]))])

    def jacobian(self, X: ArrayLike) -> NDArray[np.float64]:
        """d basis / d X, shape (n, (k + 1) (2 degree + 1)**m, m + k): joints, then conditions."""
        q, c = self._split(X)
        n, m = q.shape
        basis, slope = trig_basis(q, self.degree), trig_basis_jacobian(q, self.degree)
        size, k = basis.shape[1], c.shape[1]
        out = np.zeros((n, (k + 1) * size, m + k))
        out[:, :size, :m] = slope
        for j in range(k):
            block = slice((j + 1) * size, (j + 2) * size)
            out[:, block, :m] = slope * c[:, j, None, None]
            out[:, block, m + j] = basis
        return out


class _Fixed:
    """A linear map's ``coef_`` and ``intercept_`` at fixed conditions, as ``BasisModel`` reads them."""

    def __init__(self, coef: NDArray[np.float64], intercept: NDArray[np.float64]) -> None:
        self.coef_, self.intercept_ = coef, intercept


def bound_model(forward: Any, condition: NDArray[np.float64]) -> BasisModel | None:
    """f(y) and df/dy at fixed ``condition`` (k,) of a ``ConditionedBasis`` + linear pipeline, else None.

    Parameters
    ----------
    forward : fitted estimator
        The forward model of an ``InverseByForward(conditions=k)``: (y, c) -> x.
    condition : ndarray, shape (k,)

    Returns
    -------
    BasisModel or None
        The kinematic basis of y with the coefficients summed over the condition blocks,
        coef_0 + sum_j c_j coef_j: the same numbers as the pipeline's ``predict`` (to rounding).
    """
    if not (isinstance(forward, Pipeline) and len(forward.steps) == 2):
        return None
    basis, linear = forward.steps[0][1], forward.steps[1][1]
    if not isinstance(basis, ConditionedBasis) or type(linear) not in (LinearRegression, Ridge):
        return None
    k = int(basis.conditions)
    coef = np.atleast_2d(linear.coef_)
    blocks = coef.reshape(len(coef), k + 1, -1)
    fixed = blocks[:, 0] + np.einsum("j,djb->db", np.asarray(condition, dtype=np.float64), blocks[:, 1:])
    joints = int(basis.n_features_in_) - k
    return BasisModel(forward, int(basis.degree), joints, _Fixed(fixed, np.atleast_1d(linear.intercept_)))


def held_at(
    condition: NDArray[np.float64], forward: Function, jacobian: Function | None, joints: int
) -> tuple[Function, Function | None]:
    """A forward model of (y, c) and its Jacobian (or None) as functions of y alone, c held at ``condition`` (k,).

    The Jacobian keeps the first ``joints`` columns: the conditions are not solved for.
    """

    def held(Y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.hstack([Y, np.broadcast_to(condition, (len(Y), len(condition)))])

    def held_jacobian(Y: NDArray[np.float64]) -> NDArray[np.float64]:
        return jacobian(held(Y))[..., :joints]

    return (lambda Y: forward(held(Y))), (None if jacobian is None else held_jacobian)
