"""Compiled kernels of the exact decomposition's operation: one query in tens of microseconds.

The exact set-up (``learners.exact_decomposition``) answers a pose by two Levenberg-Marquardt
searches over linear maps of the kinematic basis (tau, phi_0), two evaluations of such maps
(Omega_0, phi_0^-1), two projections onto SO(3) and a self-check. Written in numpy, a single
query is a few hundred small array calls, each costing microseconds of dispatch for a few dozen
flops: 0.95 ms a query, 95% of it overhead. These functions do the same arithmetic on scalars,
compiled by numba, so that one call answers a whole batch.

Why numba: it compiles these loops as written (no second language, no build step in the wheel),
its wheels exist for every platform the project supports and its requirement on numpy
(``<2.6,>=1.22`` for 0.68) matches the project's; ``cache=True`` keeps the machine code between
sessions (in ``__pycache__`` beside this file, or numba's user cache directory where that is not
writable; numba checks a cached function against its own file only: after editing this module,
touch ``_nearest_kernels.py`` and ``_solution_kernels.py``, which call it). Cython or a C extension
would need a compiler at install time; JAX or PyTorch cost hundreds of megabytes and more per-call
overhead than the query itself.

Without numba (or with ``PUMA_IK_COMPILED=0`` in the environment) the functions below stay plain
Python, and the estimators answer by their numpy path instead (``decomposition._compiled``).

Every function mirrors a numpy original: ``basis_model`` is ``learners._basis_model.BasisModel``,
``levenberg_marquardt`` is ``learners._search._one_problem``, ``search`` is the hint and nearest
start of ``multi_start_search`` as ``InverseByForward.predict`` runs it, ``project_to_so3`` and
``geodesic_angle`` are ``ik_env``'s, ``operation`` is ``decomposition.branches.answer``. Where the
original would go further (another start, scipy's trust region, the second search of the
branches, a query outside the training data), the row is handed back (status ``FALL_BACK``) to be
answered by the numpy path itself.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba

    AVAILABLE = True
    _jit = numba.njit(cache=True, nogil=True)
except ImportError:  # the numpy path answers instead (``decomposition._compiled``)
    AVAILABLE = False

    def _jit(function):  # type: ignore[no-untyped-def]
        return function


ANSWERED, FALL_BACK, BAD_ROTATION = 0, 1, 2
"""Per-row status of :func:`operation`."""

# learners._search's Levenberg-Marquardt constants: the first damping and the one at which it stops.
_LAMBDA, _LAMBDA_MAX, _COST_MIN = 1e-3, 1e10, 1e-26
# A rotation block is accepted here only clearly inside decomposition.validation's tolerance, so
# that the compiled path never accepts what the numpy check would refuse by a rounding.
_STRICTER = 1.0 - 1e-6


@_jit
def basis_model(q, degree, coef, intercept, f, J, fac, dfac):
    """f(q) (d,) and df/dq (d, 3) of ``coef @ trig_basis(q, degree) + intercept`` for 3 joints q (3,) rad.

    ``fac``, ``dfac`` (3, 2 degree + 1) are work space: each joint's factors and their slopes.
    """
    w = 2 * degree + 1
    for j in range(3):
        fac[j, 0] = 1.0
        dfac[j, 0] = 0.0
        for k in range(1, degree + 1):
            angle = q[j] * float(k)
            c, s = math.cos(angle), math.sin(angle)
            fac[j, 2 * k - 1], fac[j, 2 * k] = c, s
            dfac[j, 2 * k - 1], dfac[j, 2 * k] = -float(k) * s, float(k) * c
    d = coef.shape[0]
    f[:] = 0.0
    J[:, :] = 0.0
    index = 0
    for a in range(w):
        for b in range(w):
            ab, dab, adb = fac[0, a] * fac[1, b], dfac[0, a] * fac[1, b], fac[0, a] * dfac[1, b]
            for c in range(w):
                value, d0, d1, d2 = ab * fac[2, c], dab * fac[2, c], adb * fac[2, c], ab * dfac[2, c]
                for o in range(d):
                    weight = coef[o, index]
                    f[o] += weight * value
                    J[o, 0] += weight * d0
                    J[o, 1] += weight * d1
                    J[o, 2] += weight * d2
                index += 1
    for o in range(d):
        f[o] += intercept[o]


@_jit
def _solve3(A, g, step):
    """step = A^-1 g for A (3, 3) by LU with partial pivoting (LAPACK's gesv); False if A is singular."""
    M = A.copy()
    b = g.copy()
    for k in range(3):
        pivot = k
        for i in range(k + 1, 3):
            if abs(M[i, k]) > abs(M[pivot, k]):
                pivot = i
        if M[pivot, k] == 0.0:
            return False
        if pivot != k:
            for j in range(3):
                M[k, j], M[pivot, j] = M[pivot, j], M[k, j]
            b[k], b[pivot] = b[pivot], b[k]
        for i in range(k + 1, 3):
            factor = M[i, k] / M[k, k]
            for j in range(k, 3):
                M[i, j] -= factor * M[k, j]
            b[i] -= factor * b[k]
    for i in range(2, -1, -1):
        total = b[i]
        for j in range(i + 1, 3):
            total -= M[i, j] * step[j]
        step[i] = total / M[i, i]
    return True


@_jit
def levenberg_marquardt(target, start, low, high, max_iter, tol, coef, intercept, degree, s):
    """Minimise |target - f(s)|^2 from ``start`` (3,) inside [low, high]; s (3,) is written.

    Returns the final squared residual, or -1.0 where a damped system was singular (the numpy
    original then takes the pseudo-inverse: the row falls back to it).
    """
    d = coef.shape[0]
    f, J = np.empty(d), np.empty((d, 3))
    tf, tJ = np.empty(d), np.empty((d, 3))
    r, tr = np.empty(d), np.empty(d)
    JtJ, g, step, trial = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
    fac, dfac = np.empty((3, 2 * degree + 1)), np.empty((3, 2 * degree + 1))
    s[:] = start
    basis_model(s, degree, coef, intercept, f, J, fac, dfac)
    cost = 0.0
    for o in range(d):
        r[o] = target[o] - f[o]
        cost += r[o] * r[o]
    lam = _LAMBDA
    for _ in range(max_iter):
        for i in range(3):
            total = 0.0
            for o in range(d):
                total += J[o, i] * r[o]
            g[i] = total
            for j in range(3):
                total = 0.0
                for o in range(d):
                    total += J[o, i] * J[o, j]
                JtJ[i, j] = total
        for i in range(3):
            JtJ[i, i] += lam * (JtJ[i, i] + 1e-12)
        if not _solve3(JtJ, g, step):
            return -1.0
        for i in range(3):
            trial[i] = min(max(s[i] + step[i], low[i]), high[i])
        basis_model(trial, degree, coef, intercept, tf, tJ, fac, dfac)
        t_cost = 0.0
        for o in range(d):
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
        for i in range(3):
            largest = max(largest, abs(step[i]))
        if largest < tol or lam > _LAMBDA_MAX or cost < _COST_MIN:
            break
    return cost


@_jit
def _beyond(s, has_limits, limits):
    if not has_limits:
        return 0.0
    for i in range(3):
        if not (s[i] >= limits[i, 0] and s[i] <= limits[i, 1]):
            return np.inf
    return 0.0


@_jit
def _attempt(target, start, model, s, out, best):
    """One search from ``start``, kept in ``out`` if better than ``best`` (cost, penalty); False if singular."""
    coef, intercept, low, high, limits, _, _, degree, has_limits, _, max_iter, tol, _, _ = model
    cost = levenberg_marquardt(target, start, low, high, max_iter, tol, coef, intercept, degree, s)
    if cost < 0.0:
        return False
    penalty = _beyond(s, has_limits, limits)
    if penalty < best[1] or (penalty == best[1] and cost < best[0]):
        out[:] = s
        best[0], best[1] = cost, penalty
    return True


@_jit
def search(target, has_first, first, model, out):
    """``InverseByForward.predict`` for one query: its multi-start search, short of scipy's trust region.

    ``model`` is (coef, intercept, low, high, limits, inputs, starts, degree, has_limits, enough,
    max_iter, tol, n_starts, apart) (``decomposition._compiled``): the start the hint gives, then
    the nearest training sample's, then next-nearest ones (among the 8 n_starts nearest) ``apart``
    from those before, until the answer is within ``enough`` and the limits. Writes it (3,) to
    ``out``; returns False where none is, for the numpy search's last resort, scipy's trust region.
    """
    _, _, low, high, limits, inputs, starts, _, has_limits, enough, _, _, n_starts, apart = model
    s, start, best = np.empty(3), np.empty(3), np.array([np.inf, np.inf])
    if has_first:
        for i in range(3):
            start[i] = min(max(first[i], low[i]), high[i])
        if not _attempt(target, start, model, s, out, best):
            return False
    if not has_first or math.sqrt(best[0]) > enough or best[1] > 0.0:
        distance = np.zeros(inputs.shape[0])
        for row in range(inputs.shape[0]):
            for j in range(inputs.shape[1]):
                distance[row] += (inputs[row, j] - target[j]) ** 2
        order = np.argsort(distance, kind="mergesort")  # the nearest first; ties in index order, as argmin
        if not _attempt(target, starts[order[0]], model, s, out, best):
            return False
        chosen, count = np.empty(n_starts, dtype=np.int64), 1
        chosen[0] = order[0]
        for c in range(1, min(8 * n_starts, len(order))):
            if count >= n_starts:
                break
            far = True
            for j in range(count):
                gap = 0.0
                for i in range(3):
                    gap += (starts[order[c], i] - starts[chosen[j], i]) ** 2
                if math.sqrt(gap) < apart:
                    far = False
                    break
            if far:
                chosen[count] = order[c]
                count += 1
        for k in range(1, count):
            if math.sqrt(best[0]) <= enough and best[1] == 0.0:
                break
            if not _attempt(target, starts[chosen[k]], model, s, out, best):
                return False
    if math.sqrt(best[0]) > enough or best[1] > 0.0:
        return False
    if has_limits:
        for i in range(3):
            out[i] = min(max(out[i], limits[i, 0]), limits[i, 1])
    return True


@_jit
def _product(A, B, transpose_a):
    """A B (or A^T B) of 3x3 matrices, summed in index order: BLAS costs more to call than this."""
    C = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            total = 0.0
            for k in range(3):
                total += (A[k, i] if transpose_a else A[i, k]) * B[k, j]
            C[i, j] = total
    return C


@_jit
def _determinant(M):
    return (
        M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
        - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
        + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0])
    )


