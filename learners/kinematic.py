"""Structure-aware learners: the kinematic basis, and inverse functions through forward models.

Every entry of the pose of a serial chain of revolute joints is a multilinear polynomial in
(cos q_i, sin q_i): for a 3-joint sub-chain, 27 coefficients per output, whatever the link
lengths, twists, encoder offsets or tool. ``KinematicBasis`` followed by a linear least-squares
fit identifies such a forward function exactly from a few dozen noise-free samples;
``InverseByForward`` inverts any forward regressor numerically, as the PSOM does its manifold.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares
from scipy.spatial import cKDTree
from sklearn.base import BaseEstimator, RegressorMixin, TransformerMixin, clone
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.utils.validation import check_is_fitted, validate_data

from ik_env import trig_basis, trig_basis_jacobian
from learners._least_squares import levenberg_marquardt

__all__ = ["InverseByForward", "KinematicBasis", "forward_jacobian"]


class KinematicBasis(TransformerMixin, BaseEstimator):
    """Joint angles (n, m) rad -> the tensor-product basis of {1, cos q_i, sin q_i}, (n, 3**m).

    Parameters
    ----------
    degree : int
        Harmonics per joint; ``degree`` > 1 adds {cos kq, sin kq} up to k = degree,
        ((2 degree + 1)**m columns) for robots whose kinematics leave the exact class (flexible
        links, couplings).
    """

    def __init__(self, degree: int = 1):
        self.degree = degree

    def fit(self, X: ArrayLike, y: ArrayLike | None = None) -> KinematicBasis:
        """Record the number of joints."""
        validate_data(self, X, dtype=np.float64)
        trig_basis(np.zeros((1, self.n_features_in_)), self.degree)  # validates degree
        return self

    def transform(self, X: ArrayLike) -> NDArray[np.float64]:
        """The basis, shape (n, (2 degree + 1)**m)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return trig_basis(X, self.degree)

    def jacobian(self, X: ArrayLike) -> NDArray[np.float64]:
        """d basis / d joints, shape (n, (2 degree + 1)**m, m)."""
        check_is_fitted(self)
        return trig_basis_jacobian(np.asarray(X, dtype=np.float64), self.degree)


def forward_jacobian(estimator: Any) -> Any:
    """A function returning d estimator.predict / d X (n, d_out, d_in), or None if none is known.

    Known: estimators with a ``jacobian(X)`` method (a forward PSOM, ...), and pipelines of a
    ``KinematicBasis`` and a linear model with ``coef_`` (``LinearRegression``, ``Ridge``).
    """
    if isinstance(estimator, Pipeline) and len(estimator.steps) == 2:
        basis, linear = estimator.steps[0][1], estimator.steps[1][1]
        if isinstance(basis, KinematicBasis) and hasattr(linear, "coef_"):
            coef = np.atleast_2d(linear.coef_)
            return lambda X: np.einsum("dk,nkm->ndm", coef, basis.jacobian(X))
    if callable(getattr(estimator, "jacobian", None)):
        return estimator.jacobian
    return None


