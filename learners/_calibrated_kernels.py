"""``CalibratedIK.predict``'s common case compiled by numba, one query at a time.

For an arm whose nominal closed form is the OPW one (:class:`ik_env.closed_form.OPWStructure`):
the hint's search, then the nominal arm's eight solutions ordered like the training data
(``learners._calibrated_model.closed_form_starts``), each corrected for the calibrated model only
when its turn comes (most queries are solved by the first: the other seven corrections cost more
than the search) and starting the Levenberg-Marquardt search of ``learners._search`` on the
calibrated model, until one answer reaches the pose inside the widened training box
(``CalibratedIK``'s Notes). The same arithmetic as the numpy path, written out per row. A query
none of these starts solves is handed back: the numpy path answers it from the start (further
starts from training samples, the bounded refinement).
"""

from __future__ import annotations

import math

import numpy as np

from ik_env.kernels import model_frame, opw_solve
from ik_env.kernels import opw_branch as _opw_branch  # the OPW closed form, shared with decomposition
from learners._chain_kernels import (
    ANSWERED,
    AVAILABLE,
    FALL_BACK,
    REFINE,
    chain_pose,
    damped_least_squares,
    jit,
    levenberg_marquardt,
    mul4,
    rigid_inverse,
)

__all__ = ["ANSWERED", "AVAILABLE", "FALL_BACK", "REFINE", "answer", "candidates", "opw_solve", "search"]


@jit
def _turned(training, low, high, solution, turned):
    """``solution`` (6,) rad turned as ``learners._calibrated_model.closed_form_starts`` turns it: turned (6,) written.

    Each angle moves by whole turns to the one nearest the middle of the training box (low, high),
    or, beyond a joint limit, to the next inside. Returns whether every angle is inside the limits.
    """
    box_low, box_high = training
    turn = 2.0 * math.pi
    inside = True
    for j in range(6):
        middle = (box_low[j] + box_high[j]) / 2.0
        t = solution[j] + turn * np.rint((middle - solution[j]) / turn)
        if t > high[j] and t - turn >= low[j]:
            t -= turn
        if t < low[j] and t + turn <= high[j]:
            t += turn
        turned[j] = t
        inside = inside and low[j] <= t <= high[j]
    return inside


@jit
def branch_order(opw, training, joints, T_goal, low, high, solutions, order):
    """The nominal closed form's solutions (8, 6) rad of T_goal (4, 4) and their order (8,) as IK starts.

    ``learners._calibrated_model.closed_form_starts``'s order: reachable and inside the limits first,
    then least beyond the training joints' box (low, high), then nearest a training joint (N, 6),
    all of the nominal solutions (each branch is corrected for the calibrated model only when its
    search is asked for: :func:`branch_start`).
    """
    box_low, box_high = training
    reachable, turned = np.empty(8, dtype=np.bool_), np.empty((8, 6))
    opw_solve(opw, T_goal, solutions, reachable)
    primary, beyond = np.empty(8), np.empty(8)
    nearest = np.full(8, -1.0)  # asked only where the first two keys tie (a 6N-term loop each)
    for i in range(8):
        inside = _turned(training, low, high, solutions[i], turned[i])
        outside = 0.0
        for j in range(6):
            outside += max(box_low[j] - turned[i, j], 0.0) + max(turned[i, j] - box_high[j], 0.0)
        primary[i] = 0.0 if (reachable[i] and inside) else 1.0
        beyond[i] = outside
    for i in range(8):
        order[i] = i
    for i in range(1, 8):  # a stable insertion sort: np.lexsort's order of the three keys
        key = order[i]
        j = i - 1
        while j >= 0:
            other = order[j]
            later = primary[other] > primary[key] or (primary[other] == primary[key] and beyond[other] > beyond[key])
            if primary[other] == primary[key] and beyond[other] == beyond[key]:
                for b in (other, key):
                    if nearest[b] < 0.0:
                        nearest[b] = _nearest(turned[b], joints)
                later = nearest[other] > nearest[key]
            if not later:
                break
            order[j + 1] = other
            j -= 1
        order[j + 1] = key


