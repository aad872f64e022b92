"""Component learners: the user's regressor, cloned, standardised with scikit-learn's parts.

The decomposition assumes no more of a regressor than ``fit(X, y)`` and ``predict(X)``. Each
fitted component is a scikit-learn estimator, so it can be cloned, inspected and asked on its
own inputs: with ``normalize``, ``TransformedTargetRegressor(make_pipeline(StandardScaler(),
regressor), transformer=StandardScaler())``; without, the regressor itself. An object that is
not a scikit-learn estimator (no ``get_params``, or no tags) is carried by :class:`FitPredict`,
which ``clone`` can copy and scikit-learn's checks can read; where tags are read, such an object
counts as a multi-output regressor with default tags (:func:`regressor_tags`).

A regressor that fails, or answers what a component cannot use, gets an error naming the
component (``tau``, ``omega0``, ``phi0``, ``phi0_inverse``, or ``estimator`` of ``DirectIK``),
at ``fit``: each fitted component is asked once on a training input and its answer checked.
"""

from __future__ import annotations

import copy
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.compose import TransformedTargetRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils import Tags, get_tags
from sklearn.utils.metaestimators import available_if

__all__ = [
    "ComponentError",
    "FitPredict",
    "check_output",
    "check_regressor",
    "clone_regressor",
    "fit_component",
    "is_incremental",
    "partial_fit_component",
    "regressor_tags",
]


def check_regressor(estimator: Any, name: str) -> Any:
    """``estimator`` itself if it can be a component's regressor, else a TypeError naming ``name``.

    A class (``LinearRegression`` for ``LinearRegression()``) has ``fit`` and ``predict`` too, as
    functions that want an instance, so scikit-learn's parameter check lets it through.
    """
    if isinstance(estimator, type):
        raise TypeError(
            f"{_parameter(name)} must be a regressor instance, got the class {estimator.__name__}: "
            f"pass {estimator.__name__}() (with any arguments it takes)"
        )
    return estimator


def _parameter(name: str) -> str:
    """How the user gave a component's regressor: its own parameter, or the prototype of all of them."""
    return name if name == "estimator" else f"{name} (the {name} parameter, or estimator for every component)"


def regressor_tags(estimator: Any) -> Tags:
    """scikit-learn's tags of a regressor; an object without tags gets a multi-output regressor's defaults.

    "Without tags": no ``__sklearn_tags__``, or one that cannot answer because no class of its
    MRO implements it (mixins without ``BaseEstimator``), the two cases where ``get_tags``
    raises AttributeError. Such an object has promised only ``fit`` and ``predict``, and the
    decomposition gives it several outputs: if it cannot take them, its ``fit`` says so.

    Raises
    ------
    TypeError
        For a class instead of an instance.
    """
    check_regressor(estimator, "estimator")
    own = _own_tags(estimator)
    if own is not None:
        return own
    tags = _Defaults().__sklearn_tags__()
    tags.target_tags.multi_output = True
    return tags


def _own_tags(estimator: Any) -> Tags | None:
    """What ``get_tags`` says of the estimator, None where it has no tags to say."""
    if not hasattr(estimator, "__sklearn_tags__"):
        return None
    try:
        return get_tags(estimator)
    except AttributeError as error:
        if "__sklearn_tags__" not in str(error):
            raise
    return None


class _Defaults(RegressorMixin, BaseEstimator):
    """The default tags of a scikit-learn regressor."""


def clone_regressor(estimator: Any) -> Any:
    """An unfitted copy of a user's regressor: ``sklearn.base.clone`` where it has
    ``get_params``, a deep copy otherwise. The one copy rule for every regressor the project takes."""
    if hasattr(estimator, "get_params"):
        return clone(estimator)
    return copy.deepcopy(estimator)


class FitPredict(RegressorMixin, BaseEstimator):
    """A scikit-learn face for any object with ``fit(X, y)`` and ``predict(X)``.

    Its tags are the regressor's (:func:`regressor_tags`: a multi-output regressor's defaults for
    an object without tags), so that a ``Pipeline`` around it can ask whether it is fitted.

    Parameters
    ----------
    regressor : object
        Copied at ``fit`` (:func:`clone_regressor`); the fitted copy is ``regressor_``.
    """

    def __init__(self, regressor: Any = None) -> None:
        self.regressor = regressor

    def fit(self, X: NDArray, y: NDArray) -> FitPredict:
        """Fit a copy of ``regressor`` on X (n, d_in) and y (n, d_out)."""
        fitted = clone_regressor(self.regressor)
        fitted.fit(X, y)
        self.regressor_ = fitted
        return self

    @available_if(lambda self: callable(getattr(self.regressor, "partial_fit", None)))
    def partial_fit(self, X: NDArray, y: NDArray) -> FitPredict:
        """Update the fitted copy incrementally (the first call makes it)."""
        if not hasattr(self, "regressor_"):
            self.regressor_ = clone_regressor(self.regressor)
        self.regressor_.partial_fit(X, y)
        return self

    def predict(self, X: NDArray) -> NDArray:
        """The fitted copy's answer for X (n, d_in)."""
        return self.regressor_.predict(X)

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        own = regressor_tags(self.regressor)
        tags.target_tags, tags.non_deterministic = own.target_tags, own.non_deterministic
        return tags


