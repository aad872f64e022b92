"""The wrist check: do the last three joint axes cross at one point, as the decomposition assumes?

An arm whose last three axes meet (a spherical wrist) has one cross-point X*, fixed in the
flange frame. From its description, ``geometry.wrist_offset`` says how far the axes miss each
other; from the data, the movements that hold the arm at theta_0 should share one cross-point,
and their least-squares misfit (:func:`wrist_residual`) measures the offset. ``DecomposedIK``
warns once (``WristOffsetWarning``) when either says the wrist is not spherical.
"""

from __future__ import annotations

import warnings

import numpy as np

from decomposition.cross_point import fixed_arm_residual
from decomposition.records import Records
from ik_env import ArmGeometry

__all__ = ["WRIST_RESIDUAL_TOLERANCE", "WristOffsetWarning", "check_wrist", "wrist_residual", "wrist_warning"]

WRIST_RESIDUAL_TOLERANCE = 1e-4
"""Suggested bound (m) on :func:`wrist_residual` below which the wrist counts as spherical.

Noise-free poses of a spherical wrist give 1e-15 m; sensor noise of standard deviation s (m)
adds about s. A warning above it should quote the measured residual.
"""


def wrist_residual(records: Records) -> float | None:
    """The wrist check on a learner's records: :func:`fixed_arm_residual` of the arm-held movements.

    Parameters
    ----------
    records : Records
        Movements; those with ``held == "arm"`` (theta at theta_0, only the wrist moving, as in
        the partially overlapped strategy's first phase) are used.

    Returns
    -------
    float or None
        The RMS misfit (m), or None when fewer than three movements held the arm (nothing to
        measure: the offset then comes from arbitrary samples, a sensor or the nominal model).
    """
    arm = np.flatnonzero(records.held == "arm")
    if len(arm) < 3:
        return None
    return fixed_arm_residual(records.pose.position[arm], records.pose.rotation[arm])


class WristOffsetWarning(UserWarning):
    """The arm's last three axes do not cross at one point: the decomposition is approximate."""


_WRIST_DESCRIBED = 1e-6  # m
_WRIST_MEASURED = 1e-3  # m


def check_wrist(records: Records, nominal: ArmGeometry) -> float | None:
    """Warn (``WristOffsetWarning``) when the last three axes miss a common point; returns the measured misfit.

    The nominal description's ``wrist_offset`` is exact, so any offset above 1e-6 m warns; the
    misfit measured on the records (:func:`wrist_residual`) carries sensor noise (about its
    standard deviation), so only one above 1 mm, ten times the noise the experiments use, does.

    Returns
    -------
    float or None, m
        :func:`wrist_residual` of the records.
    """
    measured = wrist_residual(records)
    described = float(nominal.wrist_offset)
    if described > _WRIST_DESCRIBED:
        warnings.warn(wrist_warning(described), WristOffsetWarning, stacklevel=4)
    elif measured is not None and measured > _WRIST_MEASURED:
        warnings.warn(wrist_warning(measured), WristOffsetWarning, stacklevel=4)
    return measured


def wrist_warning(residual: float) -> str:
    """The one-time warning for a wrist whose axes miss a common point by ``residual`` (m).

    Parameters
    ----------
    residual : float, m
        The measured misfit, from :func:`wrist_residual` (or ``geometry.wrist_offset``).

    Returns
    -------
    str
    """
    return (
        f"the last three joint axes do not cross at one point: the wrist cross-point fits the movements only to "
        f"{residual * 1e3:.3g} mm (RMS; a spherical wrist fits to rounding and sensor noise). The decomposition "
        "becomes approximate: the cross-point X* = X - Omega t that its components learn from is off by about "
        "that much and moves with the wrist joints, which bounds how precise its answers can get however many "
        "movements are spent (a direct learner, DirectIK, has no such bound)."
    )