@_jit
def project_to_so3(M, R):
    """The rotation nearest M (3, 3) written to R (``ik_env.project_to_so3``, which takes an SVD).

    The nearest rotation of a matrix of positive determinant is its polar factor, which Newton's
    iteration R <- (R + R^-T) / 2 reaches in a few steps from a near-rotation (a learned Omega_0
    is within 1e-6 of one) at a fraction of an SVD's cost. Returns False for any other matrix
    (a determinant <= 0, no convergence in 20 steps): the numpy path answers that row.
    """
    if not _determinant(M) > 0.0:
        return False
    R[:, :] = M
    following = np.empty((3, 3))
    for _ in range(20):
        det = _determinant(R)
        change = 0.0
        for i in range(3):
            for j in range(3):
                # R^-T is the cofactor matrix over the determinant.
                i1, i2, j1, j2 = (i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3
                cofactor = R[i1, j1] * R[i2, j2] - R[i1, j2] * R[i2, j1]
                following[i, j] = 0.5 * (R[i, j] + cofactor / det)
                change = max(change, abs(following[i, j] - R[i, j]))
        R[:, :] = following
        if change < 1e-15:
            return True
    return False


@_jit
def geodesic_angle(A, B):
    """Angle (rad) of A^T B for rotations A, B (3, 3) (``ik_env.geodesic_angle``)."""
    M = _product(A, B, True)
    x, y, z = M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]
    return math.atan2(0.5 * math.sqrt(x * x + y * y + z * z), 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0))


