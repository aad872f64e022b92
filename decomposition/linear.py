"""Least squares for regressors linear in their parameters: their design, and systems solved movement by movement.

``is_linear`` is how a regressor declares itself linear; ``LinearDesign`` gives its features
(preconditioned) and its fitted form from solved coefficients; ``LeastSquares`` keeps one
least-squares system as its normal equations and the inverse P of the regularised normal
matrix, updated per movement by the Woodbury identity (O(unknowns^2) for the few rows of a
movement) and refactorised from the normal matrix every ``REFRESH`` movements, so that
rounding cannot accumulate. Its regulariser pulls towards the current solution, not towards 0
(a proximal step): it biases nothing once the data determine the unknowns, and keeps the
previous solution where they do not yet (right after the learner has forgotten).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import cho_factor, cho_solve
from sklearn.base import clone
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import Pipeline

__all__ = ["REFINE", "REFRESH", "RIDGE", "LeastSquares", "LinearDesign", "is_linear"]

RIDGE = 1e-10
"""Weight of the prior (the current solution) against one movement's information, in preconditioned units."""
REFINE = 3
"""Proximal steps after a refactorisation: each shrinks the prior's pull by 1e-5 or more once determined."""
REFRESH = 50
"""Movements between refactorisations of P."""
_SAMPLES = 512  # uniform samples of the input box that precondition a basis
_MIN_WIDTH = 0.2  # rad: the preconditioner's box is at least this wide per input


def _final(estimator: Any) -> Any:
    return estimator.steps[-1][1] if isinstance(estimator, Pipeline) else estimator


def is_linear(estimator: Any) -> bool:
    """Whether a regressor declares itself linear in its parameters, for the joint solve.

    Declared linear: ``sklearn.linear_model.LinearRegression`` (``positive=False``), alone or
    as the last step of a ``Pipeline`` of transformers (``make_pipeline(KinematicBasis(),
    LinearRegression())``): its prediction is the transformers' features times a coefficient
    matrix, plus an intercept, whatever the data.

    Parameters
    ----------
    estimator : regressor
        A component's prototype (unfitted or fitted).

    Returns
    -------
    bool
    """
    final = _final(estimator)
    return isinstance(final, LinearRegression) and not final.positive


