"""``AdaptiveIK.predict``'s answers: the calibrated start, then the fixed point on the corrected model.

By the compiled kernel (:func:`learners._adaptive_kernels.fixed_point`: ``CalibratedIK``'s search,
then the fixed point, in one call) where ``CalibratedIK``'s kernels apply
(``learners._calibrated_fast.ENABLED``, an OPW nominal arm), else by numpy: ``CalibratedIK.predict``,
then :func:`numpy_fixed_point`, the same steps batched. A row the kernel hands back (a calibrated
search it leaves unsolved, which the numpy path refines by scipy, or a singular damped system) is
answered by the numpy path from the start. Both agree to 1e-9 rad (``tests/test_adaptive_compiled.py``).
"""

from __future__ import annotations

from operator import is_not
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition.self_check import pose_misfit
from decomposition.validation import ROTATION_TOLERANCE, check_hint, validated_rows
from ik_env import geodesic_angle, rotation_from_rotvec
from learners._calibrated_fast import chain_arrays, search_arrays
from learners._chain_kernels import ANSWERED
from learners._error_model import _left_jacobian, _rigid
from learners._packed_kernels import LEAVES, adaptive_query, pack

__all__ = ["corrected_answers", "fast_answers", "model_arrays", "numpy_fixed_point", "packed_model"]


# Fixed-point iterations of the IK: each divides the correction's error by about 1e3 (mm of
# correction varying by mm per rad, against a metre-scale arm), less near a singularity; they stop
# once the correction no longer changes (1e-13 m, rounding), at most this many.
MAX_ITERATIONS = 10
SETTLED = 1e-13

_NO_HINT = np.zeros((1, 6))


def model_arrays(ik: Any) -> tuple:
    """A fitted ``AdaptiveIK``'s model as the kernel's arrays, built once per fit (cached on ``ik``).

    Returns
    -------
    tuple
        ``calibrated`` (the calibrated chain's base (4, 4), links (6, 4, 4), theta offset (6,) rad,
        tool translation (3,) m and rotation (3, 3)), ``error`` (the error model's nominal chain,
        its error transforms (7, 4, 4), their rotations' updates as angular velocities (7, 3) rad,
        their translations (7, 3) m, and layer 2's geometric update (48,)), ``structure`` (compliance on, its 90
        coefficients, gravity (3,) m/s^2, the harmonics K and their amplitudes (6, K, 2) rad),
        ``correction`` (layer 3's degree and coefficients, transposed: (6, terms)) and ``flags`` (3,) bool:
        which of the three parts there are.
    """
    layers = ik._layers
    calibration = layers.calibration
    key = (layers, calibration.parameters_, calibration.calibrated_geometry_)
    cached = getattr(ik, "_kernel_arrays", None)
    if cached is not None and not any(map(is_not, cached[0], key)):  # C-level: 1 us less than a generator
        return cached[1]
    calibrated = chain_arrays(calibration.calibrated_geometry_)
    p, model = calibration.parameters_, layers.error_model
    pieces = [(p[6 + 6 * k : 9 + 6 * k], p[9 + 6 * k : 12 + 6 * k]) for k in range(7)]
    update = np.asarray(layers.update * calibration.identifiable_, dtype=np.float64)
    error = (
        np.array(model.base, dtype=np.float64),
        np.array(model.links, dtype=np.float64),
        np.asarray(model.theta_offset + p[:6], dtype=np.float64),
        np.stack([_rigid(t, r) for t, r in pieces]),
        # Each error rotation's update as an angular velocity in its frame: J_l(r) times the update.
        np.stack([_left_jacobian(r) @ update[9 + 6 * k : 12 + 6 * k] for k, (_, r) in enumerate(pieces)]),
        np.stack([np.array(t, dtype=np.float64) for t, _ in pieces]),
        update,
    )
    structured = layers.structured
    width = 90 if layers.compliance else 0
    coef = np.zeros(90) if structured is None or not layers.compliance else structured[:90]
    waves = (
        np.zeros((6, 0, 2)) if structured is None else structured[width:].reshape(6, int(layers.harmonics), 2).copy()
    )
    structure = (
        bool(layers.compliance),
        np.ascontiguousarray(coef, dtype=np.float64),
        np.ascontiguousarray(layers.gravity, dtype=np.float64),
        int(waves.shape[1]),
        np.ascontiguousarray(waves, dtype=np.float64),
    )
    smooth = np.zeros((6, 1)) if layers.correction is None else np.ascontiguousarray(layers.correction.T)
    flags = np.array([bool(layers.update.any()), structured is not None, layers.correction is not None])
    arrays = (calibrated, error, structure, (int(layers.degree), smooth), flags)
    ik._kernel_arrays = (key, arrays)
    return arrays


def packed_model(ik: Any) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """A fitted ``AdaptiveIK``'s whole model packed for :func:`learners._packed_kernels.adaptive_query`, or None.

    None where ``CalibratedIK``'s kernels do not apply (``learners._calibrated_fast.search_arrays``).
    Built once per fit and setting (cached on ``ik``, with the two tuples it packs).
    """
    search = search_arrays(ik.calibration_)
    if search is None:
        return None
    corrected = model_arrays(ik)
    cached = getattr(ik, "_packed_arrays", None)
    if cached is not None and cached[0] is search and cached[1] is corrected:
        return cached[2]
    packed = pack((*search, corrected, (MAX_ITERATIONS, SETTLED)))
    if len(packed[1]) != LEAVES:  # the layout adaptive_query reads
        raise RuntimeError(f"AdaptiveIK's kernel model has {len(packed[1])} arrays and numbers, not {LEAVES}")
    ik._packed_arrays = (search, corrected, packed)
    return packed


