"""Compiled kernels of the OPW closed form and of the 3x3 arithmetic the IK kernels share.

The IK estimators answer one query in microseconds by numba kernels that work on scalars
(``decomposition._kernels``, ``learners._calibrated_kernels``). Two of their pieces belong to the
arm, not to a learner, and live here so that both packages call the same code:

- :func:`opw_solve`: :meth:`ik_env.OPWStructure.solve` of one tool pose, its eight solutions
  written out per branch (:func:`opw_branch`; :func:`opw_arm` the arm joints alone,
  :func:`opw_wrists` a branch and its flip at once), with ``joint4 = 0`` at the wrist singularity;
- the 3x3 pieces of a damped least-squares step and of a rotation: :func:`solve3` (LU with
  partial pivoting, as LAPACK's ``gesv``), :func:`product3`, :func:`determinant3`,
  :func:`project_to_so3` (the polar factor, ``ik_env.project_to_so3``) and
  :func:`geodesic_angle` (``ik_env.geodesic_angle``).

Every function takes float64 arrays and writes its results into arrays it is given (no
allocation in the closed form). Compiled by numba with ``cache=True`` where numba imports
(:data:`AVAILABLE`); without it they stay plain Python over numpy arrays, with the same
arithmetic (``tests/test_kernels.py`` runs both against ``ik_env.closed_form``). numba checks a
cached caller against its own source file only: after editing this module, clear the
``__pycache__`` of the packages whose kernels call it. Importing ``ik_env`` does not import this
module (nor numba).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from ik_env.closed_form import OPWStructure, invert

__all__ = [
    "AVAILABLE",
    "OPWArrays",
    "determinant3",
    "geodesic_angle",
    "jit",
    "model_frame",
    "opw_arm",
    "opw_arrays",
    "opw_branch",
    "opw_solve",
    "opw_wrists",
    "product3",
    "project_to_so3",
    "solve3",
]

Function = TypeVar("Function", bound=Callable[..., Any])
Array = NDArray[np.float64]
OPWArrays = tuple[Array, Array, Array, Array, Array, Array]
"""An ``OPWStructure`` as the kernels take it (:func:`opw_arrays`)."""

try:
    import numba

    AVAILABLE = True
    """Whether numba compiles these kernels (else they run as plain Python)."""
    _njit: Any = numba.njit(cache=True, nogil=True)
except ImportError:  # the estimators' numpy paths answer instead
    AVAILABLE = False
    _njit = None


def jit(function: Function) -> Function:
    """``function`` compiled by numba (``njit(cache=True, nogil=True)``), or itself without numba.

    Parameters
    ----------
    function : callable
        Written for numba's nopython mode: scalars, float64 arrays, tuples of them.

    Returns
    -------
    callable
        The compiled dispatcher, called as ``function`` is.
    """
    return function if _njit is None else _njit(function)


_TINY = np.finfo(np.float64).tiny
_SINGULAR = 1e-10  # ik_env.closed_form's: |sin t5| below which joint 4 is set, not measured


def opw_arrays(structure: OPWStructure) -> OPWArrays:
    """An ``OPWStructure`` as :func:`opw_solve` takes it.

    Parameters
    ----------
    structure : OPWStructure

    Returns
    -------
    tuple of ndarray
        The lengths (a1, a2, b, c2, c3) (5,) m, the inverse of the base (4, 4) and of the flange
        (4, 4) transforms, and the signs (6,), offsets (6,) rad and theta offset (6,) rad.
    """
    lengths = np.array([structure.a1, structure.a2, structure.b, structure.c2, structure.c3], dtype=np.float64)
    return (
        lengths,
        np.ascontiguousarray(invert(structure.base), dtype=np.float64),
        np.ascontiguousarray(invert(structure.flange), dtype=np.float64),
        *(np.ascontiguousarray(a, dtype=np.float64) for a in (structure.signs, structure.offsets)),
        np.ascontiguousarray(structure.theta_offset, dtype=np.float64),
    )


@jit
def _mul4(A: Array, B: Array, out: Array) -> None:
    """out (4, 4) = A B for rigid transforms (the last row (0, 0, 0, 1))."""
    for a in range(3):
        for b in range(4):
            out[a, b] = A[a, 0] * B[0, b] + A[a, 1] * B[1, b] + A[a, 2] * B[2, b]
        out[a, 3] += A[a, 3]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@jit
def model_frame(opw: OPWArrays, T: Array, model: Array) -> None:
    """model (4, 4) = B^-1 T F^-1: the tool pose T (4, 4) in the frames of the OPW model.

    Parameters
    ----------
    opw : tuple of ndarray
        :func:`opw_arrays`.
    T : ndarray, shape (4, 4)
        The tool pose (position in m).
    model : ndarray, shape (4, 4)
        Written.
    """
    half = np.empty((4, 4))
    _mul4(opw[1], T, half)
    _mul4(half, opw[2], model)


@jit
def _arm(opw: OPWArrays, model: Array, i: int) -> tuple[float, float, float, bool]:
    """The model angles t1, t2, t3 of branch i (0-7) of a pose in the model frame, and whether it is in reach."""
    lengths = opw[0]
    a1, a2, b, c2, c3 = lengths[0], lengths[1], lengths[2], lengths[3], lengths[4]
    cx, cy, cz = model[0, 3], model[1, 3], model[2, 3]
    # The paper's n_x1, and the distance s from joint 2 to the wrist centre, in front of axis 1 or behind.
    nx1 = math.sqrt(max(cx * cx + cy * cy - b * b, 0.0)) - a1
    k2 = a2 * a2 + c3 * c3
    k = math.sqrt(k2)
    azimuth, lateral = math.atan2(cy, cx), math.atan2(b, nx1 + a1)
    arm = i % 4
    reach = nx1 if arm < 2 else nx1 + 2.0 * a1
    s = math.hypot(reach, cz)
    t1 = azimuth - lateral if arm < 2 else azimuth + lateral - math.pi
    shoulder_cos = (s * s + c2 * c2 - k2) / max(2.0 * s * c2, _TINY)
    elbow_cos = (s * s - c2 * c2 - k2) / (2.0 * c2 * k)
    # Rounding puts a stretched arm's cosines 1e-16 beyond 1: that is still reach.
    reachable = abs(shoulder_cos) <= 1.0 + 1e-12 and abs(elbow_cos) <= 1.0 + 1e-12
    shoulder = math.acos(min(max(shoulder_cos, -1.0), 1.0))
    elbow = math.acos(min(max(elbow_cos, -1.0), 1.0))
    forearm = math.atan2(a2, c3)
    up = math.atan2(reach, cz)
    if arm == 0:
        t2, t3 = up - shoulder, elbow - forearm
    elif arm == 1:
        t2, t3 = up + shoulder, -elbow - forearm
    elif arm == 2:
        t2, t3 = -up - shoulder, elbow - forearm
    else:
        t2, t3 = -up + shoulder, -elbow - forearm
    return t1, t2, t3, reachable


@jit
def _commanded(opw: OPWArrays, j: int, angle: float) -> float:
    """Commanded joint j (rad) of a model angle: the chain angle wrapped into (-pi, pi], less the theta offset."""
    chain = opw[3][j] * (angle + opw[4][j])
    return math.atan2(math.sin(chain), math.cos(chain)) - opw[5][j]


@jit
def opw_arm(opw: OPWArrays, model: Array, i: int, q: Array) -> bool:
    """The arm joints of solution i: :func:`opw_branch` short of the wrist, q[:3] rad written (q[3:] untouched).

    Parameters
    ----------
    opw, model, i
        As for :func:`opw_branch`.
    q : ndarray, shape (3,) or (6,)

    Returns
    -------
    bool
        Whether the wrist centre is in that branch's reach.
    """
    t1, t2, t3, reachable = _arm(opw, model, i)
    q[0], q[1], q[2] = _commanded(opw, 0, t1), _commanded(opw, 1, t2), _commanded(opw, 2, t3)
    return reachable


@jit
def _wrist(opw: OPWArrays, model: Array, t1: float, t23: float) -> tuple[float, float, float]:
    """The model angles t4, t5, t6 of the unflipped wrist, the arm at t1 and t2 + t3 = t23."""
    signs, offsets, theta_offset = opw[3], opw[4], opw[5]
    # Rz(t4) Ry(t5) Rz(t6) = (Rz(t1) Ry(t2 + t3))^T R0, a ZYZ Euler decomposition; only the entries of
    # R36 = R03^T R0 it needs.
    c1, s1, c, sn = math.cos(t1), math.sin(t1), math.cos(t23), math.sin(t23)
    r00 = c1 * c * model[0, 0] + s1 * c * model[1, 0] - sn * model[2, 0]
    r01 = c1 * c * model[0, 1] + s1 * c * model[1, 1] - sn * model[2, 1]
    r02 = c1 * c * model[0, 2] + s1 * c * model[1, 2] - sn * model[2, 2]
    r10, r11 = -s1 * model[0, 0] + c1 * model[1, 0], -s1 * model[0, 1] + c1 * model[1, 1]
    r12 = -s1 * model[0, 2] + c1 * model[1, 2]
    r22 = c1 * sn * model[0, 2] + s1 * sn * model[1, 2] + c * model[2, 2]
    sin5 = math.hypot(r02, r12)
    t5 = math.atan2(sin5, r22)
    hinted = signs[3] * theta_offset[3] - offsets[3]  # joint 4 commanded 0 at the singularity
    t4 = hinted if sin5 < _SINGULAR else math.atan2(r12, r02)
    # Rz(t4)^T R36 = Ry(t5) Rz(t6) has the row (sin t6, cos t6, 0).
    c4, s4 = math.cos(t4), math.sin(t4)
    return t4, t5, math.atan2(-s4 * r00 + c4 * r10, -s4 * r01 + c4 * r11)


@jit
def opw_branch(opw: OPWArrays, model: Array, i: int, q: Array) -> bool:
    """Solution i (0-7, the columns of ``OPWStructure.solve``) of a pose in the model frame; q (6,) rad written.

    Parameters
    ----------
    opw : tuple of ndarray
        :func:`opw_arrays`.
    model : ndarray, shape (4, 4)
        The pose in the model frame (:func:`model_frame`).
    i : int
        The branch: 0-3 the arm configurations (front or back, two elbows each), 4-7 with the
        wrist flipped.
    q : ndarray, shape (6,)
        Written: commanded joints, rad (chain angles in (-pi, pi] less the theta offset).

    Returns
    -------
    bool
        Whether the wrist centre is in that branch's reach (else q is the nearest stretched or
        folded arm).
    """
    t1, t2, t3, reachable = _arm(opw, model, i)
    t4, t5, t6 = _wrist(opw, model, t1, t2 + t3)
    if i >= 4:  # the wrist flipped
        t4, t5, t6 = t4 + math.pi, -t5, t6 + math.pi
    angles = (t1, t2, t3, t4, t5, t6)
    for j in range(6):
        q[j] = _commanded(opw, j, angles[j])
    return reachable


@jit
def opw_wrists(opw: OPWArrays, model: Array, i: int, q: Array, flipped: Array) -> bool:
    """Solutions i (0-3) and i + 4 (the wrist flipped) at once, as :func:`opw_branch`: q, flipped (6,) rad written."""
    t1, t2, t3, reachable = _arm(opw, model, i)
    t4, t5, t6 = _wrist(opw, model, t1, t2 + t3)
    arm = (_commanded(opw, 0, t1), _commanded(opw, 1, t2), _commanded(opw, 2, t3))
    for j in range(3):
        q[j], flipped[j] = arm[j], arm[j]
    q[3], q[4], q[5] = _commanded(opw, 3, t4), _commanded(opw, 4, t5), _commanded(opw, 5, t6)
    flipped[3], flipped[4] = _commanded(opw, 3, t4 + math.pi), _commanded(opw, 4, -t5)
    flipped[5] = _commanded(opw, 5, t6 + math.pi)
    return reachable


@jit
def opw_solve(opw: OPWArrays, T: Array, solutions: Array, reachable: NDArray[np.bool_]) -> None:
    """``OPWStructure.solve`` of one tool pose T (4, 4): solutions (8, 6) rad and reachable (8,) written.

    Parameters
    ----------
    opw : tuple of ndarray
        :func:`opw_arrays`.
    T : ndarray, shape (4, 4)
        The tool pose, position in m.
    solutions : ndarray, shape (8, 6)
        Written, rad, in the column order of ``OPWStructure.solve`` (joint 4 commanded 0 at the
        wrist singularity).
    reachable : ndarray of bool, shape (8,)
        Written.
    """
    model = np.empty((4, 4))
    model_frame(opw, T, model)
    for i in range(8):
        reachable[i] = opw_branch(opw, model, i, solutions[i])


@jit
def solve3(A: Array, g: Array, step: Array) -> bool:
    """step (3,) = A^-1 g for A (3, 3) by LU with partial pivoting (LAPACK's gesv); False (step untouched) if A is
    singular. A and g are not modified."""
    m00, m01, m02, m10, m11, m12 = A[0, 0], A[0, 1], A[0, 2], A[1, 0], A[1, 1], A[1, 2]
    m20, m21, m22, b0, b1, b2 = A[2, 0], A[2, 1], A[2, 2], g[0], g[1], g[2]
    # Column 0: the row of the largest |entry| first (the first of equal ones, as gesv).
    if abs(m10) > abs(m00) and abs(m10) >= abs(m20):
        m00, m01, m02, b0, m10, m11, m12, b1 = m10, m11, m12, b1, m00, m01, m02, b0
    elif abs(m20) > abs(m00) and abs(m20) > abs(m10):
        m00, m01, m02, b0, m20, m21, m22, b2 = m20, m21, m22, b2, m00, m01, m02, b0
    if m00 == 0.0:
        return False
    f1, f2 = m10 / m00, m20 / m00
    m11, m12, b1 = m11 - f1 * m01, m12 - f1 * m02, b1 - f1 * b0
    m21, m22, b2 = m21 - f2 * m01, m22 - f2 * m02, b2 - f2 * b0
    if abs(m21) > abs(m11):
        m11, m12, b1, m21, m22, b2 = m21, m22, b2, m11, m12, b1
    if m11 == 0.0:
        return False
    f2 = m21 / m11
    m22, b2 = m22 - f2 * m12, b2 - f2 * b1
    if m22 == 0.0:
        return False
    x2 = b2 / m22
    x1 = (b1 - m12 * x2) / m11
    step[0], step[1], step[2] = (b0 - m01 * x1 - m02 * x2) / m00, x1, x2
    return True


@jit
def product3(A: Array, B: Array, transpose_a: bool, C: Array) -> None:
    """C (3, 3) = A B (or A^T B) of 3x3 matrices, summed in index order (BLAS costs more to call); C is not A or B."""
    for i in range(3):
        for j in range(3):
            total = 0.0
            for k in range(3):
                total += (A[k, i] if transpose_a else A[i, k]) * B[k, j]
            C[i, j] = total


@jit
def determinant3(M: Array) -> float:
    """det M of a 3x3 matrix, by cofactors of the first row."""
    return (
        M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
        - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
        + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0])
    )


@jit
def project_to_so3(M: Array, R: Array) -> bool:
    """The rotation nearest M (3, 3) written to R (3, 3) (``ik_env.project_to_so3``, which takes an SVD).

    The nearest rotation of a matrix of positive determinant is its polar factor, which Newton's
    iteration R <- (R + R^-T) / 2 reaches in a few steps from a near-rotation (a learned rotation
    map is within 1e-6 of one) at a fraction of an SVD's cost.

    Returns
    -------
    bool
        False for any other matrix (a determinant <= 0, no convergence in 20 steps), for the
        caller's numpy path to answer.
    """
    if not determinant3(M) > 0.0:
        return False
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
        M[0, 0],
        M[0, 1],
        M[0, 2],
        M[1, 0],
        M[1, 1],
        M[1, 2],
        M[2, 0],
        M[2, 1],
        M[2, 2],
    )
    for _ in range(20):
        # R^-T is the cofactor matrix over the determinant.
        c00, c01, c02 = r11 * r22 - r12 * r21, r12 * r20 - r10 * r22, r10 * r21 - r11 * r20
        c10, c11, c12 = r21 * r02 - r22 * r01, r22 * r00 - r20 * r02, r20 * r01 - r21 * r00
        c20, c21, c22 = r01 * r12 - r02 * r11, r02 * r10 - r00 * r12, r00 * r11 - r01 * r10
        det = r00 * c00 + r01 * c01 + r02 * c02
        n00, n01, n02 = 0.5 * (r00 + c00 / det), 0.5 * (r01 + c01 / det), 0.5 * (r02 + c02 / det)
        n10, n11, n12 = 0.5 * (r10 + c10 / det), 0.5 * (r11 + c11 / det), 0.5 * (r12 + c12 / det)
        n20, n21, n22 = 0.5 * (r20 + c20 / det), 0.5 * (r21 + c21 / det), 0.5 * (r22 + c22 / det)
        change = max(abs(n00 - r00), abs(n01 - r01), abs(n02 - r02), abs(n10 - r10), abs(n11 - r11))
        change = max(change, abs(n12 - r12), abs(n20 - r20), abs(n21 - r21), abs(n22 - r22))
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = n00, n01, n02, n10, n11, n12, n20, n21, n22
        if change < 1e-15:
            R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2] = r00, r01, r02, r10, r11, r12
            R[2, 0], R[2, 1], R[2, 2] = r20, r21, r22
            return True
    return False


@jit
def geodesic_angle(A: Array, B: Array) -> float:
    """Angle (rad) of A^T B for rotations A, B (3, 3) (``ik_env.geodesic_angle``): from its trace and skew part."""
    trace, x, y, z = 0.0, 0.0, 0.0, 0.0
    for k in range(3):
        trace += A[k, 0] * B[k, 0] + A[k, 1] * B[k, 1] + A[k, 2] * B[k, 2]
        x += A[k, 2] * B[k, 1] - A[k, 1] * B[k, 2]
        y += A[k, 0] * B[k, 2] - A[k, 2] * B[k, 0]
        z += A[k, 1] * B[k, 0] - A[k, 0] * B[k, 1]
    return math.atan2(0.5 * math.sqrt(x * x + y * y + z * z), 0.5 * (trace - 1.0))
