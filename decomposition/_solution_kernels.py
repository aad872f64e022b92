"""Compiled ``DecomposedIK.predict_all``: tau's and phi_0's forward models solved from every branch's start.

``predict_all`` solves each component's forward model from up to eight starts a pose (the nominal
arm's closed-form configurations, ``decomposition._decomposed_solutions``). On its numpy path each
solve is a vectorised damped least squares whose Jacobian comes from central differences: tens of
milliseconds a pose, nearly all of it array dispatch. For the exact set-up (forward models linear
in the kinematic basis, ``decomposition._compiled``'s "exact" kind) these kernels run
``decomposition._kernels.levenberg_marquardt``, the compiled operation's own search with the
basis' analytic Jacobian, once per start, unbounded as the numpy path's solves are:
:func:`solve_from` for the numpy path's searches, :func:`every_solution` for the whole of it (the
nominal starts by ``ik_env.kernels``' closed form, the searches, the self-checks and
:func:`collect`, ``decomposition.solutions.collect`` per pose) in one call
(``decomposition._compiled_solutions``).
"""

from __future__ import annotations

import math

import numpy as np

from decomposition._kernels import (
    _STRICTER,
    _jit,
    basis_work,
    levenberg_marquardt,
    orientation_features,
    pose_of,
    proper,
    rotation_of,
    self_check,
    workspace,
)
from ik_env.kernels import model_frame, opw_arm, opw_wrists, product3, project_to_so3


@_jit
def solve_from(targets, starts, coef, intercept, degree, max_iter, tol, solutions, misfit):
    """Each target (m, d) solved from its start (m, 3): solutions (m, 3) rad and misfits (m,) written.

    ``coef`` (d, T), ``intercept`` (d,) and ``degree`` are the forward model's basis map. A misfit is
    the Euclidean residual at the end, in the targets' units; infinite where a damped system was
    singular (no root found from that start).
    """
    low, high = np.full(3, -np.inf), np.full(3, np.inf)
    s, work = np.empty(3), workspace(coef.shape[0], degree)
    for row in range(targets.shape[0]):
        target, start = targets[row], starts[row]
        cost = levenberg_marquardt(target, start, low, high, max_iter, tol, coef, intercept, degree, s, work)
        solutions[row] = s
        misfit[row] = math.sqrt(cost) if cost >= 0.0 else np.inf


_ROOT = 1e-9  # m: decomposition._decomposed_solutions's, tau's search reaching its cross-point
_SAME = 1e-6  # rad: decomposition.solutions.SAME


@_jit
def _wrap(angle):
    return math.atan2(math.sin(angle), math.cos(angle))  # numpy's angle(exp(1j x))


@_jit
def _zyz(features, R):
    """R (3, 3) = Rz(a) Ry(b) Rz(c) from the five elements [R02, R12, R22, R20, R21] (``decomposition.residual``)."""
    a = math.atan2(features[1], features[0])
    b = math.atan2(math.hypot(features[0], features[1]), features[2])
    c = math.atan2(features[4], -features[3])
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    R[0, 0], R[0, 1], R[0, 2] = ca * cb * cc - sa * sc, -ca * cb * sc - sa * cc, ca * sb
    R[1, 0], R[1, 1], R[1, 2] = sa * cb * cc + ca * sc, -sa * cb * sc + ca * cc, sa * sb
    R[2, 0], R[2, 1], R[2, 2] = -sb * cc, sb * sc, cb


@_jit
def _stable_order(key, order):
    """order (c,) = the indices of key (c,) sorted, equal keys in index order (a stable argsort)."""
    for i in range(len(key)):
        order[i] = i
        j = i - 1
        while j >= 0 and key[order[j]] > key[i]:
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = i


