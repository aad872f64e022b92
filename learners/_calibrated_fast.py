"""``CalibratedIK.predict`` by the compiled kernel (:mod:`learners._calibrated_kernels`) where it applies.

It applies to a fitted ``CalibratedIK`` whose nominal arm has the OPW closed form
(``closed_form_`` an :class:`ik_env.closed_form.OPWStructure`: the PUMA 560 and the spherical-wrist
catalogue), with numba importable and :data:`ENABLED` on (the environment's ``PUMA_IK_COMPILED=0``
turns it off, as ``decomposition``'s; ``AdaptiveIK`` follows it). It runs the whole multi-start
search (the hint, the closed form's sixteen starts, the training samples; for a position beyond
the model's reach sphere the first of each only); a query no start solves gets the numpy path's
bounded refinement from the best answer, and a row whose damped system was singular the numpy
path from the start. Answers agree with the numpy path's to rounding
(``tests/test_adaptive_compiled.py``).
"""

from __future__ import annotations

import os
from operator import is_not
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ik_env import ArmGeometry, rotation_from_rotvec
from ik_env.closed_form import OPWStructure
from ik_env.kernels import opw_arrays  # the OPW closed form's arrays, shared with decomposition
from learners import _calibrated_kernels as kernels
from learners._calibrated_model import _CORRECTIONS, reach_sphere
from learners._calibrated_search import APART, INSET, MARGIN, SOLVED

__all__ = ["ENABLED", "chain_arrays", "compiled_answers", "search_arrays"]

ENABLED = os.environ.get("PUMA_IK_COMPILED", "1") != "0"
"""Whether ``CalibratedIK.predict`` and ``AdaptiveIK.predict`` may use the compiled kernels (numba must import too)."""

_EMPTY_HINT = np.zeros((1, 6))


def chain_arrays(geometry: ArmGeometry) -> tuple:
    """An arm's normalised chain as the kernels take it: base (4, 4), links (6, 4, 4), theta offset (6,) rad,
    tool translation (3,) m and tool rotation (3, 3)."""
    chain = (geometry.chain.base, geometry.chain.links, geometry.theta_offset, geometry.tool_translation)
    tool = rotation_from_rotvec(geometry.tool_rotation)[0]
    return (*(np.ascontiguousarray(a, dtype=np.float64) for a in chain), np.ascontiguousarray(tool))


def search_arrays(ik: Any) -> tuple[tuple, tuple] | None:
    """A fitted ``CalibratedIK``'s search as ``learners._calibrated_kernels.search`` takes it, or None.

    None where the kernel does not apply (module docstring). Built once per fit and setting
    (cached on ``ik``).

    Returns
    -------
    model : tuple
        The OPW arrays, the nominal and calibrated chains, the training box (low, high) rad, the
        training joints (N, 6) rad, the widened training box, the training features (N, 12) m,
        their starts (N, 6) rad inside the limits, ``n_starts``, the distance (rad) further
        starts keep from the others, and the reach sphere's centre (3,) m and radius (m).
    settings : tuple
        ``length_scale`` m/rad, the joint limits low and high (6,) rad, the starts' inset (6,) rad,
        the searches' ``max_iter`` and step tolerance (rad), the residual (m) that solves, and the
        closed form's corrections.
    """
    if not (ENABLED and kernels.AVAILABLE and type(getattr(ik, "closed_form_", None)) is OPWStructure):
        return None

    objects = (ik.calibrated_geometry_, ik.closed_form_, ik.training_range_, ik._joints, ik._tree, ik.nominal)
    values = (float(ik.length_scale), int(ik.max_iter), int(ik.n_starts))
    cached = getattr(ik, "_kernel_arrays", None)
    if cached is not None and cached[1] == values and not any(map(is_not, cached[0], objects)):
        return cached[2]
    width = ik.joint_high_ - ik.joint_low_
    limits = ik.nominal.joint_limits
    low, high = (np.ascontiguousarray(limits[:, k], dtype=np.float64) for k in (0, 1))
    inset = INSET * (high - low)
    joints = np.ascontiguousarray(ik._joints, dtype=np.float64)
    model = (
        opw_arrays(ik.closed_form_),
        chain_arrays(ik.nominal),
        chain_arrays(ik.calibrated_geometry_),
        tuple(np.asarray(a, dtype=np.float64) for a in (ik.training_range_.joint_low, ik.training_range_.joint_high)),
        joints,
        (ik.joint_low_ - MARGIN * width, ik.joint_high_ + MARGIN * width),
        np.ascontiguousarray(ik._tree.data, dtype=np.float64),
        np.clip(joints, low + inset, high - inset),
        int(ik.n_starts),
        float(APART),
        *reach_sphere(ik.calibrated_geometry_),
    )
    settings = (values[0], low, high, inset, values[1], float(ik._lm()["tol"]), float(SOLVED), int(_CORRECTIONS))
    ik._kernel_arrays = (objects, values, (model, settings))
    return ik._kernel_arrays[2]  # the same tuple at every call while it holds: its users cache on it


def compiled_answers(
    ik: Any, X: NDArray, hint: NDArray | None
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """The compiled kernel's answers (n, 6) rad to validated poses X (n, 12), and the rows it left.

    Parameters
    ----------
    ik : CalibratedIK
        Fitted.
    X : ndarray, shape (n, 12)
        Validated poses: position (m), then rotation row-major.
    hint : ndarray, shape (n, 6), rad, or None
        Validated hints.

    Returns
    -------
    joints : ndarray, shape (n, 6), rad
        Set in every row not in ``rest``.
    rest : ndarray of int, shape (m,)
        The rows for the numpy path: every row where the kernel does not apply.
    refine : ndarray of int, shape (k,)
        The rows searched from every start without an answer that solves them: their best answer
        is in ``joints``, for ``CalibratedIK``'s bounded refinement.
    cost : ndarray, shape (n,), m^2
        Each answer's squared residual.
    """
    n = len(X)
    arrays = search_arrays(ik)
    joints, cost = np.empty((n, 6)), np.full(n, np.inf)
    if arrays is None:
        return joints, np.arange(n), np.arange(0), cost
    status = np.empty(n, dtype=np.int64)
    given = _EMPTY_HINT if hint is None else np.ascontiguousarray(hint, dtype=np.float64)
    kernels.answer(*arrays, np.ascontiguousarray(X, dtype=np.float64), hint is not None, given, joints, cost, status)
    return joints, np.flatnonzero(status == kernels.FALL_BACK), np.flatnonzero(status == kernels.REFINE), cost
