"""The recommended set-ups, built in one place: the structure-aware learners, exact from a few dozen movements.

The kinematic basis (27 products of {1, cos, sin} of three joints) with least squares
identifies each forward component exactly; ``InverseByForward`` inverts the two that are
inverses (tau and phi_0). Give the robot's joint limits so that the inversions answer inside
them: without, about 2% of answers on ``paper-psom`` put joint 4 past its limit, where the
wrist-flip solution inside it exists.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import Pipeline, make_pipeline

from decomposition import DecomposedIK, DirectIK
from learners.conditioned import ConditionedBasis
from learners.kinematic import InverseByForward, KinematicBasis

__all__ = ["exact_decomposition", "exact_direct", "residual_decomposition"]


def _basis(degree: int = 1, payload: bool = False) -> Pipeline:
    # With the payload: the basis times [1, w], w (kg) the last input (``learners.conditioned``).
    return make_pipeline(ConditionedBasis(degree) if payload else KinematicBasis(degree), LinearRegression())


def _limits(joint_limits: ArrayLike | None) -> NDArray[np.float64] | None:
    if joint_limits is None:
        return None
    limits = np.asarray(joint_limits, dtype=np.float64)
    if limits.shape != (6, 2):
        raise ValueError(f"joint_limits must have shape (6, 2) (low, high per joint, rad), got {limits.shape}")
    return limits


def exact_decomposition(joint_limits: ArrayLike | None = None, degree: int = 1, payload: bool = False) -> DecomposedIK:
    """``DecomposedIK`` with exact forward components, tau and phi_0 inverted numerically.

    Parameters
    ----------
    joint_limits : array-like, shape (6, 2), rad, optional
        The robot's (low, high) per joint, e.g. ``env.unwrapped.robot.geometry.joint_limits``.
    degree : int >= 1
        Harmonics of the basis (``KinematicBasis``): 1 is exact for any rigid arm (27 terms a
        component); 2 (125 terms) also follows errors that are smooth functions of the joints
        beyond the rigid class, such as compliance under gravity (``comparison calibration``).
    payload : bool
        The payload-aware decomposition (``DecomposedIK(payload_input=True)``): tau's forward model
        maps (theta, w) -> X* and Omega_0 (theta, w) -> rotation, each in the basis times [1, w]
        (``ConditionedBasis``), and tau searches theta with the query's payload w (kg) held
        (``InverseByForward(conditions=1)``); phi_0 and phi_0^-1 as without.

    Returns
    -------
    DecomposedIK
        Unfitted; train it with ``decomposition.train`` (partially overlapped: exact from 64
        movements on ``paper-psom``).
    """
    limits = _limits(joint_limits)
    arm, wrist = (None, None) if limits is None else (limits[:3], limits[3:])
    return DecomposedIK(
        tau=InverseByForward(_basis(degree, payload), limits=arm, conditions=int(payload)),
        phi0=InverseByForward(_basis(degree), limits=wrist),
        omega0=_basis(degree, payload),
        phi0_inverse=_basis(degree),
        normalize=False,  # the basis needs radians
        payload_input=payload,
    )


def exact_direct(joint_limits: ArrayLike | None = None) -> DirectIK:
    """The same basis over all six joints (729 terms) for the standard procedure, like for like."""
    return DirectIK(InverseByForward(_basis(), limits=_limits(joint_limits)), normalize=False)


def residual_decomposition(joint_limits: ArrayLike | None = None) -> DecomposedIK:
    """``exact_decomposition`` learning from the nominal model (``DecomposedIK(residual=True)``).

    Each forward model is the nominal arm's plus a correction in the kinematic basis. Once the
    basis is determined (64 movements on ``paper-psom``) it is the exact decomposition; below,
    the least-norm correction starts from the nominal arm instead of from nothing
    (``comparison calibration``).

    Parameters
    ----------
    joint_limits : array-like, shape (6, 2), rad, optional
        As for ``exact_decomposition``.

    Returns
    -------
    DecomposedIK
        Unfitted; ``decomposition.train`` gives it the robot's nominal description.
    """
    return exact_decomposition(joint_limits).set_params(residual=True)
