"""Fitted components evaluated without scikit-learn's per-call dispatch: one query in microseconds.

A component's ``predict`` goes through ``TransformedTargetRegressor``, ``Pipeline`` and the
regressor, each validating its input again (about 0.2 ms a call with scikit-learn 1.9), which is
most of the time of a single query. :func:`kernel` turns a fitted component into a plain
function of float64 arrays that gives the same answer (to rounding: 1e-12 and below), built once
per fitted component and kept by :class:`Kernels`:

- a standardised component (``TransformedTargetRegressor(make_pipeline(StandardScaler(), r),
  transformer=StandardScaler())``) is the scalers' affine maps around the kernel of ``r``;
- a 1-nearest-neighbour ``KNeighborsRegressor`` is a ``cKDTree`` lookup of its stored samples
  (in the scikit-learn releases where their private layout was checked; its ``predict`` elsewhere);
- ``LinearRegression`` and ``Ridge`` are a matrix product;
- a ``Pipeline`` is its steps' ``transform`` and its last step's kernel;
- any other regressor is its own ``predict``, given the previous answers as ``q_hint`` when it
  takes one (``learners.InverseByForward``, ``learners.PSOM``).

The kernels keep no copy of what they evaluate that could go stale: each remembers the fitted
arrays it read, and :class:`Kernels` rebuilds it when the component or one of them was replaced.
"""

from __future__ import annotations

import inspect
import re
import weakref
from collections.abc import Callable
from typing import Any

import numpy as np
import sklearn
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from sklearn.compose import TransformedTargetRegressor
from sklearn.linear_model import LinearRegression, Ridge
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from decomposition._component import FitPredict, check_output

__all__ = ["KernelCache", "Kernels", "kernel", "nearest_layout_verified"]

Kernel = Callable[[NDArray[np.float64], NDArray[np.float64] | None], Any]


# scikit-learn releases (major, minor) in which ``KNeighborsRegressor`` was checked to keep its
# fitted samples as the ndarrays ``_fit_X`` (n, d) and ``_y`` (n,) or (n, k), its 1-NN answer
# being ``_y`` at the nearest row of ``_fit_X``: 1.8.0 and 1.9.1. No public attribute holds them,
# so in any other release a 1-NN component answers through its own ``predict``.
_NEAREST_LAYOUT_VERIFIED = ((1, 8), (1, 9))


def nearest_layout_verified(version: str) -> bool:
    """Whether scikit-learn ``version`` (such as ``"1.9.1"``) is one whose ``_fit_X``/``_y`` layout was checked."""
    match = re.match(r"(\d+)\.(\d+)", version)
    return match is not None and (int(match[1]), int(match[2])) in _NEAREST_LAYOUT_VERIFIED


_NEAREST_LAYOUT = nearest_layout_verified(sklearn.__version__)


class _Nearest:
    """A 1-nearest-neighbour regressor's answer: the stored output of the nearest stored input.

    scikit-learn's ``KNeighborsRegressor`` keeps its samples in ``_fit_X`` and ``_y`` (no public
    name holds them; read only in the releases of ``_NEAREST_LAYOUT_VERIFIED``); its own tree
    costs 60 us a query against 12 us for scipy's ``cKDTree``. The nearest sample is the same but
    for exact ties (two stored inputs at the same distance), where either answer is one the
    regressor might give.
    """

    def __init__(self, inputs: NDArray[np.float64], outputs: NDArray[np.float64]) -> None:
        self.tree = cKDTree(inputs)
        self.outputs = outputs.reshape(len(outputs), -1)

    def __call__(self, X: NDArray[np.float64], hint: NDArray[np.float64] | None) -> NDArray[np.float64]:
        _, index = self.tree.query(X)
        return self.outputs[index]


class _Linear:
    """A linear model's ``X @ coef_.T + intercept_``, as scikit-learn computes it, read at each call.

    The same product as ``LinearModel.predict``, so that a batch gets the very answers of the
    component's own ``predict``; read each call, so that a model updated in place answers as updated.
    """

    def __init__(self, model: Any) -> None:
        self.model = model

    def __call__(self, X: NDArray[np.float64], hint: NDArray[np.float64] | None) -> NDArray[np.float64]:
        return X @ self.model.coef_.T + self.model.intercept_


class _Predict:
    """Any regressor: its own ``predict``, passed the hint where it takes one."""

    def __init__(self, estimator: Any) -> None:
        self.predict = estimator.predict
        try:
            self.hinted = "q_hint" in inspect.signature(estimator.predict).parameters
        except (TypeError, ValueError):  # a builtin or C predict has no signature to read
            self.hinted = False

    def __call__(self, X: NDArray[np.float64], hint: NDArray[np.float64] | None) -> Any:
        if hint is not None and self.hinted:
            return self.predict(X, q_hint=hint)
        return self.predict(X)


class _Pipeline:
    def __init__(self, transforms: list[Callable[[NDArray], NDArray]], last: Kernel) -> None:
        self.transforms = transforms
        self.last = last

    def __call__(self, X: NDArray[np.float64], hint: NDArray[np.float64] | None) -> Any:
        for transform in self.transforms:
            X = transform(X)
        return self.last(X, hint)


