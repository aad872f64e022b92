"""Checks of the arrays users hand to the IK estimators: poses, joint hints, vectors.

Public so that every estimator of the project (``decomposition``'s and ``learners``') refuses
the same bad input with the same message, naming the argument, the value and what was expected.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env import real_array

__all__ = [
    "ROTATION_TOLERANCE",
    "check_hint",
    "check_rotations",
    "refuse_non_real",
    "sensed_cross_points",
    "unchanged_on_failure",
    "validated_rows",
    "vector",
]

ROTATION_TOLERANCE = 1e-6
"""A pose's rotation block must be orthonormal to this (max |R^T R - I|, |det R - 1|), as the env's targets."""


@contextmanager
def unchanged_on_failure(estimator: Any) -> Iterator[None]:
    """Put back every attribute of ``estimator`` as it was if the block raises: all-or-nothing fits.

    scikit-learn's ``validate_data(reset=True)`` sets ``n_features_in_`` before a fit's own checks
    can refuse the data, and a fit may set attributes before a later step fails; the block's error
    is raised again after the attributes are restored (the objects themselves, not copies).

    Parameters
    ----------
    estimator : object
        Whose ``__dict__`` the block may change.
    """
    kept = dict(vars(estimator))
    try:
        yield
    except BaseException:
        vars(estimator).clear()
        vars(estimator).update(kept)
        raise


def vector(name: str, value: Any, length: int) -> NDArray[np.float64]:
    """``value`` as a finite float array, or a ValueError naming ``name``.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : array-like, shape (length,)
        In the caller's units (rad for references).
    length : int

    Returns
    -------
    ndarray, shape (length,)
    """
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a finite array of shape ({length},), got {value!r}")
    return array


def sensed_cross_points(value: ArrayLike, n: int) -> NDArray[np.float64]:
    """Sensed cross-points as a finite float array, or a ValueError naming ``cross_points``.

    Parameters
    ----------
    value : array-like, shape (n, 3), m
    n : int
        The number of samples they belong to.

    Returns
    -------
    ndarray, shape (n, 3), m
    """
    cross = np.asarray(value, dtype=np.float64)
    if cross.shape != (n, 3) or not np.all(np.isfinite(cross)):
        raise ValueError(f"cross_points must be finite with shape ({n}, 3) in m, got shape {cross.shape}")
    return cross


def validated_rows(estimator: Any, X: Any, finite: bool = True) -> NDArray[np.float64] | None:
    """X as it is when it is what ``validate_data(estimator, X, reset=False)`` would return unchanged, else None.

    A finite, float64, 2-D ndarray with the fitted number of columns, for an estimator fitted
    without feature names: scikit-learn's checks cost about 0.2 ms a call, most of a single
    query's answer, and would return the array itself. Anything else (lists, frames, other
    dtypes, NaN) returns None, for ``validate_data`` to convert or to refuse with its own error.

    Parameters
    ----------
    estimator : estimator
        The fitted estimator the rows are a query of (its ``n_features_in_``).
    X : object
        The query, as the user gave it: poses (n, 12) for the IK estimators.
    finite : bool
        Check that every value is finite; ``False`` leaves it to the caller (a compiled kernel that
        reads every value anyway, and hands a non-finite query back to ``validate_data``).

    Returns
    -------
    ndarray, shape (n, n_features_in_), or None
        ``X`` itself (not a copy) when it passes, else None.
    """
    if (
        type(X) is np.ndarray
        and X.dtype == np.float64
        and X.ndim == 2
        and X.shape[0] > 0
        and X.shape[1] == getattr(estimator, "n_features_in_", -1)
        and not hasattr(estimator, "feature_names_in_")
        and (not finite or np.isfinite(X).all())
    ):
        return X
    return None


def check_hint(
    q_hint: Any, n: int, width: int, limits: NDArray[np.float64] | None = None
) -> NDArray[np.float64] | None:
    """``q_hint`` as a finite float (n, width) array of joint angles (rad), or None when None.

    Parameters
    ----------
    q_hint : array-like, shape (n, width) or (width,) when n is 1, rad, or None
        A guess of each query's answer, as the user gave it.
    n : int
        The number of queries.
    width : int
        The number of joints per answer (6 for a whole arm).
    limits : ndarray, shape (width, 2), rad, optional
        Joint limits (low, high) the hint must lie within.

    Returns
    -------
    ndarray, shape (n, width), rad, or None
        ``q_hint`` itself where it is a float64 array of that shape already, else a new array;
        None for None.

    Raises
    ------
    TypeError
        For a value that is not an array of real numbers.
    ValueError
        For another shape, non-finite values or values outside ``limits``; each names the argument
        and the value.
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
    if limits is not None:
        beyond = (hint < limits[:, 0]) | (hint > limits[:, 1])
        if beyond.any():
            row, joint = (int(i) for i in np.argwhere(beyond)[0])
            raise ValueError(
                f"q_hint must lie inside the joint limits {np.round(limits, 4).tolist()} rad, got "
                f"q_hint[{row}, {joint}] = {hint[row, joint]!r} (joint {joint + 1})"
            )
    return hint


