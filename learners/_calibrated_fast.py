"""``CalibratedIK.predict`` by the compiled kernel (:mod:`learners._calibrated_kernels`) where it applies.

It applies to a fitted ``CalibratedIK`` whose nominal arm has the OPW closed form
(``closed_form_`` an :class:`ik_env.closed_form.OPWStructure`: the PUMA 560 and the spherical-wrist
catalogue), with numba importable and ``learners._adaptive_fast.ENABLED`` on (the environment's
``PUMA_IK_COMPILED=0`` turns both off). It answers a query its hint or one of the closed form's
sixteen starts solves; the numpy path answers the others from the start, so answers agree with
the numpy path's to rounding (``tests/test_adaptive_compiled.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ik_env.closed_form import OPWStructure, invert
from learners import _adaptive_fast
from learners import _calibrated_kernels as kernels
from learners._adaptive_fast import chain_arrays

__all__ = ["compiled_answers", "opw_arrays"]

_EMPTY_HINT = np.zeros((1, 6))


def opw_arrays(structure: OPWStructure) -> tuple:
    """``OPWStructure``'s fields as :func:`learners._calibrated_kernels.opw_solve` takes them."""
    lengths = np.array([structure.a1, structure.a2, structure.b, structure.c2, structure.c3], dtype=np.float64)
    return (
        lengths,
        np.ascontiguousarray(invert(structure.base)),
        np.ascontiguousarray(invert(structure.flange)),
        *(np.asarray(a, dtype=np.float64) for a in (structure.signs, structure.offsets, structure.theta_offset)),
    )


def _arrays(ik: Any) -> tuple:
    """The kernel's arrays of a fitted ``CalibratedIK``, built once per fit (cached on ``ik``)."""
    key = (ik.calibrated_geometry_, ik.closed_form_, ik.training_range_, ik._joints, ik.nominal)
    cached = getattr(ik, "_kernel_arrays", None)
    if cached is not None and all(a is b for a, b in zip(cached[0], key, strict=True)):
        return cached[1]
    width = ik.joint_high_ - ik.joint_low_
    from learners.calibration import _MARGIN  # calibration imports this module

    arrays = (
        opw_arrays(ik.closed_form_),
        chain_arrays(ik.nominal),
        chain_arrays(ik.calibrated_geometry_),
        (np.asarray(ik.training_range_.joint_low, dtype=np.float64), np.asarray(ik.training_range_.joint_high)),
        np.ascontiguousarray(ik._joints, dtype=np.float64),
        (ik.joint_low_ - _MARGIN * width, ik.joint_high_ + _MARGIN * width),
    )
    ik._kernel_arrays = (key, arrays)
    return arrays


def compiled_answers(
    ik: Any, X: NDArray, hint: NDArray | None, inset: NDArray
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The compiled kernel's answers (n, 6) rad to validated poses X (n, 12), and the rows (m,) it left.

    Parameters
    ----------
    ik : CalibratedIK
        Fitted.
    X : ndarray, shape (n, 12)
        Validated poses: position (m), then rotation row-major.
    hint : ndarray, shape (n, 6), rad, or None
        Validated hints.
    inset : ndarray, shape (6,), rad
        How far inside the joint limits a start begins.

    Returns
    -------
    joints : ndarray, shape (n, 6), rad
        Set in every row not in ``rest``.
    rest : ndarray of int, shape (m,)
        The rows for the numpy path: every row where the kernel does not apply.
    """
    n = len(X)
    joints = np.empty((n, 6))
    if not (_adaptive_fast.ENABLED and kernels.AVAILABLE and type(ik.closed_form_) is OPWStructure):
        return joints, np.arange(n)
    from learners._calibrated_model import _CORRECTIONS
    from learners.calibration import _SOLVED  # calibration imports this module

    limits = ik.nominal.joint_limits
    status = np.empty(n, dtype=np.int64)
    kernels.answer(
        *_arrays(ik),
        float(ik.length_scale),
        np.ascontiguousarray(X, dtype=np.float64),
        hint is not None,
        _EMPTY_HINT if hint is None else np.ascontiguousarray(hint, dtype=np.float64),
        np.ascontiguousarray(limits[:, 0], dtype=np.float64),
        np.ascontiguousarray(limits[:, 1], dtype=np.float64),
        np.ascontiguousarray(inset, dtype=np.float64),
        int(ik.max_iter),
        ik._lm()["tol"],
        _SOLVED,
        _CORRECTIONS,
        joints,
        status,
    )
    return joints, np.flatnonzero(status != kernels.ANSWERED)