class _Affine:
    """``StandardScaler.transform``: the same two operations (subtract the mean, divide by the scale)."""

    def __init__(self, scaler: StandardScaler) -> None:
        self.mean, self.scale = scaler.mean_, scaler.scale_

    def __call__(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return (X - self.mean) / self.scale


class _Standardised:
    """``TransformedTargetRegressor`` with a ``StandardScaler`` on the outputs; hints are standardised too."""

    def __init__(self, inner: Kernel, scaler: StandardScaler) -> None:
        self.inner = inner
        self.mean, self.scale = scaler.mean_, scaler.scale_

    def __call__(self, X: NDArray[np.float64], hint: NDArray[np.float64] | None) -> NDArray[np.float64]:
        if hint is not None:
            hint = (hint - self.mean) / self.scale
        values = np.asarray(self.inner(X, hint))
        if values.shape != (len(X), len(self.scale)):
            raise ValueError(
                f"the regressor answered shape {values.shape}, for outputs standardised in {len(self.scale)}"
            )
        return values * self.scale + self.mean


def _plain_scaler(scaler: Any) -> bool:
    return type(scaler) is StandardScaler and scaler.mean_ is not None and scaler.scale_ is not None


def kernel(component: Any) -> tuple[Kernel, list[tuple[Any, str, Any]]]:
    """A function of (X (n, d_in), hint (n, d_out) or None) answering as ``component.predict(X)``.

    Parameters
    ----------
    component : fitted estimator

    Returns
    -------
    kernel : callable
    read : list of (object, attribute name, value)
        The fitted attributes the kernel copied or holds: it is valid while each is still the
        object's attribute.
    """
    if (
        type(component) is TransformedTargetRegressor
        and component.func is None
        and component.inverse_func is None
        and _plain_scaler(component.transformer_)
    ):
        inner, read = kernel(component.regressor_)
        scaler = component.transformer_
        read += [(component, "regressor_", component.regressor_), (scaler, "mean_", scaler.mean_)]
        return _Standardised(inner, scaler), [*read, (scaler, "scale_", scaler.scale_)]
    if type(component) is Pipeline:
        transforms, read = [], [(component, "steps", component.steps)]
        for _, step in component.steps[:-1]:
            if _plain_scaler(step):
                transforms.append(_Affine(step))
                read += [(step, "mean_", step.mean_), (step, "scale_", step.scale_)]
            else:
                transforms.append(step.transform)
        last, last_read = kernel(component.steps[-1][1])
        return _Pipeline(transforms, last), read + last_read
    if (
        _NEAREST_LAYOUT
        and type(component) is KNeighborsRegressor
        and component.n_neighbors == 1
        and component.weights == "uniform"
        and getattr(component, "effective_metric_", None) == "euclidean"
        and isinstance(getattr(component, "_fit_X", None), np.ndarray)
    ):
        return _Nearest(component._fit_X, component._y), [(component, "_fit_X", component._fit_X)]
    if type(component) in (LinearRegression, Ridge):
        return _Linear(component), []
    if type(component) is FitPredict:
        return _Predict(component.regressor_), [(component, "regressor_", component.regressor_)]
    return _Predict(component), []


class Kernels:
    """Each fitted component's kernel, built on first use and rebuilt when the component changed."""

    def __init__(self) -> None:
        self._built: dict[str, tuple[Any, Kernel, list[tuple[Any, str, Any]]]] = {}
        # decomposition._compiled's arguments of the compiled operation, and what they were read from, with the
        # values read (``decomposition._compiled._sources``).
        self.compiled: tuple[Any, tuple[Any, ...]] | None = None
        # decomposition._compiled_solutions's arguments: what they were built from, and they (None: not an OPW arm).
        self.solutions: tuple[tuple[Any, ...], tuple[Any, ...] | None] | None = None

    def ask(
        self, name: str, component: Any, X: NDArray[np.float64], width: int, hint: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """``component``'s answer for X (n, d_in) as a finite (n, width) array, or a ValueError naming it.

        Parameters
        ----------
        name : str
            The component's name, for the cache and the errors.
        component : fitted estimator
        X : ndarray, shape (n, d_in)
            Validated (finite float64) inputs.
        width : int
        hint : ndarray, shape (n, width), optional
            Previous answers, for components that search (``q_hint``).
        """
        built = self._built.get(name)
        if built is None or built[0] is not component or any(getattr(o, a, None) is not v for o, a, v in built[2]):
            built = (component, *kernel(component))
            self._built[name] = built
        try:
            values = built[1](X, hint)
        except ValueError as error:  # a standardised component whose regressor answered the wrong shape
            raise ValueError(f"{name} must predict shape ({len(X)}, {width}) for {len(X)} inputs: {error}") from error
        return check_output(values, len(X), width, name)


class KernelCache:
    """An estimator's :class:`Kernels`, built on its first query, kept outside the estimator.

    Not in the fitted value it builds: the kernels outlive every ``FittedDecomposition``, which
    costs nothing to build at each query. Not in the estimator's ``__dict__`` either, so that
    ``predict`` leaves the estimator's attributes as they were (scikit-learn's
    ``check_dict_unchanged``) and its pickles stay the size of the fitted learner; the table holds
    the estimator weakly, so the kernels go with it.
    """

    def _component_kernels(self) -> Kernels:
        """The fitted components' fast evaluators, built on first use."""
        kernels = _KERNELS.get(self)
        if kernels is None:
            kernels = _KERNELS[self] = Kernels()
        return kernels


_KERNELS: weakref.WeakKeyDictionary[Any, Kernels] = weakref.WeakKeyDictionary()