class LinearDesign:
    """The features of a linear regressor, preconditioned, and its fitted form from coefficients.

    The transformers are fitted on ``_SAMPLES`` inputs drawn uniformly (seed 0) from the box
    (low, high), widened to ``_MIN_WIDTH``; the features of the same inputs give the
    preconditioner W that makes them orthonormal there (a 30 deg box makes the 27 trig terms
    nearly collinear: condition 1e7), and drops exactly redundant ones (a constant feature
    beside the intercept).

    Parameters
    ----------
    prototype : regressor
        Linear in its parameters (:func:`is_linear`).
    low, high : ndarray, shape (d,)
        Box of the inputs (rad for joints).
    """

    prototype: Any
    transformers: Any
    intercept: bool
    width: int
    whitening: NDArray[np.float64]

    def __init__(self, prototype: Any, low: NDArray[np.float64], high: NDArray[np.float64]) -> None:
        self.prototype = prototype
        steps = prototype.steps if isinstance(prototype, Pipeline) else []
        centre, half = 0.5 * (low + high), np.maximum(0.5 * (high - low), 0.5 * _MIN_WIDTH)
        samples = np.random.default_rng(0).uniform(centre - half, centre + half, size=(_SAMPLES, len(low)))
        self.transformers = clone(Pipeline(steps[:-1])).fit(samples) if len(steps) > 1 else None
        self.intercept = bool(_final(prototype).fit_intercept)
        raw = self._raw(samples)
        self.width = raw.shape[1] - int(self.intercept)
        _, values, vectors = np.linalg.svd(raw, full_matrices=False)
        keep = values > 1e-11 * values[0]
        self.whitening = np.sqrt(len(raw)) * vectors[keep].T / values[keep]

    @property
    def size(self) -> int:
        """Number of preconditioned features."""
        return self.whitening.shape[1]

    def _raw(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        features = np.asarray(X if self.transformers is None else self.transformers.transform(X), dtype=np.float64)
        return np.hstack([features, np.ones((len(X), 1))]) if self.intercept else features

    def basis(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Preconditioned features of inputs X (n, d), shape (n, size).

        Parameters
        ----------
        X : ndarray, shape (n, d)
            Inputs, in the units of the box (rad for joints).

        Returns
        -------
        ndarray, shape (n, size)
            The transformers' features (and the intercept's column) times the preconditioner W.
        """
        return self._raw(X) @ self.whitening

    def estimator(self, coef: NDArray[np.float64]) -> Any:
        """The prototype, fitted: predicting ``basis(X) @ coef.T`` for coefficients (d_out, size).

        Parameters
        ----------
        coef : ndarray, shape (d_out, size)
            Coefficients of the preconditioned features, one row per output.

        Returns
        -------
        regressor
            A clone of the prototype's ``LinearRegression`` with ``coef_`` and ``intercept_`` set,
            behind copies of the fitted transformers where the prototype is a ``Pipeline``.
        """
        raw = coef @ self.whitening.T
        final = clone(_final(self.prototype))
        final.coef_ = raw[:, : self.width].copy()
        final.intercept_ = raw[:, self.width].copy() if self.intercept else np.zeros(len(raw))
        final.n_features_in_ = self.width
        if self.transformers is None:
            return final
        return Pipeline([*copy.deepcopy(self.transformers.steps), (self.prototype.steps[-1][0], final)])


class LeastSquares:
    """min sum |D_i x - y_i|^2 + ridge |x - previous x|^2 (subject to E x = e), movement by movement.

    ``solution`` is (size, columns): one column per right-hand side sharing the normal matrix.
    """

    information: NDArray[np.float64]
    moment: NDArray[np.float64]
    solution: NDArray[np.float64]
    constraint: tuple[NDArray[np.float64], NDArray[np.float64]] | None
    rows: int
    inverse: NDArray[np.float64]
    since_refresh: int

    def __init__(
        self, prior: NDArray[np.float64], constraint: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    ) -> None:
        size, columns = prior.shape
        self.information = np.zeros((size, size))
        self.moment = np.zeros((size, columns))
        self.solution = prior.copy()
        self.constraint = constraint
        self.rows = 0  # learned since the last forgetting
        self.refresh()

    def refresh(self, rounds: int = 1) -> None:
        """Refactorise P from the normal matrix, then take ``rounds`` proximal steps.

        Parameters
        ----------
        rounds : int
            Proximal steps (:meth:`solve`) after the refactorisation; 0 leaves the solution as it is.
        """
        regularised = self.information + RIDGE * np.eye(len(self.information))
        if self.constraint is not None:
            regularised += self.constraint[0].T @ self.constraint[0]
        self.inverse = cho_solve(cho_factor(regularised), np.eye(len(regularised)))
        self.since_refresh = 0
        self._project()
        for _ in range(rounds):
            self.solve()

    def _project(self) -> None:
        if self.constraint is not None:  # P E^T and E P E^T, for the constrained solution and leverage
            self._pe = self.inverse @ self.constraint[0].T
            self._s = self.constraint[0] @ self._pe

    def solve(self) -> None:
        """One proximal step: the solution with the current one as prior."""
        solution = self.inverse @ (self.moment + RIDGE * self.solution)
        if self.constraint is not None:
            E, e = self.constraint
            solution += self._pe @ np.linalg.solve(self._s, e - E @ solution)
        self.solution = solution

    def gain(self, D: NDArray[np.float64]) -> NDArray[np.float64]:
        """P D^T (size, m) for m new rows D (m, size).

        Parameters
        ----------
        D : ndarray, shape (m, size)
            A movement's rows of the design.

        Returns
        -------
        ndarray, shape (size, m)
            For :meth:`leverage` and :meth:`add`.
        """
        return self.inverse @ D.T

    def leverage(self, D: NDArray[np.float64], gain: NDArray[np.float64]) -> float:
        """Mean variance factor of the rows' predictions, trace(D P_c D^T) / m (P_c: constrained).

        Parameters
        ----------
        D : ndarray, shape (m, size)
            A movement's rows of the design.
        gain : ndarray, shape (size, m)
            :meth:`gain` of D.

        Returns
        -------
        float
            How uncertain the current solution is at those rows, in units of the noise variance
            (``decomposition.change``).
        """
        total = np.trace(D @ gain)
        if self.constraint is not None:
            dpe = D @ self._pe
            total -= np.trace(dpe @ np.linalg.solve(self._s, dpe.T))
        return float(total) / len(D)

    def add_batch(self, D: NDArray[np.float64], Y: NDArray[np.float64] | None, rounds: int = REFINE) -> None:
        """Learn many rows D (m, size) (targets Y (m, columns) or 0) at once, then refactorise.

        Parameters
        ----------
        D : ndarray, shape (m, size)
            The rows of the design.
        Y : ndarray, shape (m, columns), or None
            Their targets; None for a homogeneous system (targets 0).
        rounds : int
            Proximal steps after the refactorisation.
        """
        self.information += D.T @ D
        if Y is not None:
            self.moment += D.T @ Y
        self.rows += len(D)
        self.refresh(rounds)

    def add(self, D: NDArray[np.float64], Y: NDArray[np.float64] | None, gain: NDArray[np.float64]) -> None:
        """Learn rows D (m, size) with targets Y (m, columns), or 0 for a homogeneous system.

        While the rows learned do not yet outnumber the unknowns, P holds 1 / RIDGE where they
        determine nothing, and until they are twice as many it is ill-conditioned: the Woodbury
        update would cancel its large entries to a few digits, so P is refactorised at every
        movement instead (after a change, for ~100 of them). The solution is not updated: call
        :meth:`solve`.

        Parameters
        ----------
        D : ndarray, shape (m, size)
            One movement's rows of the design.
        Y : ndarray, shape (m, columns), or None
            Their targets; None for a homogeneous system (targets 0).
        gain : ndarray, shape (size, m)
            :meth:`gain` of D, computed before this call.
        """
        self.information += D.T @ D
        if Y is not None:
            self.moment += D.T @ Y
        self.rows += len(D)
        self.since_refresh += 1
        if self.since_refresh >= REFRESH or self.rows <= 2 * len(self.information):
            self.refresh(rounds=0)
            return
        self.inverse -= gain @ np.linalg.solve(np.eye(len(D)) + D @ gain, gain.T)
        self._project()

    def forget(self) -> None:
        """Drop everything learned; the current solution stays, as the prior."""
        self.information[:] = 0.0
        self.moment[:] = 0.0
        self.rows = 0
        self.refresh(rounds=0)
        self.solve()