class ComponentError(ValueError):
    """A component's regressor failed or answered what the component cannot use; the message names the component.

    A ValueError like any other bad input; its own type lets a nested component (residual
    learning's correction inside ``Residual``) pass it on unchanged.
    """


def _estimator(prototype: Any, name: str) -> Any:
    check_regressor(prototype, name)
    sklearn_like = hasattr(prototype, "get_params") and _own_tags(prototype) is not None
    return prototype if sklearn_like else FitPredict(prototype)


def _regressor(component: Any) -> tuple[Any, Any]:
    """The fitted regressor inside a component, and the transform of the component's inputs to its own."""
    if isinstance(component, TransformedTargetRegressor):
        pipeline: Pipeline = component.regressor_
        return pipeline[-1], pipeline[:-1].transform
    return component, None


def _check_answers(component: Any, X: NDArray, width: int, name: str) -> None:
    """Ask the fitted regressor once, on a training input, so that a wrong answer fails at fit, named."""
    regressor, transform = _regressor(component)
    row = X[:1] if transform is None else transform(X[:1])
    check_output(regressor.predict(row), 1, width, name)


def _fits_one_output(estimator: Any, X: NDArray, Y: NDArray) -> bool:
    """Whether the regressor's fit succeeds on the first output alone: its error was about the outputs."""
    try:
        clone(estimator).fit(X, Y[:, 0])
    except ValueError:
        return False
    return True


def fit_component(prototype: Any, normalize: bool, X: NDArray, Y: NDArray, name: str) -> Any:
    """A fitted clone of ``prototype`` for inputs X (n, d_in) and outputs Y (n, d_out).

    Parameters
    ----------
    prototype : regressor
    normalize : bool
        Standardise the inputs and outputs around the regressor.
    X : ndarray, shape (n, d_in)
    Y : ndarray, shape (n, d_out)
    name : str
        The component (``tau``, ``omega0``, ``phi0``, ``phi0_inverse``, ``estimator``), for the errors.

    Raises
    ------
    TypeError
        When ``prototype`` is a class, not an instance.
    ValueError
        Naming the component: when a regressor that predicts one output fails on the d_out
        outputs and fits the first alone, saying how to wrap it; when the regressor's fit fails
        otherwise, with its error chained; when its answer to a training input is not a float
        array of shape (1, d_out) (:func:`check_output`).
    """
    estimator = clone(_estimator(prototype, name))
    if normalize:
        estimator = TransformedTargetRegressor(
            make_pipeline(StandardScaler(), estimator), transformer=StandardScaler(), check_inverse=False
        )
    try:
        estimator.fit(X, Y)
    except ComponentError:
        raise
    except ValueError as error:
        kind = type(prototype).__name__
        single = not regressor_tags(prototype).target_tags.multi_output
        if Y.shape[1] > 1 and single and _fits_one_output(estimator, X, Y):
            raise ComponentError(
                f"{name}: {kind} predicts one output and this component has {Y.shape[1]}; wrap it as "
                f"sklearn.multioutput.MultiOutputRegressor({kind}(...)) ({error})"
            ) from error
        raise ComponentError(f"{name}: {kind}.fit failed: {error}") from error
    _check_answers(estimator, X, Y.shape[1], name)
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
            component = clone(_estimator(prototype, name)).partial_fit(X, Y)
            _check_answers(component, X, Y.shape[1], name)
            return component
        return fit_component(prototype, normalize, X, Y, name)
    if isinstance(component, TransformedTargetRegressor):
        pipeline: Pipeline = component.regressor_
        pipeline[-1].partial_fit(pipeline[:-1].transform(X), component.transformer_.transform(Y))
    else:
        component.partial_fit(X, Y)
    return component


def check_output(values: Any, n: int, width: int, name: str) -> NDArray[np.float64]:
    """A component's answer as a finite (n, width) float array, or a ValueError naming it.

    Numbers of any real type are taken; strings, complex numbers or other objects are refused,
    not converted (``"1.5"`` would convert, an imaginary part would be dropped, None become NaN).
    """
    answered = np.asarray(values)
    objects = answered.dtype.kind == "O"
    if answered.dtype.kind not in "biufO" or (objects and not all(isinstance(v, Real) for v in answered.flat)):
        kind = "objects that are not all real numbers" if objects else f"dtype {answered.dtype}"
        raise ComponentError(
            f"{name} must predict real numbers, shape ({n}, {width}) for {_inputs(n)}; its regressor answered "
            f"{kind} (shape {answered.shape})"
        )
    array = np.asarray(answered, dtype=np.float64)
    if array.shape != (n, width):
        if array.shape == (n,) and width == 1:
            return array[:, None]
        advice = ""
        if array.shape == (n,):
            advice = (
                " (one value per input: a regressor that predicts one output can be wrapped as "
                "sklearn.multioutput.MultiOutputRegressor(...))"
            )
        raise ComponentError(
            f"{name} must predict shape ({n}, {width}) for {_inputs(n)}, got shape {array.shape}{advice}"
        )
    if not np.isfinite(array).all():
        rows = int((~np.isfinite(array)).any(axis=1).sum())
        raise ComponentError(f"{name} predicted non-finite values for {rows} of {n} inputs")
    return array


def _inputs(n: int) -> str:
    return "1 input" if n == 1 else f"{n} inputs"
