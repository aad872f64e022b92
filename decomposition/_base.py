"""What both IK estimators share: pose inputs, parameter checks, scoring and tags."""

from __future__ import annotations

from numbers import Integral, Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, MetaEstimatorMixin, RegressorMixin
from sklearn.neighbors import KNeighborsRegressor
from sklearn.utils import Tags, get_tags
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from ik_env import orientation_five, real_array

__all__ = ["ORIENTATIONS", "PoseRegressor", "check_hint", "orientation_features", "split_poses", "validated_rows"]

ORIENTATIONS = ("five", "matrix")

REGRESSOR = [None, HasMethods(["fit", "predict"])]
MEMORY_CONSTRAINTS = {
    "orientation": [StrOptions(set(ORIENTATIONS))],
    "normalize": ["boolean"],
    "memory": [None, Interval(Integral, 1, None, closed="left")],
    "forget_radius": [Interval(Real, 0, None, closed="left")],
    "refit_every": [Interval(Real, 0, None, closed="neither")],
    "contradiction": [None, Interval(Real, 1, None, closed="left")],
}


def orientation_features(rotation: ArrayLike, orientation: str) -> NDArray[np.float64]:
    """Learner input for orientations (n, 3, 3): the paper's five elements, or all nine."""
    if orientation == "five":
        return orientation_five(rotation)
    return np.asarray(rotation).reshape(-1, 9)


def split_poses(X: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pose arrays (n, 12) as positions (n, 3) and rotations (n, 3, 3)."""
    return X[:, :3], X[:, 3:].reshape(-1, 3, 3)


def vector(name: str, value: Any, length: int) -> NDArray[np.float64]:
    """``value`` as a finite float (length,) array, or a ValueError naming ``name``."""
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a finite array of shape ({length},), got {value!r}")
    return array


def default_regressor(estimator: Any) -> Any:
    """The user's regressor, or the paper's 1-nearest neighbour."""
    return KNeighborsRegressor(n_neighbors=1) if estimator is None else estimator


def validated_rows(estimator: Any, X: Any) -> NDArray[np.float64] | None:
    """X as it is when it is what ``validate_data(estimator, X, reset=False)`` would return unchanged, else None.

    A finite, float64, 2-D ndarray with the fitted number of columns, for an estimator fitted
    without feature names: scikit-learn's checks cost about 0.2 ms a call, most of a single
    query's answer, and would return the array itself. Anything else (lists, frames, other
    dtypes, NaN) returns None, for ``validate_data`` to convert or to refuse with its own error.
    """
    if (
        type(X) is np.ndarray
        and X.dtype == np.float64
        and X.ndim == 2
        and X.shape[0] > 0
        and X.shape[1] == getattr(estimator, "n_features_in_", -1)
        and not hasattr(estimator, "feature_names_in_")
        and np.isfinite(X).all()
    ):
        return X
    return None


def check_hint(q_hint: Any, n: int, width: int) -> NDArray[np.float64] | None:
    """``q_hint`` as a finite float (n, width) array of joint angles (rad), or None when None.

    Raises
    ------
    TypeError
        For a value that is not an array of real numbers.
    ValueError
        For another shape, or non-finite values; both name the argument and the value.
    """
    if q_hint is None:
        return None
    if type(q_hint) is np.ndarray and q_hint.dtype == np.float64 and q_hint.shape == (n, width):
        hint = q_hint
    else:
        hint = real_array(q_hint, "q_hint", f"joint angles of shape ({n}, {width}) in rad")
        if hint.shape == (width,) and n == 1:
            hint = hint[None]
        if hint.shape != (n, width):
            raise ValueError(
                f"q_hint must be joint angles of shape ({n}, {width}) in rad (one row per query), "
                f"got shape {hint.shape}: {q_hint!r}"
            )
    if not np.isfinite(hint).all():
        raise ValueError(f"q_hint must be finite joint angles of shape ({n}, {width}) in rad, got {q_hint!r}")
    return hint


def _refuse_non_real(value: ArrayLike, name: str, expected: str) -> None:
    """Strings, bools and dates convert to floats silently: refuse them by name.

    Complex numbers are left to scikit-learn's validation, whose ValueError is the convention.
    """
    if value is not None and np.asarray(value).dtype.kind not in "iufc":
        real_array(value, name, expected)


class PoseRegressor(RegressorMixin, MetaEstimatorMixin, BaseEstimator):
    """Poses X (n, 12) (position in m, then the rotation row-major) -> joints (n, 6) rad."""

    def _check_params(self) -> None:
        """Every parameter against ``_parameter_constraints``, each failure a ValueError naming it."""
        self._validate_params()
        for name, constraints in self._parameter_constraints.items():
            integral = any(isinstance(c, Interval) and c.type is Integral for c in constraints)
            if integral and isinstance(getattr(self, name), bool | np.bool_):
                raise ValueError(f"The {name!r} parameter of {type(self).__name__} must be an int, got a bool")

    def _validate_training(
        self, X: ArrayLike, y: ArrayLike, reset: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        _refuse_non_real(X, "X", "poses (n, 12)")
        _refuse_non_real(y, "y", "joint angles (n, 6) in rad")
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, reset=reset, dtype=np.float64)
        if X.shape[1] != 12:
            raise ValueError(f"X must have 12 columns (position in m, then rotation row-major), got {X.shape[1]}")
        if y.ndim != 2 or y.shape[1] != 6:
            raise ValueError(f"y must be joint angles of shape (n, 6) in rad, got shape {y.shape}")
        return X, y

    def _validate_query(self, X: ArrayLike) -> NDArray[np.float64]:
        fitted = getattr(self, "__sklearn_is_fitted__", None)
        if fitted is None or not fitted():
            check_is_fitted(self)  # raises NotFittedError; asked only then, as it costs 50 us a call
        rows = validated_rows(self, X)
        if rows is not None:
            return rows
        _refuse_non_real(X, "X", "poses (n, 12)")
        return validate_data(self, X, reset=False, dtype=np.float64)

    def score(self, X: ArrayLike, y: ArrayLike, sample_weight: ArrayLike | None = None) -> float:
        """R^2 of the predicted joints, as for any scikit-learn regressor (higher is better).

        Pose errors are what matter for IK: ``decomposition.evaluate`` measures those on the robot.
        """
        return super().score(X, y, sample_weight=sample_weight)

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        regressor = default_regressor(getattr(self, "estimator", None))
        if hasattr(regressor, "__sklearn_tags__"):  # what the user's regressor says of itself carries over
            tags.non_deterministic = get_tags(regressor).non_deterministic
        tags.target_tags.single_output = False
        tags.target_tags.multi_output = True
        tags.target_tags.required = True
        return tags
