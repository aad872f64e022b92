"""``CalibratedIK.predict``'s common case compiled by numba, one query at a time.

For an arm whose nominal closed form is the OPW one (:class:`ik_env.closed_form.OPWStructure`):
the hint's search, then the nominal arm's eight solutions corrected for the calibrated model and
ordered like the training data (``learners._calibrated_model.closed_form_starts``), each starting
the Levenberg-Marquardt search of ``learners._search`` on the calibrated model until one answer
reaches the pose inside the widened training box (``CalibratedIK``'s Notes). The same arithmetic as
the numpy path, written out per row. A query none of these starts solves is handed back: the
numpy path answers it from the start (further starts from training samples, the bounded refinement).
"""

from __future__ import annotations

import math

import numpy as np

from ik_env.kernels import opw_branch as _opw_branch  # the OPW closed form, shared with decomposition
from ik_env.kernels import opw_solve
from learners._chain_kernels import (
    ANSWERED,
    AVAILABLE,
    FALL_BACK,
    REFINE,
    chain_frames,
    damped_least_squares,
    jit,
    levenberg_marquardt,
    mul4,
)

__all__ = ["ANSWERED", "AVAILABLE", "FALL_BACK", "REFINE", "answer", "candidates", "opw_solve", "search"]


@jit
def _model_frame(opw, T, model):
    """model (4, 4) = B^-1 T F^-1: the tool pose T in the OPW model's frames."""
    half = np.empty((4, 4))
    mul4(opw[1], T, half)
    mul4(half, opw[2], model)


@jit
def _pose(chain, q, T, out):
    """The tool pose out (4, 4) of a chain (``learners._chain_kernels.features``'s tuple) at joints q."""
    base, links, offset, tool_t, tool_R = chain
    chain_frames(base, links, q, offset, T)
    for a in range(3):
        out[a, 3] = T[6, a, 3] + T[6, a, 0] * tool_t[0] + T[6, a, 1] * tool_t[1] + T[6, a, 2] * tool_t[2]
        for b in range(3):
            out[a, b] = T[6, a, 0] * tool_R[0, b] + T[6, a, 1] * tool_R[1, b] + T[6, a, 2] * tool_R[2, b]
    out[3, :3], out[3, 3] = 0.0, 1.0


@jit
def _rigid_inverse(T, out):
    for a in range(3):
        for b in range(3):
            out[a, b] = T[b, a]
        out[a, 3] = -(T[0, a] * T[0, 3] + T[1, a] * T[1, 3] + T[2, a] * T[2, 3])
    out[3, :3], out[3, 3] = 0.0, 1.0


@jit
def closed_form_starts(opw, nominal, calibrated, training, joints, T_goal, low, high, inset, corrections, starts):
    """``learners._calibrated_model.closed_form_starts`` of one pose T_goal (4, 4): starts (16, 6) written.

    Returns usable (16,) bool. ``training``: the training joints' box, low (6,) and high (6,) rad;
    ``joints`` (N, 6): the training joints.
    """
    solutions, reachable = np.empty((8, 6)), np.empty(8, dtype=np.bool_)
    opw_solve(opw, T_goal, solutions, reachable)
    frames, model = np.empty((7, 4, 4)), np.empty((4, 4))
    at_nominal, at_calibrated = np.empty((4, 4)), np.empty((4, 4))
    inverse, difference, asked = np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4))
    for _ in range(corrections):
        # The nominal arm asked, on each branch, for the pose that puts the calibrated one at the goal
        # if their difference stayed as at the last answer: a Newton step on the branch.
        for branch in range(8):
            _pose(nominal, solutions[branch], frames, at_nominal)
            _pose(calibrated, solutions[branch], frames, at_calibrated)
            _rigid_inverse(at_nominal, inverse)
            mul4(inverse, at_calibrated, difference)
            _rigid_inverse(difference, inverse)
            mul4(T_goal, inverse, asked)
            _model_frame(opw, asked, model)
            reachable[branch] = _opw_branch(opw, model, branch, solutions[branch])
    box_low, box_high = training
    turn = 2.0 * math.pi
    turned = np.empty((8, 6))
    primary, beyond, nearest = np.empty(8), np.empty(8), np.empty(8)
    for i in range(8):
        inside = True
        outside = 0.0
        for j in range(6):
            middle = (box_low[j] + box_high[j]) / 2.0
            t = solutions[i, j] + turn * np.rint((middle - solutions[i, j]) / turn)
            if t > high[j] and t - turn >= low[j]:
                t -= turn
            if t < low[j] and t + turn <= high[j]:
                t += turn
            turned[i, j] = t
            inside = inside and low[j] <= t <= high[j]
            outside += max(box_low[j] - t, 0.0) + max(t - box_high[j], 0.0)
        primary[i] = 0.0 if (reachable[i] and inside) else 1.0
        beyond[i] = outside
        closest = np.inf
        for n in range(joints.shape[0]):
            total = 0.0
            for j in range(6):
                total += (turned[i, j] - joints[n, j]) ** 2
            closest = min(closest, total)
        nearest[i] = math.sqrt(closest)
    order = np.arange(8)
    for i in range(1, 8):  # a stable insertion sort: np.lexsort's order of the three keys
        key = order[i]
        j = i - 1
        while j >= 0:
            other = order[j]
            later = primary[other] > primary[key] or (
                primary[other] == primary[key]
                and (beyond[other] > beyond[key] or (beyond[other] == beyond[key] and nearest[other] > nearest[key]))
            )
            if not later:
                break
            order[j + 1] = other
            j -= 1
        order[j + 1] = key
    usable = np.ones(16, dtype=np.bool_)
    for i in range(8):
        differs = False
        for j in range(6):
            t = turned[order[i], j]
            o = t - turn if t > high[j] else (t + turn if t < low[j] else t)
            differs = differs or o != t
            starts[i, j] = min(max(t, low[j] + inset[j]), high[j] - inset[j])
            starts[8 + i, j] = min(max(o, low[j] + inset[j]), high[j] - inset[j])
        usable[8 + i] = differs
    return usable


