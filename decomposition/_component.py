"""Component learners: the user's regressor, cloned, standardised with scikit-learn's parts.

The decomposition assumes no more of a regressor than ``fit(X, y)`` and ``predict(X)``. Each
fitted component is a scikit-learn estimator, so it can be cloned, inspected and asked on its
own inputs: with ``normalize``, ``TransformedTargetRegressor(make_pipeline(StandardScaler(),
regressor), transformer=StandardScaler())``; without, the regressor itself. An object that is
not a scikit-learn estimator is carried by :class:`FitPredict`, which ``clone`` can copy.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.compose import TransformedTargetRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils import get_tags
from sklearn.utils.metaestimators import available_if

__all__ = [
    "FitPredict",
    "check_output",
    "clone_regressor",
    "fit_component",
    "is_incremental",
    "partial_fit_component",
]


def clone_regressor(estimator: Any) -> Any:
    """An unfitted copy of a user's regressor: ``sklearn.base.clone`` where it has
    ``get_params``, a deep copy otherwise. The one copy rule for every regressor the project takes."""
    if hasattr(estimator, "get_params"):
        return clone(estimator)
    return copy.deepcopy(estimator)


class FitPredict(RegressorMixin, BaseEstimator):
    """A scikit-learn face for any object with ``fit(X, y)`` and ``predict(X)``.

    Parameters
    ----------
    regressor : object
        Deep-copied at ``fit``; the fitted copy is ``regressor_``.
    """

    def __init__(self, regressor: Any = None) -> None:
        self.regressor = regressor

    def fit(self, X: NDArray, y: NDArray) -> FitPredict:
        """Fit a deep copy of ``regressor`` on X (n, d_in) and y (n, d_out)."""
        fitted = copy.deepcopy(self.regressor)
        fitted.fit(X, y)
        self.regressor_ = fitted
        return self

    @available_if(lambda self: callable(getattr(self.regressor, "partial_fit", None)))
    def partial_fit(self, X: NDArray, y: NDArray) -> FitPredict:
        """Update the fitted copy incrementally (the first call makes it)."""
        if not hasattr(self, "regressor_"):
            self.regressor_ = copy.deepcopy(self.regressor)
        self.regressor_.partial_fit(X, y)
        return self

    def predict(self, X: NDArray) -> NDArray:
        """The fitted copy's answer for X (n, d_in)."""
        return self.regressor_.predict(X)


def _estimator(prototype: Any) -> Any:
    return prototype if hasattr(prototype, "get_params") else FitPredict(prototype)


def _single_output(estimator: Any) -> bool:
    try:
        return not get_tags(estimator).target_tags.multi_output
    except (AttributeError, TypeError):
        return False


def fit_component(prototype: Any, normalize: bool, X: NDArray, Y: NDArray, name: str) -> Any:
    """A fitted clone of ``prototype`` for inputs X (n, d_in) and outputs Y (n, d_out).

    Raises
    ------
    ValueError
        When a regressor that predicts one output fails on the d_out outputs, saying how to
        wrap it.
    """
    estimator = clone(_estimator(prototype))
    if normalize:
        estimator = TransformedTargetRegressor(
            make_pipeline(StandardScaler(), estimator), transformer=StandardScaler(), check_inverse=False
        )
    try:
        estimator.fit(X, Y)
    except ValueError as error:
        if Y.shape[1] > 1 and _single_output(_estimator(prototype)):
            kind = type(prototype).__name__
            raise ValueError(
                f"{name}: {kind} predicts one output and this component has {Y.shape[1]}; wrap it as "
                f"sklearn.multioutput.MultiOutputRegressor({kind}(...)) ({error})"
            ) from error
        raise
    return estimator


def is_incremental(prototype: Any) -> bool:
    """Whether a regressor learns incrementally (has ``partial_fit``)."""
    return callable(getattr(prototype, "partial_fit", None))


def partial_fit_component(component: Any, prototype: Any, normalize: bool, X: NDArray, Y: NDArray, name: str) -> Any:
    """Update an incremental component on new pairs; the first call fits it.

    The standardisation of a normalised component stays that of its first batch, so the
    regressor sees one scale throughout.
    """
    if component is None:
        if not normalize:
            return clone(_estimator(prototype)).partial_fit(X, Y)
        return fit_component(prototype, normalize, X, Y, name)
    if isinstance(component, TransformedTargetRegressor):
        pipeline: Pipeline = component.regressor_
        pipeline[-1].partial_fit(pipeline[:-1].transform(X), component.transformer_.transform(Y))
    else:
        component.partial_fit(X, Y)
    return component


def check_output(values: Any, n: int, width: int, name: str) -> NDArray[np.float64]:
    """A component's answer as a finite (n, width) float array, or a ValueError naming it."""
    array = np.asarray(values, dtype=np.float64)
    if array.shape != (n, width):
        if array.shape == (n,) and width == 1:
            return array[:, None]
        raise ValueError(f"{name} must predict shape ({n}, {width}) for {n} inputs, got shape {array.shape}")
    if not np.isfinite(array).all():
        rows = int((~np.isfinite(array)).any(axis=1).sum())
        raise ValueError(f"{name} predicted non-finite values for {rows} of {n} inputs")
    return array