@_jit
def _rotation_of(map_, q, R):
    """A linear map of the basis answering 9 rotation elements, at q (3,), projected onto SO(3) into R."""
    coef, intercept, degree = map_
    f, J = np.empty(coef.shape[0]), np.empty((coef.shape[0], 3))
    basis_model(q, degree, coef, intercept, f, J, np.empty((3, 2 * degree + 1)), np.empty((3, 2 * degree + 1)))
    return project_to_so3(f.reshape(3, 3), R)


@_jit
def query_status(R, p, t, landmarks, limit, rotation_tolerance, cross):
    """ANSWERED for a pose (R (3, 3), p (3,) m) the kernels may answer, with its cross-point written, else why not.

    BAD_ROTATION for a rotation block not clearly within ``rotation_tolerance`` of a rotation;
    FALL_BACK for a cross-point not clearly within ``limit`` of a training one (``landmarks``):
    the numpy path's ``TrainingRange.outside`` settles it.
    """
    drift = np.abs(_product(R, R, True) - np.eye(3)).max()
    accepted = rotation_tolerance * _STRICTER
    if not (drift <= accepted and abs(_determinant(R) - 1.0) <= accepted):
        return BAD_ROTATION
    for i in range(3):
        cross[i] = p[i] - (R[i, 0] * t[0] + R[i, 1] * t[1] + R[i, 2] * t[2])
    nearest = np.inf
    for k in range(landmarks.shape[0]):
        total = (landmarks[k, 0] - cross[0]) ** 2 + (landmarks[k, 1] - cross[1]) ** 2
        nearest = min(nearest, total + (landmarks[k, 2] - cross[2]) ** 2)
    return ANSWERED if nearest < (1.0 - 1e-9) * limit * limit else FALL_BACK