@jit
def _attempt(model, settings, target, start, s, best, best_cost_penalty):
    """One search from ``start``, kept in best (6,) if better (``learners._search.multi_start_search``).

    ``best_cost_penalty`` (2,): the best answer's squared residual and penalty, updated. Returns
    1 where the best answer now solves the query, 0 where not, -1 where a damped system was singular.
    """
    L, low, high, _, max_iter, tol, solved, _ = settings
    box_low, box_high = model[5]
    cost = levenberg_marquardt(model[2], L, target, start, low, high, max_iter, tol, s)
    if cost < 0.0:
        return -1  # the numpy path's pseudo-inverse answers
    penalty = np.inf
    if math.sqrt(cost) <= solved:  # reaching the pose first, then the widened training box
        penalty = 0.0
        for a in range(6):
            penalty += max(box_low[a] - s[a], 0.0) + max(s[a] - box_high[a], 0.0)
    if penalty < best_cost_penalty[1] or (penalty == best_cost_penalty[1] and cost < best_cost_penalty[0]):
        best[:] = s
        best_cost_penalty[0], best_cost_penalty[1] = cost, penalty
    return 1 if math.sqrt(best_cost_penalty[0]) <= solved and best_cost_penalty[1] <= 0.0 else 0


@jit
def search(model, settings, X, has_hint, hint, best, best_cost_penalty):
    """``CalibratedIK.predict``'s search for one pose X (12,): best (6,) rad written.

    ``model``: (OPW arrays, nominal chain, calibrated chain, training box (low, high), training
    joints (N, 6), widened box (low, high), training features (N, 12), their starts (N, 6) inside
    the limits, ``n_starts``, the joint distance ``apart`` (rad) further starts keep, the reach
    sphere's centre (3,) m and radius m), as ``learners._calibrated_fast`` builds them. The hint's
    search (``has_hint``), then the closed form's sixteen starts, then the training samples nearest
    in features; beyond the reach sphere the first closed-form start and the nearest sample only.
    Returns ``ANSWERED`` where an answer solves the query (or it is beyond reach), ``REFINE`` where
    none does (best is the best found, to refine by the bounded solve), ``FALL_BACK`` where a
    damped system was singular.
    """
    opw, nominal, calibrated, training, joints, _, stored, stored_starts, n_starts, apart, centre, radius = model
    L, low, high, inset, max_iter, tol, solved, corrections = settings
    target, start, s = np.empty(12), np.empty(6), np.empty(6)
    T_goal = np.zeros((4, 4))
    for a in range(3):
        target[a] = T_goal[a, 3] = X[a]
        for b in range(3):
            T_goal[a, b] = X[3 + 3 * a + b]
            target[3 + 3 * a + b] = L * X[3 + 3 * a + b]
    T_goal[3, 3] = 1.0
    if has_hint:
        for a in range(6):
            start[a] = min(max(hint[a], low[a] + inset[a]), high[a] - inset[a])
        cost = levenberg_marquardt(calibrated, L, target, start, low, high, max_iter, tol, s)
        if cost >= 0.0 and math.sqrt(cost) <= solved:
            best[:] = s
            best_cost_penalty[0], best_cost_penalty[1] = cost, 0.0
            return ANSWERED
    distance = 0.0
    for a in range(3):
        distance += (X[a] - centre[a]) ** 2
    beyond = math.sqrt(distance) > radius + 1e-9  # learners._calibrated_model.beyond_reach
    starts = np.empty((16, 6))
    usable = closed_form_starts(
        opw, nominal, calibrated, training, joints, T_goal, low, high, inset, corrections, starts
    )
    best[:] = starts[0]
    best_cost_penalty[0], best_cost_penalty[1] = np.inf, np.inf
    for k in range(1 if beyond else 16):  # beyond the reach sphere: the first start only
        if usable[k]:
            done = _attempt(model, settings, target, starts[k], s, best, best_cost_penalty)
            if done != 0:
                return ANSWERED if done > 0 else FALL_BACK
    # The training samples nearest in features, then next-nearest ones apart from the starts before.
    distance = np.empty(stored.shape[0])
    for m in range(stored.shape[0]):
        total = 0.0
        for a in range(12):
            total += (stored[m, a] - target[a]) ** 2
        distance[m] = total
    order = np.argsort(distance)
    chosen = np.empty(n_starts, dtype=np.int64)
    chosen[0], count = order[0], 1
    for c in range(1, min(8 * n_starts, stored.shape[0])):
        if count == n_starts:
            break
        far = True
        for j in range(count):
            total = 0.0
            for a in range(6):
                total += (joints[order[c], a] - joints[chosen[j], a]) ** 2
            far = far and math.sqrt(total) >= apart
        if far:
            chosen[count] = order[c]
            count += 1
    for k in range(1 if beyond else count):
        done = _attempt(model, settings, target, stored_starts[chosen[k]], s, best, best_cost_penalty)
        if done != 0:
            return ANSWERED if done > 0 else FALL_BACK
    return ANSWERED if beyond else REFINE  # no refinement beyond reach, as the numpy path


