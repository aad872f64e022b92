"""``AdaptiveIK``'s corrected model and its fixed-point IK, compiled by numba, one query at a time.

The same arithmetic as the numpy path (``learners._adaptive_layers.Layers.delta``, the
``CalibratedIK`` Levenberg-Marquardt search from a hint, ``learners.adaptive``'s fixed point),
written out per row so that a single query costs microseconds rather than the few hundred small
numpy calls an iteration costs there. The arrays come from :func:`learners._adaptive_fast.model_arrays`;
a row the kernel cannot finish as the numpy path would (the hint's search does not reach its pose,
a singular damped system) is handed back, and the numpy path answers it from the start.
"""

from __future__ import annotations

import math

import numpy as np

from learners._calibrated_kernels import candidates, search
from learners._chain_kernels import (
    ANSWERED,
    AVAILABLE,
    FALL_BACK,
    chain_frames,
    cross,
    damped_least_squares,
    features,
    jit,
    mul3,
    mul4,
    rotation_of,
    tool_pose,
    turn_link,
)

__all__ = ["ANSWERED", "AVAILABLE", "FALL_BACK", "delta", "fixed_point", "solutions"]


@jit
def _geometric(error, L, q, out):
    """Adds layer 2's geometric update to out (6,): the error model's pose Jacobian at q times it."""
    em_base, em_links, em_theta, E, turns, shift, u = error
    W, P = np.empty((6, 4, 4)), np.empty((7, 4, 4))
    A, T = np.empty((4, 4)), np.empty((4, 4))
    P[0] = em_base
    mul4(em_base, E[0], T)
    for i in range(6):
        W[i] = T
        turn_link(q[i] + em_theta[i], em_links[i], A)
        mul4(W[i], A, P[i + 1])
        mul4(P[i + 1], E[i + 1], T)
    d = np.zeros(6)
    for i in range(6):  # the encoder offsets: joint i's column of the geometric Jacobian
        x, y, z = W[i, 0, 2], W[i, 1, 2], W[i, 2, 2]
        a, b, c = T[0, 3] - W[i, 0, 3], T[1, 3] - W[i, 1, 3], T[2, 3] - W[i, 2, 3]
        d[0] += (y * c - z * b) * u[i]
        d[1] += (z * a - x * c) * u[i]
        d[2] += (x * b - y * a) * u[i]
        d[3] += x * u[i]
        d[4] += y * u[i]
        d[5] += z * u[i]
    w, lever = np.empty(3), np.empty(3)
    for k in range(7):  # each error transform: its translation, then its rotation vector
        start = 6 + 6 * k
        for r in range(3):
            w[r] = P[k, r, 0] * turns[k, 0] + P[k, r, 1] * turns[k, 1] + P[k, r, 2] * turns[k, 2]
            pivot = P[k, r, 3] + P[k, r, 0] * shift[k, 0] + P[k, r, 1] * shift[k, 1] + P[k, r, 2] * shift[k, 2]
            lever[r] = T[r, 3] - pivot
            d[r] += P[k, r, 0] * u[start] + P[k, r, 1] * u[start + 1] + P[k, r, 2] * u[start + 2]
        d[0] += w[1] * lever[2] - w[2] * lever[1]
        d[1] += w[2] * lever[0] - w[0] * lever[2]
        d[2] += w[0] * lever[1] - w[1] * lever[0]
        for r in range(3):
            d[3 + r] += w[r]
    for a in range(3):
        out[a] += d[a]
        out[3 + a] += L * d[3 + a]


