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
writable; numba checks a cached function against its own file only: after editing this module or
``ik_env.kernels``, clear ``decomposition/__pycache__``). Cython or a C extension
would need a compiler at install time; JAX or PyTorch cost hundreds of megabytes and more per-call
overhead than the query itself.

Without numba (or with ``PUMA_IK_COMPILED=0``) the functions below stay plain Python, and the
estimators answer by their numpy path instead (``decomposition._compiled``).

Every function mirrors a numpy original: ``basis_model`` is ``learners._basis_model.BasisModel``,
``levenberg_marquardt`` is ``learners._search._one_problem``, ``search`` is the hint and nearest
start of ``multi_start_search`` as ``InverseByForward.predict`` runs it, ``operation`` is
``decomposition.branches.answer`` (the 3x3 pieces are ``ik_env.kernels``'). Every sum runs in index order
(no fastmath: a reassociated, vectorised sum rounds by the arrays' alignment and layout, and a
learner would answer apart from its own pickled copy). Where the
original would go further (another start, scipy's trust region, the second search of the
branches, a query outside the training data), the row is handed back (status ``FALL_BACK``) to be
answered by the numpy path itself.
"""

from __future__ import annotations

import math

import numpy as np

from ik_env.kernels import determinant3, geodesic_angle, product3, project_to_so3, solve3

try:
    import numba

    AVAILABLE = True
    _jit = numba.njit(cache=True, nogil=True)
except ImportError:  # the numpy path answers instead (``decomposition._compiled``)
    AVAILABLE = False

    def _jit(function):  # type: ignore[no-untyped-def]
        return function


ANSWERED, FALL_BACK, BAD_ROTATION = 0, 1, 2
"""Per-row status of :func:`operation`; BAD_ROTATION: a value not finite, or a rotation block not clearly proper."""

# learners._search's Levenberg-Marquardt constants: the first damping and the one at which it stops.
_LAMBDA, _LAMBDA_MAX, _COST_MIN = 1e-3, 1e10, 1e-26
# A rotation block is accepted here only clearly inside decomposition.validation's tolerance, so
# that the compiled path never accepts what the numpy check would refuse by a rounding.
_STRICTER = 1.0 - 1e-6


@_jit
def _terms(q, degree, fac, dfac, terms):
    """The basis terms at q (3,) rad and their slopes along each joint: terms (4, (2 degree + 1)^3) written.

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
    index = 0
    for a in range(w):
        for b in range(w):
            ab, dab, adb = fac[0, a] * fac[1, b], dfac[0, a] * fac[1, b], fac[0, a] * dfac[1, b]
            for c in range(w):
                terms[0, index], terms[1, index] = ab * fac[2, c], dab * fac[2, c]
                terms[2, index], terms[3, index] = adb * fac[2, c], ab * dfac[2, c]
                index += 1


@_jit
def basis_model(q, degree, coef, intercept, f, J, fac, dfac, terms):
    """f(q) (d,) and df/dq (d, 3) of ``coef @ trig_basis(q, degree) + intercept`` for 3 joints q (3,) rad.

    ``fac``, ``dfac`` (3, 2 degree + 1) and ``terms`` (4, (2 degree + 1)^3) are work space. Each
    output is summed over the terms in order, then the intercept added: the additions of ``coef @
    basis + intercept`` term by term, with four independent sums per output (no store between terms).
    """
    _terms(q, degree, fac, dfac, terms)
    for o in range(coef.shape[0]):
        value, d0, d1, d2 = 0.0, 0.0, 0.0, 0.0
        for index in range(coef.shape[1]):
            weight = coef[o, index]
            value += weight * terms[0, index]
            d0 += weight * terms[1, index]
            d1 += weight * terms[2, index]
            d2 += weight * terms[3, index]
        f[o] = value + intercept[o]
        J[o, 0], J[o, 1], J[o, 2] = d0, d1, d2


@_jit
def basis_values(q, degree, coef, intercept, f, basis):
    """f(q) (d,) alone, as :func:`basis_model` computes it; ``basis`` is the (fac, dfac, terms) of :func:`workspace`."""
    fac, dfac, terms = basis
    _terms(q, degree, fac, dfac, terms)
    for o in range(coef.shape[0]):
        value = 0.0
        for index in range(coef.shape[1]):
            value += coef[o, index] * terms[0, index]
        f[o] = value + intercept[o]


@_jit
def basis_work(degree):
    """Work arrays (fac, dfac, terms) of :func:`basis_model` and :func:`basis_values`."""
    return np.empty((3, 2 * degree + 1)), np.empty((3, 2 * degree + 1)), np.empty((4, (2 * degree + 1) ** 3))


@_jit
def workspace(d, degree):
    """Work arrays of :func:`levenberg_marquardt` for a map of d outputs: allocated once a call, not per search."""
    vectors = (np.empty(d), np.empty(d), np.empty(d), np.empty(d), np.empty(3), np.empty(3), np.empty(3))
    basis = basis_work(degree)
    searched = (np.empty(3), np.empty(3), np.empty(2))  # :func:`search`'s answer, start and (cost, penalty)
    return vectors, (np.empty((d, 3)), np.empty((d, 3)), np.empty((3, 3))), basis, searched


@_jit
def levenberg_marquardt(target, start, low, high, max_iter, tol, coef, intercept, degree, s, work):
    """Minimise |target - f(s)|^2 from ``start`` (3,) inside [low, high]; s (3,) is written.

    ``work`` is :func:`workspace`'s for this map. Returns the final squared
    residual, or -1.0 where a damped system was singular (the numpy original then takes the
    pseudo-inverse: the row falls back to it).
    """
    (f, tf, r, tr, g, step, trial), (J, tJ, JtJ), (fac, dfac, terms), _ = work
    d = coef.shape[0]
    s[:] = start
    basis_model(s, degree, coef, intercept, f, J, fac, dfac, terms)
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
        if not solve3(JtJ, g, step):
            return -1.0
        for i in range(3):
            trial[i] = min(max(s[i] + step[i], low[i]), high[i])
        basis_model(trial, degree, coef, intercept, tf, tJ, fac, dfac, terms)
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
        largest = max(abs(step[0]), abs(step[1]), abs(step[2]))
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
def _attempt(target, start, model, s, out, best, work):
    """One search from ``start``, kept in ``out`` if better than ``best`` (cost, penalty); False if singular."""
    coef, intercept, low, high, limits, _, _, degree, has_limits, _, max_iter, tol, _, _ = model
    cost = levenberg_marquardt(target, start, low, high, max_iter, tol, coef, intercept, degree, s, work)
    if cost < 0.0:
        return False
    penalty = _beyond(s, has_limits, limits)
    if penalty < best[1] or (penalty == best[1] and cost < best[0]):
        out[:] = s
        best[0], best[1] = cost, penalty
    return True


@_jit
def search(target, has_first, first, model, out, work):
    """``InverseByForward.predict`` for one query: its multi-start search, short of scipy's trust region.

    ``model`` is (coef, intercept, low, high, limits, inputs, starts, degree, has_limits, enough,
    max_iter, tol, n_starts, apart) (``decomposition._compiled``), ``work`` its :func:`workspace`:
    the start the hint gives, then the nearest training sample's, then next-nearest ones (among the
    8 n_starts nearest) ``apart`` from those before, until the answer is within ``enough`` and the
    limits. Writes it (3,) to ``out``; returns False where none is, for the numpy search's last
    resort, scipy's trust region.
    """
    _, _, low, high, limits, inputs, starts, _, has_limits, enough, _, _, n_starts, apart = model
    s, start, best = work[3]
    best[0], best[1] = np.inf, np.inf
    if has_first:
        for i in range(3):
            start[i] = min(max(first[i], low[i]), high[i])
        if not _attempt(target, start, model, s, out, best, work):
            return False
    if not has_first or math.sqrt(best[0]) > enough or best[1] > 0.0:
        closest, nearest = np.inf, 0
        for row in range(inputs.shape[0]):
            total = 0.0
            for j in range(inputs.shape[1]):
                total += (inputs[row, j] - target[j]) ** 2
            if total < closest:
                closest, nearest = total, row  # the first of equal ones, as a stable sort's first
        if not _attempt(target, starts[nearest], model, s, out, best, work):
            return False
        if math.sqrt(best[0]) > enough or best[1] > 0.0:  # further starts: the nearest ones, spread apart
            distance = np.zeros(inputs.shape[0])
            for row in range(inputs.shape[0]):
                for j in range(inputs.shape[1]):
                    distance[row] += (inputs[row, j] - target[j]) ** 2
            order = np.argsort(distance, kind="mergesort")  # ties in index order, as argmin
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
                if not _attempt(target, starts[chosen[k]], model, s, out, best, work):
                    return False
    if math.sqrt(best[0]) > enough or best[1] > 0.0:
        return False
    if has_limits:
        for i in range(3):
            out[i] = min(max(out[i], limits[i, 0]), limits[i, 1])
    return True


@_jit
def rotation_of(map_, q, R, values, basis):
    """A basis map (coef, intercept, degree) of 9 rotation elements at q (3,) rad, projected onto SO(3) into R."""
    coef, intercept, degree = map_
    basis_values(q, degree, coef, intercept, values, basis)
    return project_to_so3(values.reshape(3, 3), R)


@_jit
def pose_of(X, row, R):
    """R (3, 3) from pose row X[row] (12,); False where a value of the row is not finite."""
    for i in range(3):
        R[i, 0], R[i, 1], R[i, 2] = X[row, 3 + 3 * i], X[row, 4 + 3 * i], X[row, 5 + 3 * i]
    for j in range(12):
        if not math.isfinite(X[row, j]):
            return False
    return True


@_jit
def query_status(R, p, t, landmarks, limit, rotation_tolerance, cross):
    """ANSWERED for a pose (R (3, 3), p (3,) m) the kernels may answer, with its cross-point written, else why not.

    BAD_ROTATION for a rotation block not clearly within ``rotation_tolerance`` of a rotation;
    FALL_BACK for a cross-point not clearly within ``limit`` of a training one (``landmarks``; none
    given: no range to judge): the numpy path's ``TrainingRange.outside`` settles it.
    """
    if not proper(R, rotation_tolerance * _STRICTER):
        return BAD_ROTATION
    for i in range(3):
        cross[i] = p[i] - (R[i, 0] * t[0] + R[i, 1] * t[1] + R[i, 2] * t[2])
    nearest = np.inf
    for k in range(landmarks.shape[0]):
        total = (landmarks[k, 0] - cross[0]) ** 2 + (landmarks[k, 1] - cross[1]) ** 2
        nearest = min(nearest, total + (landmarks[k, 2] - cross[2]) ** 2)
    return ANSWERED if nearest < (1.0 - 1e-9) * limit * limit else FALL_BACK


@_jit
def proper(R, accepted):
    """Whether R (3, 3) is within ``accepted`` of a rotation: max |R^T R - I| and |det R - 1|."""
    drift = 0.0
    for i in range(3):
        for j in range(3):
            total = R[0, i] * R[0, j] + R[1, i] * R[1, j] + R[2, i] * R[2, j]
            drift = max(drift, abs(total - (1.0 if i == j else 0.0)))
    return drift <= accepted and abs(determinant3(R) - 1.0) <= accepted


@_jit
def orientation_features(A, five, features):
    """phi_0's input for the rotation A (3, 3): the paper's five elements, or all nine (``ik_env.orientation_five``)."""
    if five:
        features[0], features[1], features[2] = A[0, 2], A[1, 2], A[2, 2]
        features[3], features[4] = A[2, 0], A[2, 1]
    else:
        for i in range(9):
            features[i] = A[i // 3, i % 3]


@_jit
def self_check(theta, omega, reference, A, p, tau, t, length, f, basis):
    """The self-check (m) of (theta, nu) for the pose (A = Omega_0(theta) R, p) (``FittedDecomposition.check``).

    ``reference`` is phi_0^-1(nu): the orientation reached is Omega_0(theta)^T phi_0^-1(nu), the position
    tau's forward model at theta plus that orientation times t. ``f`` (3,), ``basis``: work space.
    """
    angle, error = geodesic_angle(reference, A), 0.0
    basis_values(theta, tau[7], tau[0], tau[1], f, basis)
    a = reference[0, 0] * t[0] + reference[0, 1] * t[1] + reference[0, 2] * t[2]
    b = reference[1, 0] * t[0] + reference[1, 1] * t[1] + reference[1, 2] * t[2]
    c = reference[2, 0] * t[0] + reference[2, 1] * t[1] + reference[2, 2] * t[2]
    for i in range(3):  # f + Omega_0^T (phi_0^-1 t)
        error += (f[i] + omega[0, i] * a + omega[1, i] * b + omega[2, i] * c - p[i]) ** 2
    return max(math.sqrt(error), length * angle)


@_jit
def operation(X, has_hint, hint, frame, tau, omega0, phi0, phi0_inverse, joints, residual, status):
    """The decomposition's answer (Fig. 7) and self-check for each pose row X (n, 12).

    ``frame`` is (tool_offset (3,), landmarks (L, 3), limit, five, rotation_tolerance,
    self_check_tolerance, orientation_length); tau, phi0 are :func:`search` models, omega0,
    phi0_inverse (coef, intercept, degree). Writes joints (n, 6) rad, residual (n,) m and
    status (n,): ANSWERED, FALL_BACK (the numpy path answers the row) or BAD_ROTATION. ``hint`` is
    read only with ``has_hint`` (else its row 0 stands for every row). Returns how many rows were not
    answered.
    """
    t, landmarks, limit, five, rotation_tolerance, tolerance, length = frame
    d_phi = phi0[0].shape[0]
    cross, theta, nu, features = np.empty(3), np.empty(3), np.empty(3), np.empty(d_phi)
    R, omega, reference, values = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty(9)
    A = np.empty((3, 3))
    tau_work, phi_work = workspace(3, tau[7]), workspace(d_phi, phi0[7])
    omega_basis, inverse_basis = basis_work(omega0[2]), basis_work(phi0_inverse[2])
    missed = 0
    for row in range(X.shape[0]):
        p, status[row], missed = X[row, :3], BAD_ROTATION, missed + 1
        if not pose_of(X, row, R):
            continue
        status[row] = query_status(R, p, t, landmarks, limit, rotation_tolerance, cross)
        if status[row] != ANSWERED:
            continue
        status[row], first = FALL_BACK, hint[row if has_hint else 0]
        if not search(cross, has_hint, first[:3], tau, theta, tau_work):
            continue
        if not rotation_of(omega0, theta, omega, values, omega_basis):
            continue
        product3(omega, R, False, A)
        orientation_features(A, five, features)
        if not search(features, has_hint, first[3:], phi0, nu, phi_work):
            continue
        if not rotation_of(phi0_inverse, nu, reference, values, inverse_basis):
            continue
        misfit = self_check(theta, omega, reference, A, p, tau, t, length, tau_work[0][0], tau_work[2])
        if not misfit <= tolerance:  # the numpy path searches the other branches (or meets a NaN)
            continue
        joints[row, :3], joints[row, 3:] = theta, nu
        residual[row], status[row], missed = misfit, ANSWERED, missed - 1
    return missed
