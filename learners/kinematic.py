"""Structure-aware learners: the kinematic basis, and inverse functions through forward models.

Every entry of the pose of a serial chain of revolute joints is a multilinear polynomial in (cos q_i, sin q_i): for
a 3-joint sub-chain, 27 coefficients per output, whatever the link lengths, twists, encoder offsets or tool.
``KinematicBasis`` followed by a linear least-squares fit identifies such a forward function exactly from a few
dozen noise-free samples; ``InverseByForward`` inverts any forward regressor numerically (as a PSOM its manifold).
"""

from __future__ import annotations

from collections.abc import Callable
from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares
from scipy.spatial import cKDTree
from sklearn.base import BaseEstimator, RegressorMixin, TransformerMixin
from sklearn.linear_model import LinearRegression, Ridge
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.utils import Tags
from sklearn.utils._param_validation import HasMethods
from sklearn.utils.validation import check_is_fitted, validate_data

from decomposition import clone_regressor
from decomposition.validation import check_hint, unchanged_on_failure
from ik_env import trig_basis, trig_basis_jacobian
from learners._basis_model import BasisModel, LinearBasisJacobian
from learners._compiled_search import search_arrays
from learners._search import NumericInterval, multi_start_search, validated_rows
from learners.conditioned import ConditionedBasis, bound_model, held_at

__all__ = ["InverseByForward", "KinematicBasis", "forward_jacobian"]

# A search has found the answer when its residual is within _FOUND times the forward model's RMS
# training residual (a query's own error, the upstream components' or the sensor's, adds to the
# model's), or within _FOUND_FLOOR of the scale of X. Measured on paper-psom from 64 noise-free
# movements (PyBullet's float32 poses): phi_0's searches that found the answer ended 0.3 to 25
# times the training residual (1e-8 to 1e-6), those in another minimum at 1e-4 and above, so the
# floor spares the found ones a restart. A multiple of the training residual large enough to do
# that (30) accepted other minima under sensor noise (0.1 mm: a residual of 3 mm): the exact
# experiment's noisy means rose by 5-120% with maxima up to 20 mm, so the multiple stays 3.
_FOUND = 3.0
_FOUND_FLOOR = 1e-6


class KinematicBasis(TransformerMixin, BaseEstimator):
    """Joint angles (n, m) rad -> the tensor-product basis of {1, cos q_i, sin q_i}, (n, 3**m).

    Parameters
    ----------
    degree : int >= 1
        Harmonics per joint; ``degree`` > 1 adds {cos kq, sin kq} up to k = degree,
        ((2 degree + 1)**m columns) for robots whose kinematics leave the exact class (flexible
        links, couplings). ``fit`` raises ``InvalidParameterError`` (a ``ValueError``) for
        anything else.
    """

    _parameter_constraints: ClassVar[dict[str, list]] = {"degree": [NumericInterval(Integral, 1, None, closed="left")]}

    def __init__(self, degree: int = 1) -> None:
        self.degree = degree

    def fit(self, X: ArrayLike, y: ArrayLike | None = None) -> KinematicBasis:
        """Record the number of joints."""
        self._validate_params()
        validate_data(self, X, dtype=np.float64)
        return self

    def transform(self, X: ArrayLike) -> NDArray[np.float64]:
        """The basis, shape (n, (2 degree + 1)**m)."""
        if not hasattr(self, "n_features_in_"):
            check_is_fitted(self)  # raises; asked only then, as it costs 50 us a call
        return trig_basis(validated_rows(self, X), self.degree)

    def jacobian(self, X: ArrayLike) -> NDArray[np.float64]:
        """d basis / d joints, shape (n, (2 degree + 1)**m, m)."""
        check_is_fitted(self)
        return trig_basis_jacobian(np.asarray(X, dtype=np.float64), self.degree)


