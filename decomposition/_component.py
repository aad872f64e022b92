"""One component learner: a clone of the user's regressor with optional standardisation.

The decomposition never assumes more of a regressor than ``fit(X, y)`` and ``predict(X)``.
``Component`` clones it (``sklearn.base.clone`` where that works, a deep copy otherwise),
standardises inputs and outputs per column when asked, and predicts in natural units.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.base import clone

__all__ = ["Component", "check_regressor", "clone_regressor"]


def check_regressor(estimator: Any, name: str) -> None:
    """Raise ``TypeError`` naming ``name`` and the missing method unless it can fit and predict."""
    missing = [method for method in ("fit", "predict") if not callable(getattr(estimator, method, None))]
    if missing:
        raise TypeError(
            f"{name} must be a regressor with fit(X, y) and predict(X); {type(estimator).__name__} has no "
            f"{' and no '.join(missing)}"
        )


def clone_regressor(estimator: Any) -> Any:
    """An unfitted copy: ``sklearn.base.clone`` for estimators that support it, else a deep copy."""
    if hasattr(estimator, "get_params"):
        try:
            return clone(estimator)
        except (TypeError, RuntimeError):
            pass
    return copy.deepcopy(estimator)


class Component:
    """A fitted regressor between natural-unit arrays, standardised inside when ``normalize``.

    Parameters
    ----------
    estimator : regressor
        Prototype; cloned on every :meth:`fit`.
    normalize : bool
        Standardise each input and output column (zero mean, unit variance) for the regressor.
    """

    def __init__(self, estimator: Any, normalize: bool) -> None:
        self.prototype = estimator
        self.normalize = normalize
        self.regressor: Any = None
        self.incremental = callable(getattr(estimator, "partial_fit", None))

    def _scales(self, X: NDArray, Y: NDArray) -> None:
        if self.normalize:
            self.x_mean, self.x_scale = X.mean(axis=0), X.std(axis=0)
            self.y_mean, self.y_scale = Y.mean(axis=0), Y.std(axis=0)
            # A constant column (a joint held fixed) carries no information: leave it unscaled.
            self.x_scale[self.x_scale < 1e-12] = 1.0
            self.y_scale[self.y_scale < 1e-12] = 1.0
        else:
            self.x_mean, self.x_scale = np.zeros(X.shape[1]), np.ones(X.shape[1])
            self.y_mean, self.y_scale = np.zeros(Y.shape[1]), np.ones(Y.shape[1])

    def fit(self, X: NDArray, Y: NDArray) -> Component:
        """Fit a fresh clone on inputs X (n, d_in) and outputs Y (n, d_out)."""
        self._scales(X, Y)
        self.regressor = clone_regressor(self.prototype)
        self.regressor.fit((X - self.x_mean) / self.x_scale, (Y - self.y_mean) / self.y_scale)
        return self

    def partial_fit(self, X: NDArray, Y: NDArray) -> Component:
        """Update an incremental regressor; the scales of its first batch stay fixed."""
        if self.regressor is None:
            self._scales(X, Y)
            self.regressor = clone_regressor(self.prototype)
        self.regressor.partial_fit((X - self.x_mean) / self.x_scale, (Y - self.y_mean) / self.y_scale)
        return self

    def predict(self, X: NDArray) -> NDArray[np.float64]:
        """Outputs (n, d_out) in natural units."""
        Y = np.asarray(self.regressor.predict((X - self.x_mean) / self.x_scale), dtype=np.float64)
        return Y.reshape(len(X), -1) * self.y_scale + self.y_mean