@jit
def _structured(calibrated, structure, L, q, mass, out):
    """Adds layer 2's compliance and periodic joint terms to out (6,) (``learners.compliance``)."""
    base, links, offset, tool_t, tool_R = calibrated
    compliance, coef, gravity, harmonics, waves = structure
    T, tool, R = np.empty((7, 4, 4)), np.empty(3), np.empty((3, 3))
    chain_frames(base, links, q, offset, T)
    tool_pose(T, tool_t, tool_R, tool, R)
    jac, lever, column, weight, axis = np.empty((6, 6)), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for i in range(6):
        axis[0], axis[1], axis[2] = T[i, 0, 2], T[i, 1, 2], T[i, 2, 2]  # no copy: twelve allocations a call
        for a in range(3):
            lever[a] = tool[a] - T[i, a, 3]
        cross(axis, lever, column)
        for a in range(3):
            jac[i, a], jac[i, 3 + a] = column[a], axis[a]
    total = np.zeros(6)  # per joint, the factor its Jacobian column is scaled by
    if compliance:
        pair = 0
        for i in range(6):
            axis[0], axis[1], axis[2] = T[i, 0, 2], T[i, 1, 2], T[i, 2, 2]
            cross(gravity, axis, weight)  # joint i's torque of a force g at lever x is x . (g x z_i)
            at_origin = T[i, 0, 3] * weight[0] + T[i, 1, 3] * weight[1] + T[i, 2, 3] * weight[2]
            torque = 0.0
            for j in range(i, 6):  # body j rides on frame j + 1: mass, then its three moments
                body = T[j + 1, 0, 3] * weight[0] + T[j + 1, 1, 3] * weight[1] + T[j + 1, 2, 3] * weight[2]
                torque += coef[4 * pair] * (body - at_origin)
                for k in range(3):
                    moment = T[j + 1, 0, k] * weight[0] + T[j + 1, 1, k] * weight[1] + T[j + 1, 2, k] * weight[2]
                    torque += coef[4 * pair + 1 + k] * moment
                pair += 1
            payload = tool[0] * weight[0] + tool[1] * weight[1] + tool[2] * weight[2] - at_origin
            torque += coef[84 + i] * mass * payload
            total[i] -= torque  # deflections are -k tau
    for j in range(6):
        for k in range(harmonics):
            angle = (k + 1) * q[j]
            total[j] += waves[j, k, 0] * math.sin(angle) + waves[j, k, 1] * math.cos(angle)
    for i in range(6):
        for a in range(3):
            out[a] += jac[i, a] * total[i]
            out[3 + a] += L * jac[i, 3 + a] * total[i]


@jit
def _smooth(correction, q, out):
    """Adds layer 3's correction to out (6,): ``ik_env.trig_basis(q, degree) @ coef`` (coef given as (6, terms)).

    The basis is the product of each joint's factors (1, cos k q, sin k q), the first joint's
    varying slowest: a term is the product of a factor of joints 1-3 and one of joints 4-6, so the
    sums run over the two halves' (2 degree + 1)^3 products without the (2 degree + 1)^6 basis.
    """
    degree, coef = correction
    width = 2 * degree + 1
    values = np.empty((6, width))
    for j in range(6):
        values[j, 0] = 1.0
        for k in range(1, degree + 1):
            values[j, 2 * k - 1], values[j, 2 * k] = math.cos(k * q[j]), math.sin(k * q[j])
    half = width * width * width
    first, second = np.empty(half), np.empty(half)
    for x in range(width):
        for y in range(width):
            for z in range(width):
                first[(x * width + y) * width + z] = values[0, x] * values[1, y] * values[2, z]
                second[(x * width + y) * width + z] = values[3, x] * values[4, y] * values[5, z]
    _weighted_sums(coef, first, second, out)


@jit
def _weighted_sums(coef, first, second, out):
    """out (6,) += sum over a, b of coef[:, a h + b] first[a] second[b] (h the halves' length), in index order."""
    half = second.shape[0]
    for o in range(6):
        total = 0.0
        for a in range(first.shape[0]):
            inner = 0.0
            for b in range(half):
                inner += coef[o, a * half + b] * second[b]
            total += first[a] * inner
        out[o] += total


@jit
def delta(calibrated, error, structure, correction, flags, L, q, mass, out):
    """The weighted correction out (6,) of the calibrated model at joints q (6,) and payload mass (kg).

    ``flags``: whether there is a geometric update, structured terms, a smooth correction.
    """
    out[:] = 0.0
    if flags[0]:
        _geometric(error, L, q, out)
    if flags[1]:
        _structured(calibrated, structure, L, q, mass, out)
    if flags[2]:
        _smooth(correction, q, out)


@jit
def fixed_point(corrected, search_model, settings, fixed, X, has_hint, hint, mass, joints, residual, status):
    """``AdaptiveIK.predict`` of each query X (n, 12): the calibrated answer, then the fixed point.

    ``corrected``: the (calibrated chain, error, structure, correction, flags) arrays of
    :func:`delta`; ``search_model`` and ``settings``: ``learners._calibrated_kernels.search``'s;
    ``fixed``: the fixed point's iterations and the change of the correction (m) at which it has
    settled. Writes joints (n, 6), the corrected model's self-check residual (n,) m and status (n,):
    ``FALL_BACK`` where a calibrated search did not solve its pose (the numpy path answers the row).
    """
    calibrated, error, structure, correction, flags = corrected
    L = settings[0]
    iterations, settled = fixed
    d, previous, q = np.empty(6), np.empty(6), np.empty(6)
    target, cost_penalty = np.empty(12), np.empty(2)
    turn, moved, goal = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for n in range(X.shape[0]):
        status[n] = search(search_model, settings, X[n], has_hint, hint[n if has_hint else 0], q, cost_penalty)
        if status[n] != ANSWERED:
            status[n] = FALL_BACK
            continue
        previous[:] = 0.0
        for a in range(3):
            for b in range(3):
                goal[a, b] = X[n, 3 + 3 * a + b]
        finished = False
        for _ in range(iterations):
            delta(calibrated, error, structure, correction, flags, L, q, mass[n], d)
            change = 0.0
            for a in range(6):
                change = max(change, abs(d[a] - previous[a]))
            if change < settled:
                finished = True
                break
            previous[:] = d
            # The calibrated model is asked for the query moved by minus the correction, from q.
            _correction_turn(d, -1.0, L, turn)
            mul3(turn, goal, moved)
            for a in range(3):
                target[a] = X[n, a] - d[a]
                for b in range(3):
                    target[3 + 3 * a + b] = moved[a, b]
            if search(search_model, settings, target, True, q.copy(), q, cost_penalty) != ANSWERED:
                status[n] = FALL_BACK
                break
        if status[n] == FALL_BACK:
            continue
        if not finished:  # out of iterations: the correction at the last answer
            delta(calibrated, error, structure, correction, flags, L, q, mass[n], d)
        joints[n] = q
        residual[n] = _misfit(calibrated, L, q, d, X[n], goal)