@_jit
def collect(candidates, residual, reached, limits, centre, has_hint, joints, misfit, inside):
    """``decomposition.solutions.collect`` of one pose's candidates (c, 6) rad: solutions written, count returned.

    Each angle turned by whole turns (up to two) to the value inside ``limits`` nearest ``centre``
    (6,) rad (else the one nearest it); candidates sorted by residual (c,) m, those within ``SAME`` of
    an earlier reached one dropped with those not ``reached``; the rest ordered by distance to
    ``centre``, those inside the limits first without a hint. Writes joints (c, 6), misfit (c,) and
    inside (c,) from row 0; the rows beyond the count are left as they were.
    """
    c = candidates.shape[0]
    turned, within = np.empty((c, 6)), np.empty(c, dtype=np.bool_)
    for i in range(c):
        within[i] = True
        for j in range(6):
            best, chosen = np.inf, 0.0
            for k in range(-2, 3):
                t = candidates[i, j] + 2.0 * np.pi * k
                if limits[j, 0] <= t <= limits[j, 1] and abs(t - centre[j]) < best:
                    best, chosen = abs(t - centre[j]), t
            turned[i, j] = chosen if best < np.inf else centre[j] + _wrap(candidates[i, j] - centre[j])
            within[i] = within[i] and limits[j, 0] <= turned[i, j] <= limits[j, 1]
    key, order = np.empty(c), np.empty(c, dtype=np.int64)
    for i in range(c):
        r = residual[i] if residual[i] == residual[i] else np.inf
        key[i] = r if reached[i] else np.inf
    _stable_order(key, order)  # by residual first: of two equal candidates the better is kept
    distance, kept = np.empty(c), np.empty(c, dtype=np.bool_)
    for i in range(c):
        a = order[i]
        kept[i] = reached[a]
        for e in range(i):
            if kept[i] and reached[order[e]]:
                same = True
                for j in range(6):  # the largest gap below SAME: every gap is (the first above settles it)
                    if not abs(_wrap(turned[a, j] - turned[order[e], j])) < _SAME:
                        same = False
                        break
                kept[i] = not same
        total = 0.0
        for j in range(6):
            total += (turned[a, j] - centre[j]) ** 2
        distance[i] = math.sqrt(total)
    for i in range(c):
        key[i] = np.inf
        if kept[i]:
            key[i] = distance[i] if has_hint or within[order[i]] else distance[i] + 1e6
    ranked = np.empty(c, dtype=np.int64)
    _stable_order(key, ranked)
    count = 0
    for i in range(c):
        if kept[ranked[i]]:
            a = order[ranked[i]]
            joints[count], misfit[count], inside[count] = turned[a], residual[a], within[a]
            count += 1
    return count


@_jit
def _in_model_frame(opw, position, R, T, model):
    """model (4, 4): the tool pose (position (3,) m, R (3, 3)) in the nominal OPW model's frames; T is work space."""
    T[:3, :3], T[:3, 3] = R, position
    T[3, :3], T[3, 3] = 0.0, 1.0
    model_frame(opw, T, model)