@_jit
def orientation_features(A, five, features):
    """phi_0's input for the rotation A (3, 3): the paper's five elements, or all nine (``ik_env.orientation_five``)."""
    if five:
        features[0], features[1], features[2] = A[0, 2], A[1, 2], A[2, 2]
        features[3], features[4] = A[2, 0], A[2, 1]
    else:
        features[:] = A.copy().reshape(9)


@_jit
def operation(X, has_hint, hint, frame, tau, omega0, phi0, phi0_inverse, joints, residual, status):
    """The decomposition's answer (Fig. 7) and self-check for each pose row X (n, 12).

    ``frame`` is (tool_offset (3,), landmarks (L, 3), limit, five, rotation_tolerance,
    self_check_tolerance, orientation_length); tau, phi0 are :func:`search` models, omega0,
    phi0_inverse (coef, intercept, degree). Writes joints (n, 6) rad, residual (n,) m and
    status (n,): ANSWERED, FALL_BACK (the numpy path answers the row) or BAD_ROTATION.
    """
    t, landmarks, limit, five, rotation_tolerance, tolerance, length = frame
    d_phi = phi0[0].shape[0]
    cross, theta, nu, features = np.empty(3), np.empty(3), np.empty(3), np.empty(d_phi)
    f, J, omega, reference = np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for row in range(X.shape[0]):
        p, R = X[row, :3], X[row, 3:].copy().reshape(3, 3)
        status[row] = query_status(R, p, t, landmarks, limit, rotation_tolerance, cross)
        if status[row] != ANSWERED:
            continue
        status[row] = FALL_BACK
        if not search(cross, has_hint, hint[row, :3], tau, theta):
            continue
        if not _rotation_of(omega0, theta, omega):
            continue
        A = _product(omega, R, False)
        orientation_features(A, five, features)
        if not search(features, has_hint, hint[row, 3:], phi0, nu):
            continue
        if not _rotation_of(phi0_inverse, nu, reference):
            continue
        angle = geodesic_angle(reference, A)
        reached = _product(omega, reference, True)
        work = np.empty((3, 2 * tau[7] + 1))
        basis_model(theta, tau[7], tau[0], tau[1], f, J, work, work.copy())  # tau's forward model at theta
        error = 0.0
        for i in range(3):
            position = f[i] + reached[i, 0] * t[0] + reached[i, 1] * t[1] + reached[i, 2] * t[2]
            error += (position - p[i]) ** 2
        misfit = max(math.sqrt(error), length * angle)
        if not misfit <= tolerance:  # the numpy path searches the other branches (or meets a NaN)
            continue
        joints[row, :3], joints[row, 3:] = theta, nu
        residual[row] = misfit
        status[row] = ANSWERED