@jit
def _correction_turn(d, sign, L, turn):
    """turn (3, 3) = the rotation of sign times the correction d's weighted rotation vector d[3:] / L."""
    v = np.empty(3)
    for a in range(3):
        v[a] = sign * d[3 + a] / L
    rotation_of(v, turn)


@jit
def _misfit(calibrated, L, q, d, X, goal):
    """The corrected model's self-check (m, ``decomposition.pose_misfit``) at q with correction d, against X (12,)."""
    f, J, T, p, R = np.empty(12), np.empty((12, 6)), np.empty((7, 4, 4)), np.empty(3), np.empty((3, 3))
    turn, M = np.empty((3, 3)), np.empty((3, 3))
    features(calibrated, q, L, f, J, T, p, R)
    moved = np.empty((3, 3))
    _correction_turn(d, 1.0, L, turn)
    mul3(turn, R, moved)
    distance = 0.0
    for a in range(3):
        distance += (p[a] + d[a] - X[a]) ** 2
    for a in range(3):  # M = moved^T goal, for ik_env.geodesic_angle
        for b in range(3):
            M[a, b] = moved[0, a] * goal[0, b] + moved[1, a] * goal[1, b] + moved[2, a] * goal[2, b]
    x, y, z = M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]
    angle = math.atan2(0.5 * math.sqrt(x * x + y * y + z * z), 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0))
    return max(math.sqrt(distance), 0.1 * angle)


@jit
def solutions(corrected, search_model, settings, fixed, X, mass, reached_misfit, joints, reached, residual, status):
    """``AdaptiveIK.predict_all``'s candidates for each pose X (n, 12) (``learners._solutions``).

    The calibrated model's eight (``learners._calibrated_kernels.candidates``), each followed through
    the fixed point by ``decomposition.solutions.damped_least_squares`` on the calibrated model asked
    for the query moved by minus the correction. Writes joints (n, 8, 6) rad, reached (n, 8) (every
    search ended within ``reached_misfit`` m) and the corrected model's self-checks residual (n, 8) m;
    status (n,) ``FALL_BACK`` where a damped system was singular.
    """
    calibrated, error, structure, correction, flags = corrected
    L, max_iter = settings[0], settings[4]
    iterations, settled = fixed
    misfit = np.empty((X.shape[0], 8))
    candidates(search_model, settings, X, joints, misfit, status)
    d, previous, target = np.empty(6), np.empty(6), np.empty(12)
    turn, goal, moved = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for n in range(X.shape[0]):
        for a in range(3):
            for b in range(3):
                goal[a, b] = X[n, 3 + 3 * a + b]
        for k in range(8):
            q = joints[n, k]
            reached[n, k] = misfit[n, k] <= reached_misfit
            previous[:] = 0.0
            finished = False
            for _ in range(iterations):
                delta(calibrated, error, structure, correction, flags, L, q, mass[n], d)
                change = 0.0
                for a in range(6):
                    change = max(change, abs(d[a] - previous[a]))
                if change < settled:
                    finished = True
                    break
                previous[:] = d
                _correction_turn(d, -1.0, L, turn)
                mul3(turn, goal, moved)
                for a in range(3):
                    target[a] = X[n, a] - d[a]
                    for b in range(3):
                        target[3 + 3 * a + b] = L * moved[a, b]
                found = damped_least_squares(calibrated, L, target, q.copy(), max_iter, 1e-14, q)
                if found < 0.0:
                    status[n] = FALL_BACK
                reached[n, k] = reached[n, k] and found <= reached_misfit
            if not finished:
                delta(calibrated, error, structure, correction, flags, L, q, mass[n], d)
            residual[n, k] = _misfit(calibrated, L, q, d, X[n], goal)