def fast_answers(ik: Any, X: Any, payload: Any, q_hint: Any) -> tuple[NDArray, NDArray] | None:
    """``AdaptiveIK.predict``'s joints (n, 6) rad and self-checks (n,) m in one compiled call, or None.

    The arguments as the user gave them. None, for ``predict``'s numpy-side checks to refuse or
    convert them, where X is not already a finite float64 (n, 12) array (as
    ``decomposition.validation.validated_rows`` asks), the hint or the payload is refused, a rotation
    block is not clearly proper (:func:`learners._packed_kernels.proper_rotations`), or the kernels
    do not apply: a valid query costs none of the numpy checks (30 us of a 50 us answer).
    """
    # Finiteness is proper_rotations' check, in the kernel (1.5 us).
    rows = validated_rows(getattr(ik, "calibration_", None), X, finite=False)
    if rows is None:
        return None
    packed = packed_model(ik)
    if packed is None:
        return None
    try:
        hint = check_hint(q_hint, len(rows), 6, ik.nominal.joint_limits)
        mass = np.zeros(len(rows)) if payload is None else ik._payload(payload, len(rows), ik.payload_input_)
    except (TypeError, ValueError):  # refused by the numpy path, after its checks of X
        return None
    return _compiled(ik, packed, rows, hint, mass, ROTATION_TOLERANCE)


def corrected_answers(ik: Any, X: NDArray, hint: NDArray | None, mass: NDArray) -> tuple[NDArray, NDArray]:
    """Joints (n, 6) rad putting ``ik``'s corrected model at validated poses X (n, 12), and their self-checks (n,) m.

    Parameters
    ----------
    ik : AdaptiveIK
        Fitted.
    X : ndarray, shape (n, 12)
        Validated poses: position (m), then rotation row-major.
    hint : ndarray, shape (n, 6), rad, or None
        Validated hints (``decomposition.validation.check_hint``).
    mass : ndarray, shape (n,), kg
        Each answer's payload.
    """
    packed = packed_model(ik)
    if packed is None:
        return numpy_fixed_point(ik, X, ik.calibration_.predict(X, q_hint=hint), mass)
    answered = _compiled(ik, packed, X, hint, mass, np.inf)  # validated: no rotation is refused
    return answered if answered is not None else numpy_fixed_point(ik, X, ik.calibration_.predict(X, hint), mass)


def _compiled(
    ik: Any, packed: tuple, X: NDArray, hint: NDArray | None, mass: NDArray, tolerance: float
) -> tuple[NDArray, NDArray] | None:
    """The packed kernel's answers, the rows it hands back by the numpy path; None where it refuses a pose."""
    n = len(X)
    joints, residual, status = np.empty((n, 6)), np.empty(n), np.empty(n, dtype=np.int64)
    given = _NO_HINT if hint is None else np.ascontiguousarray(hint, dtype=np.float64)
    X = np.ascontiguousarray(X, dtype=np.float64)
    mass = np.ascontiguousarray(mass, dtype=np.float64)
    handed = adaptive_query(*packed, tolerance, X, hint is not None, given, mass, joints, residual, status)
    if handed < 0:
        return None
    if handed:
        # Rows handed back (a calibrated search left unsolved): the numpy path's steps from the start.
        back = np.flatnonzero(status != ANSWERED)
        start = ik.calibration_.predict(X[back], q_hint=None if hint is None else hint[back])
        joints[back], residual[back] = numpy_fixed_point(ik, X[back], start, mass[back])
    return joints, residual


def numpy_fixed_point(ik: Any, X: NDArray, start: NDArray, mass: NDArray) -> tuple[NDArray, NDArray]:
    """:func:`corrected_answers` by numpy: the calibrated model asked for the query moved by minus the correction."""
    calibration, layers = ik.calibration_, ik._layers
    target_position, target_rotation = X[:, :3], X[:, 3:].reshape(-1, 3, 3)
    joints, previous = start, np.zeros((len(X), 6))
    for _ in range(MAX_ITERATIONS):
        delta = layers.delta(joints, mass)
        if np.abs(delta - previous).max(initial=0.0) < SETTLED:
            break  # delta is the correction at these joints
        previous = delta
        moved = np.concatenate(
            [
                target_position - delta[:, :3],
                (rotation_from_rotvec(-delta[:, 3:] / ik.length_scale) @ target_rotation).reshape(-1, 9),
            ],
            axis=1,
        )
        joints = calibration.predict(moved, q_hint=joints)
    else:
        delta = layers.delta(joints, mass)
    reached = ik._corrected(joints, delta)
    residual = pose_misfit(
        np.linalg.norm(reached.position - target_position, axis=1),
        geodesic_angle(reached.rotation, target_rotation),
    )
    return joints, residual