def _modelled(forward: Any) -> Any:
    """The model that answers for a fitted forward estimator: a ``decomposition.Residual``'s folded
    linear model where it has one (the nominal arm in the basis's coefficients), else the estimator."""
    folded = getattr(forward, "folded_", None)
    return forward if folded is None else folded


def _basis_model(estimator: Any) -> BasisModel | None:
    """The joint f and df/dy of a ``KinematicBasis`` + ``LinearRegression``/``Ridge`` pipeline, else None."""
    if isinstance(estimator, Pipeline) and len(estimator.steps) == 2:
        basis, linear = estimator.steps[0][1], estimator.steps[1][1]
        if isinstance(basis, KinematicBasis) and type(linear) in (LinearRegression, Ridge):
            return BasisModel(estimator, int(basis.degree), int(basis.n_features_in_), linear)
    return None


def forward_jacobian(estimator: Any) -> Callable[[NDArray[np.float64]], NDArray[np.float64]] | None:
    """A picklable function returning d estimator.predict / d X (n, d_out, d_in), or None if none is known.

    Known: estimators with a ``jacobian(X)`` method (a forward PSOM, ...), and pipelines of a
    ``KinematicBasis`` and a linear model with ``coef_`` (``LinearRegression``, ``Ridge``).
    """
    if isinstance(estimator, Pipeline) and len(estimator.steps) == 2:
        basis, linear = estimator.steps[0][1], estimator.steps[1][1]
        if isinstance(basis, KinematicBasis | ConditionedBasis) and hasattr(linear, "coef_"):
            return LinearBasisJacobian(basis, np.atleast_2d(linear.coef_))
    if callable(getattr(estimator, "jacobian", None)):
        return estimator.jacobian
    return None