def refuse_non_real(value: ArrayLike, name: str, expected: str) -> None:
    """Strings, bools and dates convert to floats silently: refuse them by name.

    Complex numbers are left to scikit-learn's validation, whose ValueError is the convention.

    Parameters
    ----------
    value : array-like or None
        The argument as the user gave it; None passes.
    name : str
        The argument's name, for the error.
    expected : str
        What it should be, in words (for instance "poses of shape (n, 12)"), for the error.

    Raises
    ------
    TypeError
        For strings, bools, dates and any other values whose array is not of numbers (nor None).
    """
    if value is not None and np.asarray(value).dtype.kind not in "iufc":
        real_array(value, name, expected)


def check_rotations(X: NDArray[np.float64], name: str = "X", tolerance: float = ROTATION_TOLERANCE) -> None:
    """Refuse pose rows (n, 12) whose rotation block (columns 3-11, row-major) is no rotation matrix.

    Parameters
    ----------
    X : ndarray, shape (n, 12)
        Poses: position (m), then the rotation row-major, already validated as finite floats.
    name : str
        The argument's name, for the error.
    tolerance : float
        The largest max |R^T R - I| and |det R - 1| accepted.

    Raises
    ------
    ValueError
        Naming the first bad row, its rotation block and how far it is from a rotation.
    """
    R = X[:, 3:].reshape(-1, 3, 3)
    drift = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    bad = ~((drift <= tolerance) & (np.abs(det - 1.0) <= tolerance))
    if bad.any():
        row = int(np.argmax(bad))
        raise ValueError(
            f"{name}[{row}, 3:] must be a rotation matrix, row-major (orthonormal within {tolerance:g}, det +1), "
            f"got max |R^T R - I| = {drift[row]:.3g} and det {det[row]:.6g}: {np.round(R[row], 6).tolist()}"
        )


def pose_training_data(
    estimator: Any, X: ArrayLike, y: ArrayLike, reset: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Training poses and joints of a pose-to-joints estimator, checked, as float64.

    Parameters
    ----------
    estimator : scikit-learn estimator
        Records ``n_features_in_`` (``reset``) or checks the width against it.
    X : array-like, shape (n, 12)
        Poses: position (m), then the rotation row-major; each rotation block proper.
    y : array-like, shape (n, 6), rad
        Joints.
    reset : bool
        A first fit (True) or more data (False).

    Returns
    -------
    X : ndarray, shape (n, 12)
    y : ndarray, shape (n, 6), rad

    Raises
    ------
    ValueError
        Naming ``X`` or ``y`` and what was expected.
    """
    from sklearn.utils.validation import validate_data

    refuse_non_real(X, "X", "poses (n, 12)")
    refuse_non_real(y, "y", "joint angles (n, 6) in rad")
    with unchanged_on_failure(estimator):  # a refused X must not leave its width in n_features_in_
        X, y = validate_data(estimator, X, y, multi_output=True, y_numeric=True, reset=reset, dtype=np.float64)
        if X.shape[1] != 12:
            raise ValueError(f"X must have 12 columns (position in m, then rotation row-major), got {X.shape[1]}")
        if y.ndim != 2 or y.shape[1] != 6:
            raise ValueError(f"y must be joint angles of shape (n, 6) in rad, got shape {y.shape}")
        check_rotations(X, "X")
    return X, y


def pose_queries(estimator: Any, X: ArrayLike) -> NDArray[np.float64]:
    """Query poses of a fitted pose-to-joints estimator, checked, as float64.

    Parameters
    ----------
    estimator : scikit-learn estimator
        Fitted (``NotFittedError`` otherwise).
    X : array-like, shape (n, 12)
        Poses: position (m), then the rotation row-major; each rotation block proper.

    Returns
    -------
    ndarray, shape (n, 12)

    Raises
    ------
    ValueError
        Naming ``X`` and what was expected.
    """
    from sklearn.utils.validation import check_is_fitted, validate_data

    fitted = getattr(estimator, "__sklearn_is_fitted__", None)
    if fitted is None or not fitted():
        check_is_fitted(estimator)  # raises NotFittedError; asked only then, as it costs 50 us a call
    rows = validated_rows(estimator, X)
    if rows is None:
        refuse_non_real(X, "X", "poses (n, 12)")
        rows = validate_data(estimator, X, reset=False, dtype=np.float64)
    check_rotations(rows, "X")
    return rows