@jit
def _nearest(q, joints):
    """The distance (rad, Euclidean over the six) from q (6,) to the nearest of joints (N, 6)."""
    closest = np.inf
    for n in range(joints.shape[0]):
        total = 0.0
        for j in range(6):
            total += (q[j] - joints[n, j]) ** 2
        closest = min(closest, total)
    return math.sqrt(closest)


@jit
def branch_start(opw, nominal, calibrated, training, T_goal, low, high, inset, corrections, branch, q, start, other):
    """One branch's nominal solution q (6,) corrected for the calibrated model, as IK starts.

    Writes start (6,) (turned as :func:`_turned`, moved inside the limits by ``inset``) and other
    (6,) (turned once more past a limit), and returns whether other differs from start: a
    solution beyond a joint limit in every turn starts once from each side of the gap. q is changed.
    """
    frames, model = np.empty((7, 4, 4)), np.empty((4, 4))
    at_nominal, at_calibrated = np.empty((4, 4)), np.empty((4, 4))
    inverse, difference, asked = np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4))
    for _ in range(corrections):
        # The nominal arm asked, on the branch, for the pose that puts the calibrated one at the goal
        # if their difference stayed as at the last answer: a Newton step on the branch.
        chain_pose(nominal, q, frames, at_nominal)
        chain_pose(calibrated, q, frames, at_calibrated)
        rigid_inverse(at_nominal, inverse)
        mul4(inverse, at_calibrated, difference)
        rigid_inverse(difference, inverse)
        mul4(T_goal, inverse, asked)
        model_frame(opw, asked, model)
        _opw_branch(opw, model, branch, q)
    turned, turn = np.empty(6), 2.0 * math.pi
    _turned(training, low, high, q, turned)
    differs = False
    for j in range(6):
        t = turned[j]
        o = t - turn if t > high[j] else (t + turn if t < low[j] else t)
        differs = differs or o != t
        start[j] = min(max(t, low[j] + inset[j]), high[j] - inset[j])
        other[j] = min(max(o, low[j] + inset[j]), high[j] - inset[j])
    return differs


@jit
def closed_form_starts(opw, nominal, calibrated, training, joints, T_goal, low, high, inset, corrections, starts):
    """``learners._calibrated_model.closed_form_starts`` of one pose T_goal (4, 4): starts (16, 6) written.

    Returns usable (16,) bool. ``training``: the training joints' box, low (6,) and high (6,) rad;
    ``joints`` (N, 6): the training joints. Every branch corrected (``predict_all``'s candidates);
    :func:`search` corrects them one at a time, as its searches need them.
    """
    solutions, order = np.empty((8, 6)), np.empty(8, dtype=np.int64)
    branch_order(opw, training, joints, T_goal, low, high, solutions, order)
    usable = np.ones(16, dtype=np.bool_)
    for i in range(8):
        b = order[i]
        usable[8 + i] = branch_start(
            opw,
            nominal,
            calibrated,
            training,
            T_goal,
            low,
            high,
            inset,
            corrections,
            b,
            solutions[b],
            starts[i],
            starts[8 + i],
        )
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
    search (``has_hint``), then the closed form's sixteen starts (each branch corrected when its
    first start's turn comes), then the training samples nearest in features; beyond the reach
    sphere the first closed-form start and the nearest sample only.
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
    solutions, order = np.empty((8, 6)), np.empty(8, dtype=np.int64)
    branch_order(opw, training, joints, T_goal, low, high, solutions, order)
    others, differs = np.empty((8, 6)), np.zeros(8, dtype=np.bool_)
    best_cost_penalty[0], best_cost_penalty[1] = np.inf, np.inf
    for k in range(1 if beyond else 8):  # beyond the reach sphere: the first start only
        b = order[k]
        branch = (corrections, b, solutions[b], start, others[k])
        differs[k] = branch_start(opw, nominal, calibrated, training, T_goal, low, high, inset, *branch)
        if k == 0:
            best[:] = start
        done = _attempt(model, settings, target, start, s, best, best_cost_penalty)
        if done != 0:
            return ANSWERED if done > 0 else FALL_BACK
    for k in range(0 if beyond else 8):  # then those turned once more past a limit
        if differs[k]:
            done = _attempt(model, settings, target, others[k], s, best, best_cost_penalty)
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