@_jit
def every_solution(X, frame, tau, omega0, phi0, phi0_inverse, nominal, limits, centres, has_hint, tolerance, out):
    """``decomposition._decomposed_solutions.decomposition_solutions`` for each pose row X (n, 12).

    ``frame``, tau ... phi0_inverse as for ``decomposition._kernels.operation``; ``nominal`` is the
    nominal arm's (``ik_env.kernels.opw_arrays``, its wrist offset (3,) m, theta_0 (3,) rad and its
    cross-point at theta_0 (3,) m), ``limits`` (6, 2) rad, ``centres`` (n, 6) rad the hints or the
    reference joints (one row for all without ``has_hint``), ``tolerance`` (m) the self-check up to
    which a candidate reaches its pose. ``out`` is (joints (n, 8, 6), residual (n, 8), inside
    (n, 8), count (n,)), written, padded with NaN and False. Returns the largest count, or -1 at
    the first row the numpy path is to answer (a value not finite, a rotation block not clearly
    proper, a map not projected onto SO(3)): then the whole query is its.
    """
    joints, residual, inside, count = out
    t, five, rotation_tolerance, length = frame[0], frame[3], frame[4], frame[6]
    opw, offset, centre, arm = nominal
    d_phi = phi0[0].shape[0]
    tau_work, phi_work = workspace(3, tau[7]), workspace(d_phi, phi0[7])
    omega_basis, inverse_basis = basis_work(omega0[2]), basis_work(phi0_inverse[2])
    unbounded_low, unbounded_high = np.full(3, -np.inf), np.full(3, np.inf)
    R, omega, reference, turned = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    A = np.empty((3, 3))
    cross, wrist, values, features, s = np.empty(3), np.empty(3), np.empty(9), np.empty(d_phi), np.empty(3)
    arm_seeds, wrist_seeds = np.empty((4, 3)), np.empty((2, 6))
    T, model, identity = np.empty((4, 4)), np.empty((4, 4)), np.eye(3)
    candidates, checks, reached = np.empty((8, 6)), np.empty(8), np.empty(8, dtype=np.bool_)
    most = 0
    for row in range(X.shape[0]):
        p = X[row, :3]
        if not pose_of(X, row, R) or not proper(R, rotation_tolerance * _STRICTER):
            return -1
        for i in range(3):
            cross[i] = p[i] - (R[i, 0] * t[0] + R[i, 1] * t[1] + R[i, 2] * t[2])
        # tau from the nominal arm's four arm configurations of the cross-point (the tool frame at I).
        _in_model_frame(opw, cross + offset, identity, T, model)
        for a in range(4):
            opw_arm(opw, model, a, arm_seeds[a])
        projected = True
        for a in range(4):
            theta = candidates[2 * a, :3]
            cost = levenberg_marquardt(
                cross,
                arm_seeds[a, :3],
                unbounded_low,
                unbounded_high,
                tau[10],
                tau[11],
                tau[0],
                tau[1],
                tau[7],
                theta,
                tau_work,
            )
            root = cost >= 0.0 and math.sqrt(cost) <= _ROOT
            candidates[2 * a + 1, :3] = theta
            projected = projected and rotation_of(omega0, theta, omega, values, omega_basis)
            product3(omega, R, False, A)
            orientation_features(A, five, features)
            # phi_0 from the nominal wrist's two flips at theta_0, on the arm configuration nearest theta_0 (the same
            # for every orientation: the wrist centre is theta_0's).
            if five:
                _zyz(features, turned)
            else:
                projected = projected and project_to_so3(A, turned)
            for i in range(3):
                wrist[i] = centre[i] + turned[i, 0] * offset[0] + turned[i, 1] * offset[1] + turned[i, 2] * offset[2]
            _in_model_frame(opw, wrist, turned, T, model)
            opw_wrists(opw, model, arm, wrist_seeds[0], wrist_seeds[1])
            for b in range(2):
                c = 2 * a + b
                nu = candidates[c, 3:]
                start = wrist_seeds[b, 3:]
                levenberg_marquardt(
                    features,
                    start,
                    unbounded_low,
                    unbounded_high,
                    phi0[10],
                    phi0[11],
                    phi0[0],
                    phi0[1],
                    phi0[7],
                    s,
                    phi_work,
                )
                nu[:] = s
                projected = projected and rotation_of(phi0_inverse, nu, reference, values, inverse_basis)
                checks[c] = self_check(theta, omega, reference, A, p, tau, t, length, tau_work[0][0], tau_work[2])
                reached[c] = root and (checks[c] != checks[c] or checks[c] <= tolerance)
        if not projected:
            return -1
        centre_row = centres[row if has_hint else 0]
        count[row] = collect(
            candidates, checks, reached, limits, centre_row, has_hint, joints[row], residual[row], inside[row]
        )
        for c in range(8):  # the padding
            inside[row, c] = c < count[row] and inside[row, c]
            if c >= count[row]:
                joints[row, c], residual[row, c] = np.nan, np.nan
        most = max(most, count[row])
    return most
