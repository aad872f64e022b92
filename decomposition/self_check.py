"""What an answer's self-check means, and what a failed one does.

Every IK estimator with a forward model of its own (the decomposition's forward components, a
calibrated model, a PSOM's map) can predict the pose its answer reaches and compare it with the
query, without the robot: ``predict(X, return_residual=True)`` returns that misfit with the
answers. One number per answer, in metres:

    residual = max(|X_model(q) - X|, ORIENTATION_LENGTH * angle(R_model(q), R)),

so that ``residual <= 1e-3`` is exactly "within 1 mm and 0.01 rad", the default success
tolerance of ``decomposition.evaluate``. NaN where the estimator has no forward model for part
of the pose (for instance a decomposition whose tau is a nearest-neighbour table: no position
model), never a made-up zero.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "FAILURE_POLICIES",
    "ORIENTATION_LENGTH",
    "TOLERANCE",
    "SelfCheckError",
    "SelfCheckWarning",
    "apply_failure_policy",
    "pose_misfit",
]

ORIENTATION_LENGTH = 0.1
"""m/rad: an orientation misfit counts as this lever arm's displacement (0.01 rad as 1 mm)."""

TOLERANCE = 1e-3
"""m: the default self-check tolerance, 1 mm and (through ``ORIENTATION_LENGTH``) 0.01 rad."""

FAILURE_POLICIES = ("warn", "raise", "nan")
"""What an estimator does with answers whose self-check fails (its ``on_failure`` parameter)."""


class SelfCheckWarning(UserWarning):
    """Some answers' own model misses the query by more than the tolerance (they are returned)."""


class SelfCheckError(ValueError):
    """Some answers' own model misses the query by more than the tolerance (``on_failure="raise"``)."""


def pose_misfit(position_error_m: ArrayLike, angle_rad: ArrayLike) -> NDArray[np.float64]:
    """The self-check residual (n,) m from position misfits (n,) m and orientation misfits (n,) rad.

    NaN in either stays NaN: an unknown part of the pose is not a good one.

    Parameters
    ----------
    position_error_m : array-like, shape (n,), m
        Distances between the positions an answer's model reaches and the queries'.
    angle_rad : array-like, shape (n,), rad
        Angles between the orientations it reaches and the queries'.

    Returns
    -------
    ndarray, shape (n,), m
        max(position error, ``ORIENTATION_LENGTH`` * angle), NaN where either is NaN.
    """
    position = np.asarray(position_error_m, dtype=np.float64)
    angle = np.asarray(angle_rad, dtype=np.float64)
    misfit = np.maximum(position, ORIENTATION_LENGTH * angle)
    return np.where(np.isnan(position) | np.isnan(angle), np.nan, misfit)


def apply_failure_policy(
    joints: NDArray[np.float64], residual: NDArray[np.float64], tolerance: float, policy: str, owner: str
) -> NDArray[np.float64]:
    """The answers (n, 6) rad after ``policy`` for those whose residual (n,) m exceeds ``tolerance``.

    NaN residuals (no forward model) never fail.

    Parameters
    ----------
    joints : ndarray, shape (n, 6), rad
        The answers.
    residual : ndarray, shape (n,), m
        Their self-checks (:func:`pose_misfit`).
    tolerance : float, m
        The residual above which an answer fails.
    policy : {"warn", "raise", "nan"}
        ``"warn"``: the answers are kept (the most consistent found) and one ``SelfCheckWarning``
        says how many failed; ``"raise"``: a ``SelfCheckError``; ``"nan"``: their rows become NaN.
    owner : str
        The estimator's name, which the message starts with.

    Returns
    -------
    ndarray, shape (n, 6), rad
        ``joints`` itself, or (``"nan"``, some failed) a copy with the failed rows NaN.

    Raises
    ------
    SelfCheckError
        With ``policy="raise"``, when some answer fails.

    Warns
    -----
    SelfCheckWarning
        With ``policy="warn"``, once, when some answer fails.
    """
    if len(residual) == 1 and not residual[0] > tolerance:  # one query in a control loop: no array ufuncs
        return joints
    failed = residual > tolerance
    if not failed.any():
        return joints
    n, worst = int(failed.sum()), float(np.nanmax(residual))
    message = (
        f"{owner}: {n} of {len(joints)} answers miss their pose by more than {1000 * tolerance:g} mm "
        f"(or {tolerance / ORIENTATION_LENGTH:g} rad) by the learner's own model, worst {1000 * worst:.3g} mm; "
        f"predict(X, return_residual=True) gives each answer's misfit"
    )
    if policy == "raise":
        raise SelfCheckError(message)
    if policy == "nan":
        joints = joints.copy()
        joints[failed] = np.nan
        return joints
    warnings.warn(message, SelfCheckWarning, stacklevel=3)
    return joints