class InverseByForward(RegressorMixin, BaseEstimator):
    """A regressor for an inverse function, through a forward model of it.

    ``fit(X, y)`` fits a clone of ``forward_estimator`` on y -> X; ``predict(X)`` solves
    argmin_y |f(y) - x|^2 for each query: Levenberg-Marquardt vectorised over the batch, with
    the analytic Jacobian where the forward estimator provides one (``forward_jacobian``) and
    central finite differences otherwise, started at the y of the nearest training sample and
    restarted from other near ones, with y apart from the starts before, until the residual is
    at the forward model's noise level; a query still above it gets a last try with
    ``scipy.optimize.least_squares``. The answer stays inside the box of the training y (widened
    by ``margin``) unless ``bounded=False``.

    Parameters
    ----------
    forward_estimator : regressor, default ``make_pipeline(KinematicBasis(), LinearRegression())``
    n_starts : int
        Starts per query, from the nearest training samples.
    bounded : bool
        Keep answers in the training box of y, widened by ``margin`` of its width on each side
        (random samples fall short of their workspace's edges by a few percent).
    margin : float
    max_iter : int
        Iterations per start.
    tol : float
        Stop when the step (units of y) is below this.

    Attributes
    ----------
    forward_ : the fitted forward model, y -> X
    noise_level_ : float
        RMS norm of the forward model's residuals on its training data: a search whose
        residual is within 3x this (or 1e-9 of the scale of X) has found the answer.
    """

    def __init__(self, forward_estimator=None, *, n_starts=8, bounded=True, margin=0.25, max_iter=50, tol=1e-12):
        self.forward_estimator = forward_estimator
        self.n_starts = n_starts
        self.bounded = bounded
        self.margin = margin
        self.max_iter = max_iter
        self.tol = tol

    def fit(self, X: ArrayLike, y: ArrayLike) -> InverseByForward:
        """Fit the forward model y -> X on the samples (X (n, d_in), y (n, d_out))."""
        forward = self.forward_estimator
        if forward is None:
            forward = make_pipeline(KinematicBasis(), LinearRegression())
        missing = [m for m in ("fit", "predict") if not callable(getattr(forward, m, None))]
        if missing:
            raise TypeError(f"forward_estimator must have fit and predict; {type(forward).__name__} lacks {missing}")
        if isinstance(self.n_starts, bool) or not isinstance(self.n_starts, int | np.integer) or self.n_starts < 1:
            raise ValueError(f"n_starts must be an int >= 1, got {self.n_starts!r}")
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        Y = y.reshape(len(y), -1)
        self._single_output = y.ndim == 1
        self.forward_ = clone(forward) if hasattr(forward, "get_params") else forward
        self.forward_.fit(Y, X)
        self._jacobian = forward_jacobian(self.forward_)
        self._X, self._Y = X, Y
        self._tree = cKDTree(X)
        width = np.ptp(Y, axis=0)
        self.low_, self.high_ = Y.min(axis=0) - self.margin * width, Y.max(axis=0) + self.margin * width
        if not self.bounded:
            self.low_, self.high_ = np.full(Y.shape[1], -np.inf), np.full(Y.shape[1], np.inf)
        residual = X - self._forward(Y)
        self.noise_level_ = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
        self._enough = max(3.0 * self.noise_level_, 1e-9 * float(np.max(np.ptp(X, axis=0)) or 1.0))
        self._step = 1e-6 * np.maximum(np.ptp(Y, axis=0), 1e-3)
        return self

    def _forward(self, Y: NDArray) -> NDArray:
        return np.asarray(self.forward_.predict(Y), dtype=np.float64).reshape(len(Y), -1)

    def _model(self, Y: NDArray) -> tuple[NDArray, NDArray]:
        values = self._forward(Y)
        if self._jacobian is not None:
            return values, self._jacobian(Y)
        columns = []
        for j, h in enumerate(self._step):
            shift = np.zeros(Y.shape[1])
            shift[j] = h
            columns.append((self._forward(Y + shift) - self._forward(Y - shift)) / (2 * h))
        return values, np.stack(columns, axis=2)

    def _starts(self, X: NDArray) -> NDArray:
        """Training rows to start from, per query (n, n_starts): the nearest in X, then the next
        nearest whose y lies a tenth of the training box away from every start before, since a
        multivalued inverse puts its other solutions' basins next to each other in X."""
        pool = min(8 * self.n_starts, len(self._Y))
        _, candidates = self._tree.query(X, k=pool)
        candidates = candidates.reshape(len(X), pool)
        k = min(self.n_starts, pool)
        chosen = np.repeat(candidates[:, :1], k, axis=1)
        count = np.ones(len(X), dtype=int)
        apart = 0.1 * np.linalg.norm(np.ptp(self._Y, axis=0))
        for c in range(1, pool):
            y = self._Y[candidates[:, c]]
            far = np.ones(len(X), dtype=bool)
            for j in range(k):
                far &= (np.linalg.norm(y - self._Y[chosen[:, j]], axis=1) >= apart) | (j >= count)
            take = far & (count < k)
            chosen[take, count[take]] = candidates[take, c]
            count[take] += 1
        return chosen

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """y for each query x (n, d_in): the solution of f(y) = x nearest the training data."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        nearest = self._starts(X)
        k = nearest.shape[1]
        best = self._Y[nearest[:, 0]].copy()
        best_cost = np.full(len(X), np.inf)
        pending = np.arange(len(X))
        for attempt in range(k):
            y, cost = levenberg_marquardt(
                self._model,
                X[pending],
                self._Y[nearest[pending, attempt]],
                self.low_,
                self.high_,
                max_iter=self.max_iter,
                tol=self.tol,
            )
            better = cost < best_cost[pending]
            best[pending[better]], best_cost[pending[better]] = y[better], cost[better]
            pending = pending[np.sqrt(best_cost[pending]) > self._enough]
            if not len(pending):
                break
        for row in pending:  # the few left: one problem at a time, scipy's trust region
            solution = least_squares(
                lambda v, x=X[row]: self._forward(v[None])[0] - x,
                np.clip(best[row], self.low_, self.high_),
                jac=(lambda v: self._jacobian(v[None])[0]) if self._jacobian is not None else "2-point",
                bounds=(self.low_, self.high_),
                xtol=1e-15,
                ftol=1e-15,
                gtol=1e-15,
            )
            if 2 * solution.cost < best_cost[row]:
                best[row], best_cost[row] = solution.x, 2 * solution.cost
        return best[:, 0] if self._single_output else best
