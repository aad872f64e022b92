"""The compiled kernels' shared pieces: a normalised chain's frames, the calibrated features and their search.

Written out per row for numba (``learners._adaptive_kernels``, ``learners._calibrated_kernels``):
``ik_env.chain``'s frames, ``learners._calibrated_model.features_and_jacobian`` and the
single-problem Levenberg-Marquardt search of ``learners._search``, with the same arithmetic.
Without numba the functions stay plain Python and the numpy paths answer instead.

numba's on-disk cache (``cache=True``) keys a compiled function on its own source file only: after
an edit here, the kernels of the modules that call these (``learners._calibrated_kernels``,
``learners._adaptive_kernels``, and ``learners._packed_kernels``, which calls both) keep their
cached copies until their own files change (touch them, or clear ``learners/__pycache__``). An
installed release replaces every file, and with them the cache.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba

    AVAILABLE = True
    jit = numba.njit(cache=True, nogil=True)
except ImportError:  # the numpy path answers instead (``learners._adaptive_fast``)
    AVAILABLE = False

    def jit(function):  # type: ignore[no-untyped-def]
        return function


ANSWERED, FALL_BACK, REFINE = 0, 1, 2
"""Per-row status of the kernels: answered; handed back to the numpy path; searched, but unsolved
(``CalibratedIK``'s bounded refinement is the numpy path's)."""

# learners._search's Levenberg-Marquardt constants: the first damping, the one at which it stops.
_LAMBDA, _LAMBDA_MAX, _COST_MIN = 1e-3, 1e10, 1e-26


@jit
def rotation_of(v, R):
    """R (3, 3) = the rotation of rotation vector v (3,) (Rodrigues; scipy's ``from_rotvec`` to rounding)."""
    angle = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if angle < 1e-6:  # the series: the closed form's coefficients lose their digits near 0
        a = 1.0 - angle * angle / 6.0
        b = 0.5 - angle * angle / 24.0
    else:
        a = math.sin(angle) / angle
        b = (1.0 - math.cos(angle)) / (angle * angle)
    x, y, z = v[0], v[1], v[2]
    R[0, 0] = 1.0 - b * (y * y + z * z)
    R[1, 1] = 1.0 - b * (x * x + z * z)
    R[2, 2] = 1.0 - b * (x * x + y * y)
    R[0, 1], R[1, 0] = -a * z + b * x * y, a * z + b * x * y
    R[0, 2], R[2, 0] = a * y + b * x * z, -a * y + b * x * z
    R[1, 2], R[2, 1] = -a * x + b * y * z, a * x + b * y * z


@jit
def mul3(A, B, out):
    """out (3, 3) = A @ B, written out: numba's matmul calls BLAS, microseconds for nine sums."""
    for r in range(3):
        for k in range(3):
            out[r, k] = A[r, 0] * B[0, k] + A[r, 1] * B[1, k] + A[r, 2] * B[2, k]


@jit
def mul4(A, B, out):
    """out (4, 4) = A @ B for rigid transforms (bottom row 0 0 0 1), written out: no BLAS call."""
    for r in range(3):
        for k in range(4):
            out[r, k] = A[r, 0] * B[0, k] + A[r, 1] * B[1, k] + A[r, 2] * B[2, k] + A[r, 3] * B[3, k]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@jit
def turn_link(theta, link, A):
    """A (4, 4) = Rz(theta) @ link (``ik_env.chain``'s products written out)."""
    c, s = math.cos(theta), math.sin(theta)
    for k in range(4):
        A[0, k] = c * link[0, k] - s * link[1, k]
        A[1, k] = s * link[0, k] + c * link[1, k]
        A[2, k] = link[2, k]
        A[3, k] = link[3, k]


@jit
def chain_frames(base, links, q, offset, T):
    """World frames T (7, 4, 4) of a normalised chain (``ik_env.chain``) at joints q (6,) plus offset (6,).

    ``T[i + 1] = T[i] @ Rz(q_i + offset_i) @ links[i]``, the products of :func:`turn_link` and
    :func:`mul4` written out in place (no array views in the loop: each costs a reference count).
    """
    for r in range(4):
        for k in range(4):
            T[0, r, k] = base[r, k]
    for i in range(6):
        c, s = math.cos(q[i] + offset[i]), math.sin(q[i] + offset[i])
        for k in range(4):
            a0 = c * links[i, 0, k] - s * links[i, 1, k]
            a1 = s * links[i, 0, k] + c * links[i, 1, k]
            a2, a3 = links[i, 2, k], links[i, 3, k]
            for r in range(3):
                T[i + 1, r, k] = T[i, r, 0] * a0 + T[i, r, 1] * a1 + T[i, r, 2] * a2 + T[i, r, 3] * a3
        T[i + 1, 3, 0], T[i + 1, 3, 1], T[i + 1, 3, 2], T[i + 1, 3, 3] = 0.0, 0.0, 0.0, 1.0


@jit
def tool_pose(T, tool_t, tool_R, p, R):
    """The tool's position p (3,) and rotation R (3, 3) from the flange frame T[6]."""
    for a in range(3):
        p[a] = T[6, a, 3] + T[6, a, 0] * tool_t[0] + T[6, a, 1] * tool_t[1] + T[6, a, 2] * tool_t[2]
        for b in range(3):
            R[a, b] = T[6, a, 0] * tool_R[0, b] + T[6, a, 1] * tool_R[1, b] + T[6, a, 2] * tool_R[2, b]


@jit
def chain_pose(chain, q, T, out):
    """The tool pose out (4, 4) of a chain (:func:`features`'s tuple) at joints q."""
    base, links, offset, tool_t, tool_R = chain
    chain_frames(base, links, q, offset, T)
    for a in range(3):
        out[a, 3] = T[6, a, 3] + T[6, a, 0] * tool_t[0] + T[6, a, 1] * tool_t[1] + T[6, a, 2] * tool_t[2]
        for b in range(3):
            out[a, b] = T[6, a, 0] * tool_R[0, b] + T[6, a, 1] * tool_R[1, b] + T[6, a, 2] * tool_R[2, b]
    out[3, :3], out[3, 3] = 0.0, 1.0


@jit
def rigid_inverse(T, out):
    """out (4, 4) = T^-1 for a rigid transform T (4, 4)."""
    for a in range(3):
        for b in range(3):
            out[a, b] = T[b, a]
        out[a, 3] = -(T[0, a] * T[0, 3] + T[1, a] * T[1, 3] + T[2, a] * T[2, 3])
    out[3, :3], out[3, 3] = 0.0, 1.0


@jit
def cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@jit
def features(calibrated, q, L, f, J, T, p, R):
    """The calibrated model's features f (12,) (position, L times the rotation row-major) and J (12, 6) at q."""
    base, links, offset, tool_t, tool_R = calibrated
    chain_frames(base, links, q, offset, T)
    tool_pose(T, tool_t, tool_R, p, R)
    for a in range(3):
        f[a] = p[a]
        for b in range(3):
            f[3 + 3 * a + b] = L * R[a, b]
    for i in range(6):
        x, y, z = T[i, 0, 2], T[i, 1, 2], T[i, 2, 2]
        u, v, w = p[0] - T[i, 0, 3], p[1] - T[i, 1, 3], p[2] - T[i, 2, 3]
        J[0, i], J[1, i], J[2, i] = y * w - z * v, z * u - x * w, x * v - y * u
        for b in range(3):  # d R / d q_i = [axis_i] R
            J[3 + b, i] = L * (y * R[2, b] - z * R[1, b])
            J[6 + b, i] = L * (z * R[0, b] - x * R[2, b])
            J[9 + b, i] = L * (x * R[1, b] - y * R[0, b])


@jit
def solve6(A, g, step):
    """step = A^-1 g for A (6, 6) by LU with partial pivoting (LAPACK's gesv); False if A is singular.

    A and g are overwritten.
    """
    for k in range(6):
        pivot = k
        for i in range(k + 1, 6):
            if abs(A[i, k]) > abs(A[pivot, k]):
                pivot = i
        if A[pivot, k] == 0.0:
            return False
        if pivot != k:
            for j in range(6):
                A[k, j], A[pivot, j] = A[pivot, j], A[k, j]
            g[k], g[pivot] = g[pivot], g[k]
        for i in range(k + 1, 6):
            factor = A[i, k] / A[k, k]
            for j in range(k, 6):
                A[i, j] -= factor * A[k, j]
            g[i] -= factor * g[k]
    for i in range(5, -1, -1):
        total = g[i]
        for j in range(i + 1, 6):
            total -= A[i, j] * step[j]
        step[i] = total / A[i, i]
    return True


@jit
def normal_equations(J, r, JtJ, g):
    """g = J^T r (k,) and JtJ = J^T J (k, k) written, for J (d, k) and r (d,): the searches' step system."""
    d, k = J.shape
    for i in range(k):
        total = 0.0
        for o in range(d):
            total += J[o, i] * r[o]
        g[i] = total
        for j in range(k):
            total = 0.0
            for o in range(d):
                total += J[o, i] * J[o, j]
            JtJ[i, j] = total


@jit
def levenberg_marquardt(calibrated, L, target, start, low, high, max_iter, tol, s):
    """``learners._search``'s search of one problem on the calibrated features; s (6,) is written.

    Returns the final squared residual, or -1.0 where a damped system was singular (the numpy
    original then takes the pseudo-inverse: the row falls back to it).
    """
    f, J, tf, tJ = np.empty(12), np.empty((12, 6)), np.empty(12), np.empty((12, 6))
    T, p, R = np.empty((7, 4, 4)), np.empty(3), np.empty((3, 3))
    r, tr, trial = np.empty(12), np.empty(12), np.empty(6)
    JtJ, g, step = np.empty((6, 6)), np.empty(6), np.empty(6)
    s[:] = start
    features(calibrated, s, L, f, J, T, p, R)
    r[:] = target - f
    cost = np.dot(r, r)
    lam = _LAMBDA
    for _ in range(max_iter):
        normal_equations(J, r, JtJ, g)
        for i in range(6):
            JtJ[i, i] += lam * (JtJ[i, i] + 1e-12)
        if not solve6(JtJ, g, step):
            return -1.0
        for i in range(6):
            trial[i] = min(max(s[i] + step[i], low[i]), high[i])
        features(calibrated, trial, L, tf, tJ, T, p, R)
        t_cost = 0.0
        for o in range(12):
            tr[o] = target[o] - tf[o]
            t_cost += tr[o] * tr[o]
        if t_cost < cost:
            s[:] = trial
            cost = t_cost
            r[:] = tr
            J[:, :] = tJ
            lam = lam / 3.0
        else:
            lam = lam * 4.0
        largest = 0.0
        for i in range(6):
            largest = max(largest, abs(step[i]))
        if largest < tol or lam > _LAMBDA_MAX or cost < _COST_MIN:
            break
    return cost


# decomposition.solutions.damped_least_squares's constants: the first, least and largest damping,
# and the floor that holds still the directions the targets do not determine.
_DAMPING, _DAMPING_MIN, _DAMPING_MAX, _FLOOR = 1e-6, 1e-12, 1e8, 1e-6


@jit
def damped_least_squares(calibrated, L, target, start, max_iter, tol, s):
    """``decomposition.solutions.damped_least_squares`` of one problem on the calibrated features, unbounded.

    s (6,) is written; returns the final misfit |target - f(s)| (m), or -1.0 where a damped
    system was singular (the numpy original raises). It also stops once the squared misfit is below
    1e-26 m^2 (``learners._search``'s rounding floor), where the original goes on until twenty
    rejected steps have raised the damping to 1e8: three quarters of its iterations, which move the
    answer by rounding only (the answers agree to 1e-9 rad, ``tests/test_adaptive_compiled.py``).
    """
    f, J, tf, tJ = np.empty(12), np.empty((12, 6)), np.empty(12), np.empty((12, 6))
    T, p, R = np.empty((7, 4, 4)), np.empty(3), np.empty((3, 3))
    r, tr, trial = np.empty(12), np.empty(12), np.empty(6)
    JtJ, g, step = np.empty((6, 6)), np.empty(6), np.empty(6)
    s[:] = start
    features(calibrated, s, L, f, J, T, p, R)
    cost = 0.0
    for o in range(12):
        r[o] = target[o] - f[o]
        cost += r[o] * r[o]
    lam = _DAMPING
    for _ in range(max_iter):
        normal_equations(J, r, JtJ, g)
        largest = 0.0
        for i in range(6):
            largest = max(largest, JtJ[i, i])
        for i in range(6):
            JtJ[i, i] += lam * JtJ[i, i] + _FLOOR * largest + 1e-300
        if not solve6(JtJ, g, step):
            return -1.0
        for i in range(6):
            trial[i] = s[i] + step[i]
        features(calibrated, trial, L, tf, tJ, T, p, R)
        t_cost = 0.0
        for o in range(12):
            tr[o] = target[o] - tf[o]
            t_cost += tr[o] * tr[o]
        if t_cost < cost:
            s[:] = trial
            cost = t_cost
            r[:] = tr
            J[:, :] = tJ
            lam = max(lam / 10.0, _DAMPING_MIN)
        else:
            lam = lam * 10.0
        biggest = 0.0
        for i in range(6):
            biggest = max(biggest, abs(step[i]))
        if not (biggest >= tol and lam < _DAMPING_MAX and cost > _COST_MIN):
            break
    return math.sqrt(cost)