def _differenced(
    forward: Callable, jacobian: Callable | None, step: NDArray[np.float64], Y: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """f(Y) and df/dY (n, d, m): the Jacobian given, else by central differences of ``step`` (m,)."""
    values = forward(Y)
    if jacobian is not None:
        return values, jacobian(Y)
    columns = []
    for j, h in enumerate(step):
        shift = np.zeros(Y.shape[1])
        shift[j] = h
        columns.append((forward(Y + shift) - forward(Y - shift)) / (2 * h))
    return values, np.stack(columns, axis=2)


class InverseByForward(RegressorMixin, BaseEstimator):
    """A regressor for an inverse function, through a forward model of it.

    ``fit(X, y)`` fits an unfitted copy of ``forward_estimator`` (``decomposition.clone_regressor``:
    ``sklearn.base.clone``, or a deep copy of an object without ``get_params``) on y -> X;
    ``predict(X)`` solves argmin_y |f(y) - x|^2 for each query: Levenberg-Marquardt vectorised
    over the batch, with the analytic Jacobian where the forward estimator provides one
    (``forward_jacobian``) and central finite differences otherwise, started at the y of the
    nearest training sample and restarted from other near ones, with y a tenth of the training
    box apart from the starts before, until the residual is at the forward model's noise level;
    a query still above it gets a last try with ``scipy.optimize.least_squares``. The answer
    stays inside the box of the training y (widened by ``margin``) unless ``bounded=False``.

    A query far outside the training data is answered from that box too (the search ends on its
    faces). With ``bounded=False`` nothing bounds the answer: the search ends where it ends, which
    for such a query can be far outside the training box (2 m beyond the paper-nn workspace, a tau
    of the PUMA answered theta_3 = 92 deg, the training box ending at 37.5 deg). Inside
    ``DecomposedIK`` or ``DirectIK``, the answer for a pose they find ``outside`` is clipped to
    their joint box all the same.

    ``fit`` checks every parameter and raises ``InvalidParameterError`` (a ``ValueError`` and a
    ``TypeError``) naming the parameter and its value when it is out of its range.

    Parameters
    ----------
    forward_estimator : regressor or None
        Anything with ``fit`` and ``predict``; None is ``make_pipeline(KinematicBasis(),
        LinearRegression())``.
    n_starts : int >= 1
        Starts per query, from the nearest training samples.
    bounded : bool
        Keep answers in the training box of y, widened by ``margin`` of its width on each side
        (random samples fall short of their workspace's edges by a few percent); the box is
        ``low_``, ``high_``.
    margin : float >= 0
    limits : array-like, shape (d_out, 2), optional
        Hard (low, high) limits of the answers, e.g. the robot's joint limits for the joints
        this inverse answers. The searches still run in the widened box (a path through it
        converges better than one stopped at a limit), but an answer beyond a limit does not
        count: the search goes on from the next start, where a multivalued inverse has its
        other solutions (the PUMA's wrist flip), then ends with a bounded trust-region solve;
        whatever is left is clipped to the limits.
    max_iter : int >= 1
        Iterations per start.
    tol : float > 0
        Stop when the step (units of y) is below this.
    conditions : int >= 0
        The last columns of X that are conditions (a payload, kg): inputs of the forward model
        (y, c) -> x (``learners.ConditionedBasis``), held at each query's while y is searched.

    Attributes
    ----------
    forward_ : the fitted forward model, y -> X
    low_, high_ : ndarray, shape (d_out,)
        The box the searches run in; -inf and inf with ``bounded=False``.
    limits_ : ndarray, shape (d_out, 2), or None
        The hard limits of the answers.
    noise_level_ : float
        RMS norm of the forward model's residuals on its training data: a search whose
        residual is within 3x this (or 1e-6 of the scale of X) has found the answer.
    """

    _parameter_constraints: ClassVar[dict[str, list]] = {
        "forward_estimator": [None, HasMethods(["fit", "predict"])],
        "n_starts": [NumericInterval(Integral, 1, None, closed="left")],
        "bounded": ["boolean"],
        "margin": [NumericInterval(Real, 0, None, closed="left")],
        "limits": [None, "array-like"],
        "max_iter": [NumericInterval(Integral, 1, None, closed="left")],
        "tol": [NumericInterval(Real, 0, None, closed="neither")],
        "conditions": [NumericInterval(Integral, 0, None, closed="left")],
    }

    forward_: Any
    low_: NDArray[np.float64]
    high_: NDArray[np.float64]
    limits_: NDArray[np.float64] | None
    noise_level_: float

    def __init__(
        self,
        forward_estimator: Any = None,
        *,
        n_starts: int = 8,
        bounded: bool = True,
        margin: float = 0.25,
        limits: ArrayLike | None = None,
        max_iter: int = 50,
        tol: float = 1e-12,
        conditions: int = 0,
    ) -> None:
        self.forward_estimator = forward_estimator
        self.n_starts = n_starts
        self.bounded = bounded
        self.margin = margin
        self.limits = limits
        self.max_iter = max_iter
        self.tol = tol
        self.conditions = conditions

    def fit(self, X: ArrayLike, y: ArrayLike) -> InverseByForward:
        """Fit the forward model y -> X on the samples (X (n, d_in), y (n, d_out))."""
        self._validate_params()
        forward = self.forward_estimator
        if forward is None:
            forward = make_pipeline(KinematicBasis(), LinearRegression())
        with unchanged_on_failure(self):  # a forward fit or limits that fail leave an earlier fit as it was
            X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
            Y, k = y.reshape(len(y), -1), self.conditions
            if k and X.shape[1] <= k:
                raise ValueError(f"conditions={k} needs X with more than {k} columns, got {X.shape[1]}")
            inputs, X = np.hstack([Y, X[:, X.shape[1] - k :]]), X[:, : X.shape[1] - k]
            self._single_output = y.ndim == 1
            self.forward_ = clone_regressor(forward)
            self.forward_.fit(inputs, X)
            self._jacobian = forward_jacobian(_modelled(self.forward_))
            self._basis = _basis_model(_modelled(self.forward_))
            self._X, self._Y = X, Y
            self._tree = cKDTree(X)
            # An output the samples never varied (a joint a strategy held) still gets a box to search in.
            width = np.where(np.ptp(Y, axis=0) > 0, np.ptp(Y, axis=0), np.pi)
            self.low_, self.high_ = Y.min(axis=0) - self.margin * width, Y.max(axis=0) + self.margin * width
            if not self.bounded:
                self.low_, self.high_ = np.full(Y.shape[1], -np.inf), np.full(Y.shape[1], np.inf)
            self.limits_ = None
            if self.limits is not None:
                limits = np.asarray(self.limits, dtype=np.float64)
                if limits.shape != (Y.shape[1], 2) or not np.all(limits[:, 0] < limits[:, 1]):
                    raise ValueError(
                        f"limits must be (low, high) rows of shape ({Y.shape[1]}, 2) with low < high, "
                        f"got {self.limits!r}"
                    )
                self.limits_ = limits
            residual = X - self._forward(inputs)
            self.noise_level_ = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
            self._enough = max(_FOUND * self.noise_level_, _FOUND_FLOOR * float(np.max(np.ptp(X, axis=0)) or 1.0))
            self._step = 1e-6 * np.maximum(np.ptp(Y, axis=0), 1e-3)
        return self

    def _within_limits(self, Y: NDArray[np.float64]) -> NDArray[np.bool_]:
        return np.all((Y >= self.limits_[:, 0]) & (Y <= self.limits_[:, 1]), axis=1)

    def _beyond_limits(self, Y: NDArray[np.float64], cost: NDArray[np.float64]) -> NDArray[np.float64]:
        """The search's penalty of answers Y (n, d_out): none within ``limits``, never acceptable beyond."""
        return np.where(self._within_limits(Y), 0.0, np.inf)

    def _forward(self, Y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(self.forward_.predict(Y), dtype=np.float64).reshape(len(Y), -1)

    def _model(self, Y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if self._basis is not None:
            if self._basis.pipeline is not _modelled(self.forward_):  # replaced after fit: its own f and df/dy
                modelled = _modelled(self.forward_)
                self._basis, self._jacobian = _basis_model(modelled), forward_jacobian(modelled)
                return self._model(Y)
            return self._basis(Y)
        return _differenced(self._forward, self._jacobian, self._step, Y)

    def _functions(self, condition: NDArray[np.float64] | None) -> tuple[Callable, Callable, Callable | None]:
        """The search's model (f, df/dy), f and df/dy, at ``condition`` (k,) where it has conditions."""
        if condition is None:
            if self._basis is not None:  # the basis's own f and df/dy: no pipeline dispatch per evaluation
                return self._model, (lambda Y: self._model(Y)[0]), (lambda Y: self._model(Y)[1])
            return self._model, self._forward, self._jacobian
        bound = bound_model(_modelled(self.forward_), condition)
        if bound is not None:
            return bound, (lambda Y: bound(Y)[0]), (lambda Y: bound(Y)[1])
        forward, jacobian = held_at(condition, self._forward, self._jacobian, self._Y.shape[1])
        return (lambda Y: _differenced(forward, jacobian, self._step, Y)), forward, jacobian

    def predict(
        self, X: ArrayLike, q_hint: ArrayLike | None = None, return_residual: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """y for each query x (n, d_in): the solution of f(y) = x nearest the training data.

        Parameters
        ----------
        X : array-like, shape (n, d_in)
            With ``conditions``, the last columns are each query's conditions, held in its search.
        q_hint : array-like, shape (n, d_out), optional
            A first start per query, such as the previous answer in a control loop; a query it
            leaves above the noise level (or beyond ``limits``) goes on from the training samples.
        return_residual : bool
            Also return each answer's self-check, ``|f(y) - x|`` by the forward model.

        Returns
        -------
        answers : ndarray, shape (n, d_out) (or (n,) for a y of one column)
        residual : ndarray, shape (n,), in the units of X
            Only with ``return_residual``: the Euclidean norm of the forward model's misfit at the
            answer as returned (after any clipping to ``limits``). ``DecomposedIK`` asks tau with
            a cross-point, so there it is in metres.
        """
        if not hasattr(self, "forward_"):
            check_is_fitted(self)
        X = validated_rows(self, X)
        hint = check_hint(q_hint, len(X), self._Y.shape[1])
        k = self.conditions
        if not k:
            best = self._solve(X, hint, *self._functions(None))
            misfit = self._forward(best) - X
        else:  # one search per distinct condition: with it held, the forward model is one of y alone
            free, condition = X[:, : X.shape[1] - k], X[:, X.shape[1] - k :]
            values, group = np.unique(condition, axis=0, return_inverse=True)
            best = np.empty((len(X), self._Y.shape[1]))
            for g, value in enumerate(values):
                rows = np.flatnonzero(group.ravel() == g)
                best[rows] = self._solve(free[rows], None if hint is None else hint[rows], *self._functions(value))
            misfit = self._forward(np.hstack([best, condition])) - free
        answers = best[:, 0] if self._single_output else best
        # The forward model's own predict at the very answers: the search's cost was taken before
        # the clipping to the limits, through the basis's kernel.
        return (answers, np.linalg.norm(misfit, axis=1)) if return_residual else answers

    def _solve(
        self, X: NDArray, hint: NDArray | None, model: Callable, forward: Callable, jacobian: Callable | None
    ) -> NDArray[np.float64]:
        """Answers y (n, d_out) for queries X (n, d_in - conditions) by the search, clipped to the limits."""
        apart = 0.1 * np.linalg.norm(np.ptp(self._Y, axis=0))
        best, best_cost = multi_start_search(
            model,
            X,
            self._tree,
            self._Y,
            self.low_,
            self.high_,
            n_starts=self.n_starts,
            # A tenth of the training box: a multivalued inverse puts its other solutions' basins
            # next to each other in X, and their y that far apart.
            apart=lambda a, b: np.linalg.norm(self._Y[a] - self._Y[b], axis=1) >= apart,
            good_enough=self._enough,
            max_iter=self.max_iter,
            tol=self.tol,
            penalty=None if self.limits_ is None else self._beyond_limits,
            first=None if hint is None else hint[:, None],
        )
        inside = np.ones(len(X), dtype=bool) if self.limits_ is None else self._within_limits(best)
        low, high = self.low_, self.high_
        if self.limits_ is not None:
            low, high = np.maximum(low, self.limits_[:, 0]), np.minimum(high, self.limits_[:, 1])
        pending = np.flatnonzero((np.sqrt(best_cost) > self._enough) | ~inside)
        for row in pending:  # the few left: one problem at a time, scipy's trust region
            solution = least_squares(
                lambda v, x=X[row]: forward(v[None])[0] - x,
                np.clip(best[row], low, high),
                jac=(lambda v: jacobian(v[None])[0]) if jacobian is not None else "2-point",
                bounds=(low, high),
                xtol=1e-15,
                ftol=1e-15,
                gtol=1e-15,
            )
            if 2 * solution.cost < best_cost[row] or not inside[row]:
                best[row], best_cost[row] = solution.x, 2 * solution.cost
        if self.limits_ is not None:
            best = np.clip(best, self.limits_[:, 0], self.limits_[:, 1])
        return best

    def compiled_search(self) -> dict[str, Any] | None:
        """The fitted search as plain arrays, for a compiled ``predict`` (``learners._compiled_search``), or None."""
        return search_arrays(self)

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True  # y of any number of columns: the forward model's inputs
        # Meant for X = f(y): on data where X is no function of y (scikit-learn's generic
        # regression set, 10 independent columns for one y) the inverse scores R^2 ~ 0.3.
        tags.regressor_tags.poor_score = True
        return tags