@jit
def answer(model, settings, X, has_hint, hint, out, cost, status):
    """:func:`search` for each pose X (n, 12) with hints (n, 6) if ``has_hint``: out (n, 6), cost (n,), status (n,)."""
    best_cost_penalty = np.empty(2)
    for n in range(X.shape[0]):
        status[n] = search(model, settings, X[n], has_hint, hint[n if has_hint else 0], out[n], best_cost_penalty)
        cost[n] = best_cost_penalty[0]


@jit
def candidates(model, settings, X, joints, misfit, status):
    """``learners._solutions.calibrated_candidates`` for each pose X (n, 12), by the closed form's starts.

    The eight closed-form starts of each pose corrected for the calibrated model (unbounded), each
    followed by ``decomposition.solutions.damped_least_squares``: joints (n, 8, 6) rad and misfit
    (n, 8) m written; status (n,) ``FALL_BACK`` where a damped system was singular.
    """
    opw, nominal, calibrated, training, known = model[0], model[1], model[2], model[3], model[4]
    L, max_iter, corrections = settings[0], settings[4], settings[7]
    free, zero = np.full(6, np.inf), np.zeros(6)
    target, starts, T_goal = np.empty(12), np.empty((16, 6)), np.zeros((4, 4))
    T_goal[3, 3] = 1.0
    for n in range(X.shape[0]):
        status[n] = ANSWERED
        for a in range(3):
            target[a] = T_goal[a, 3] = X[n, a]
            for b in range(3):
                T_goal[a, b] = X[n, 3 + 3 * a + b]
                target[3 + 3 * a + b] = L * X[n, 3 + 3 * a + b]
        closed_form_starts(opw, nominal, calibrated, training, known, T_goal, -free, free, zero, corrections, starts)
        for k in range(8):
            misfit[n, k] = damped_least_squares(calibrated, L, target, starts[k], max_iter, 1e-14, joints[n, k])
            if misfit[n, k] < 0.0:
                status[n] = FALL_BACK
