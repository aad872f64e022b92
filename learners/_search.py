"""What the PSOM, ``InverseByForward`` and ``CalibratedIK`` share: their numerical search, and a parameter constraint.

``levenberg_marquardt`` solves a batch of independent small least-squares problems at once:
each problem i minimises |x_i - f(s_i)|^2 over s_i in a box, one call of ``model`` evaluates f
and its Jacobian for every problem still running, so the cost is a few vectorised calls per
iteration whatever the batch size, and each problem stops on its own.

``multi_start_search`` runs it from several starts per query: any given first (a hint, a closed
form's solutions), then the stored point (a PSOM node, a training sample) nearest the query, then
next-nearest ones lying apart from every start before, until the query's residual is good enough
and its answer acceptable.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import validate_data

from decomposition.validation import validated_rows as unchanged_rows

__all__ = [
    "NumericInterval",
    "levenberg_marquardt",
    "multi_start_search",
    "nearest_stored",
    "validated_rows",
]

# Candidates per start drawn from the nearest stored points: enough that ``n_starts`` of them
# usually lie apart from each other.
_POOL_PER_START = 8
# Up to this many stored points, the nearest is found by brute force, in blocks of queries.
_BRUTE_FORCE = 256
_BLOCK = 512
# Levenberg-Marquardt: the first damping, and the damping at which a problem stops.
_LAMBDA, _LAMBDA_MAX = 1e-3, 1e10


class NumericInterval(Interval):
    """sklearn's ``Interval`` constraint, refusing booleans, which Python counts as ints.

    Parameters
    ----------
    type : {numbers.Integral, numbers.Real}
    left, right : float or None
        The bounds; None is unbounded.
    closed : {"left", "right", "both", "neither"}
    """

    def is_satisfied_by(self, val: object) -> bool:
        return not isinstance(val, bool | np.bool_) and super().is_satisfied_by(val)


def validated_rows(estimator: object, X: object) -> NDArray[np.float64]:
    """X checked as ``validate_data(estimator, X, reset=False, dtype=np.float64)`` checks it, without
    its cost for an array it would return unchanged (``decomposition``'s fast check)."""
    rows = unchanged_rows(estimator, X)
    return validate_data(estimator, X, reset=False, dtype=np.float64) if rows is None else rows


def _damped_step(JtJ: NDArray, g: NDArray) -> NDArray[np.float64]:
    """Steps (B, m) of the damped normal equations (B, m, m) (B, m, 1); the least-norm step where a
    model's Jacobian is rank deficient past what the damping lifts (a joint the forward model was
    never shown, whose column of J is zero)."""
    try:
        return np.linalg.solve(JtJ, g)[..., 0]
    except np.linalg.LinAlgError:
        return (np.linalg.pinv(JtJ) @ g)[..., 0]


def levenberg_marquardt(
    model: Callable[[NDArray], tuple[NDArray, NDArray]],
    targets: NDArray,
    start: NDArray,
    low: NDArray,
    high: NDArray,
    *,
    max_iter: int = 30,
    tol: float = 1e-10,
    cost_min: float = 1e-26,
) -> tuple[NDArray, NDArray]:
    """Minimise |targets - f(s)|^2 for each row, from ``start``, inside [low, high].

    Parameters
    ----------
    model : callable
        ``model(s)`` with s (B, m) returns f(s) (B, d) and df/ds (B, d, m).
    targets : ndarray, shape (B, d)
    start : ndarray, shape (B, m)
    low, high : ndarray, shape (m,)
        The box the solutions stay in (steps are clipped to it).
    max_iter : int
    tol : float
        A problem stops when its step is below this, in the units of s.
    cost_min : float
        Or when its squared residual is below this.

    Returns
    -------
    s : ndarray, shape (B, m)
    cost : ndarray, shape (B,)
        The final squared residual norms.
    """
    s = np.array(start, dtype=np.float64)
    if len(s) == 1:
        return _one_problem(model, targets, s, low, high, max_iter=max_iter, tol=tol, cost_min=cost_min)
    values, jacobian = model(s)
    residual = targets - values
    cost = np.einsum("bd,bd->b", residual, residual)
    lam = np.full(len(s), _LAMBDA)
    n = len(s)
    active = np.arange(n)
    # Each row's damping adds lam (diag(J^T J) + 1e-12) to the diagonal of J^T J (Marquardt's scaling).
    diagonal = (slice(None), *np.diag_indices(s.shape[1]))
    for _ in range(max_iter):
        # While every problem runs the arrays are used whole, not gathered.
        every = len(active) == n
        J = jacobian if every else jacobian[active]
        Jt = np.swapaxes(J, 1, 2)
        JtJ = Jt @ J
        g = Jt @ (residual if every else residual[active])[..., None]
        damping = lam if every else lam[active]
        JtJ[diagonal] += damping[:, None] * (JtJ[diagonal] + 1e-12)
        step = _damped_step(JtJ, g)
        trial = np.minimum(np.maximum((s if every else s[active]) + step, low), high)
        t_values, t_jacobian = model(trial)
        t_residual = (targets if every else targets[active]) - t_values
        t_cost = np.einsum("bd,bd->b", t_residual, t_residual)
        accept = t_cost < (cost if every else cost[active])
        rows = active[accept]
        s[rows], cost[rows], residual[rows], jacobian[rows] = (
            trial[accept],
            t_cost[accept],
            t_residual[accept],
            t_jacobian[accept],
        )
        damping = np.where(accept, damping / 3.0, damping * 4.0)
        lam[active] = damping
        done = (np.max(np.abs(step), axis=1) < tol) | (damping > _LAMBDA_MAX) | (cost[active] < cost_min)
        if done.all():
            break
        if done.any():
            active = active[~done]
    return s, cost


def _one_problem(
    model: Callable[[NDArray], tuple[NDArray, NDArray]],
    targets: NDArray,
    s: NDArray,
    low: NDArray,
    high: NDArray,
    *,
    max_iter: int,
    tol: float,
    cost_min: float,
) -> tuple[NDArray, NDArray]:
    """``levenberg_marquardt`` for one problem (B = 1): the same operations on the same (1, ...)
    arrays, so the same answer, with the bookkeeping of accepted steps and stopped rows in
    Python scalars (a single query's search is a few dozen small numpy calls an iteration)."""
    values, jacobian = model(s)
    residual = targets - values
    cost = np.einsum("bd,bd->b", residual, residual)
    lam = np.full(1, _LAMBDA)
    diagonal = (slice(None), *np.diag_indices(s.shape[1]))
    for _ in range(max_iter):
        Jt = np.swapaxes(jacobian, 1, 2)
        JtJ = Jt @ jacobian
        g = Jt @ residual[..., None]
        JtJ[diagonal] += lam[:, None] * (JtJ[diagonal] + 1e-12)
        step = _damped_step(JtJ, g)
        trial = np.minimum(np.maximum(s + step, low), high)
        t_values, t_jacobian = model(trial)
        t_residual = targets - t_values
        t_cost = np.einsum("bd,bd->b", t_residual, t_residual)
        if t_cost[0] < cost[0]:
            s, cost, residual, jacobian = trial, t_cost, t_residual, t_jacobian
            lam = lam / 3.0
        else:
            lam = lam * 4.0
        if float(np.abs(step).max()) < tol or lam[0] > _LAMBDA_MAX or cost[0] < cost_min:
            break
    return s, cost


def _choose_starts(
    candidates: NDArray, n_starts: int, apart: Callable[[NDArray, NDArray], NDArray]
) -> tuple[NDArray, NDArray]:
    """Up to ``n_starts`` of each query's candidates (B, pool), nearest first, pairwise apart.

    Returns the chosen candidate ids (B, n_starts) and how many were found per query (B,); the
    columns from that count on repeat the nearest candidate and are not to be used.
    """
    chosen = np.repeat(candidates[:, :1], n_starts, axis=1)
    count = np.ones(len(candidates), dtype=int)
    for c in range(1, candidates.shape[1]):
        far = np.ones(len(candidates), dtype=bool)
        for j in range(n_starts):
            far &= apart(candidates[:, c], chosen[:, j]) | (j >= count)
        take = far & (count < n_starts)
        chosen[take, count[take]] = candidates[take, c]
        count[take] += 1
    return chosen, count


def nearest_stored(tree: cKDTree, X: NDArray) -> NDArray[np.intp]:
    """The id of the stored point nearest each row of X (B, d), shape (B,).

    A few hundred points are compared by brute force (2 us for one query, against 12 us for a
    ``cKDTree`` query, whose fixed cost dominates); the choice depends only on the number of
    points, so a query gets the same start alone as in a batch.
    """
    data = tree.data
    if tree.n <= _BRUTE_FORCE:
        if len(X) == 1:
            return np.argmin(np.sum((data - X) ** 2, axis=1))[None]
        index = np.empty(len(X), dtype=np.intp)
        for block in range(0, len(X), _BLOCK):  # bounded memory for a large batch
            chunk = X[block : block + _BLOCK]
            index[block : block + _BLOCK] = np.argmin(np.sum((chunk[:, None, :] - data) ** 2, axis=2), axis=1)
        return index
    return np.asarray(tree.query(X)[1], dtype=np.intp).reshape(len(X))


def multi_start_search(
    model: Callable[[NDArray], tuple[NDArray, NDArray]],
    targets: NDArray,
    tree: cKDTree,
    starts: NDArray,
    low: NDArray,
    high: NDArray,
    *,
    n_starts: int,
    apart: Callable[[NDArray, NDArray], NDArray],
    good_enough: float | Callable[[NDArray], float],
    max_iter: int,
    tol: float,
    penalty: Callable[[NDArray, NDArray], NDArray] | None = None,
    first: NDArray | None = None,
    first_usable: NDArray | None = None,
) -> tuple[NDArray, NDArray]:
    """Minimise |targets - f(s)|^2 per row by Levenberg-Marquardt from up to ``n_starts`` stored starts.

    The stored starts of a query are stored points: the one nearest the query, then the
    next-nearest ones (among the ``8 n_starts`` nearest) that are ``apart`` from every start
    before, since a poor minimum's neighbours tend to lie in its basin. Any ``first`` starts of a
    query come before them. Attempt k runs, batched, on the queries not yet solved that have a
    k-th start; each query keeps its best answer, and is solved once that answer is at the
    good-enough level with no penalty. The further stored starts are only chosen for the queries
    left unsolved by the nearest one: most queries cost one nearest-point look-up and one search.

    Parameters
    ----------
    model : callable
        ``model(s)`` with s (B, m) returns f(s) (B, d) and df/ds (B, d, m).
    targets : ndarray, shape (B, d)
    tree : cKDTree
        The N stored points in the metric of ``targets``; a point's id is its index in the tree.
    starts : ndarray, shape (N, m)
        The start s of each stored point.
    low, high : ndarray, shape (m,)
        The box the solutions stay in.
    n_starts : int
        Most stored starts per query, >= 1.
    apart : callable
        ``apart(a, b)`` with ids a, b (B,) says (B,) bool whether point a may start after b.
    good_enough : float or callable
        A residual norm |targets - f(s)| at or below which a query stops, or a function of the
        first attempt's residual norms (B,) returning it.
    max_iter : int
        Levenberg-Marquardt iterations per attempt.
    tol : float
        A search stops when its step is below this, in the units of s.
    penalty : callable, optional
        ``penalty(s, cost)`` with answers s (B, m) and their squared residual norms (B,) says
        (B,) how far each answer is from an acceptable one: 0 for acceptable, inf for never (an
        answer beyond a robot's joint limits), or a distance to prefer the least beyond a soft
        bound. Answers compare by penalty, then by cost; a query whose best answer has a penalty
        goes on to its next start. None: every answer is acceptable.
    first : ndarray, shape (B, K, m), optional
        Starts per query tried before the stored points, in order (the previous answer in a
        control loop; a closed form's solutions). Rows are clipped to [low, high].
    first_usable : ndarray of bool, shape (B, K), optional
        Which of ``first`` to try; None tries them all.

    Returns
    -------
    s : ndarray, shape (B, m)
        Each query's best answer.
    cost : ndarray, shape (B,)
        Its squared residual norm.
    """
    n = len(targets)
    best = np.empty((n, starts.shape[1]))
    best_cost = np.full(n, np.inf)
    best_penalty = np.full(n, np.inf)
    limit = None

    def attempt(rows: NDArray, start: NDArray) -> None:
        """Search the queries ``rows`` from ``start``, keeping each one's better answer."""
        nonlocal limit
        s, cost = levenberg_marquardt(model, targets[rows], start, low, high, max_iter=max_iter, tol=tol)
        short = np.zeros(len(s)) if penalty is None else penalty(s, cost)
        was = best_penalty[rows]
        better = (short < was) | ((short == was) & (cost < best_cost[rows]))
        chosen = rows[better]
        best[chosen], best_cost[chosen], best_penalty[chosen] = s[better], cost[better], short[better]
        if limit is None:
            limit = good_enough(np.sqrt(cost)) if callable(good_enough) else good_enough

    def unsolved(rows: NDArray) -> NDArray:
        """The queries of ``rows`` whose best answer is above the good-enough level or has a penalty."""
        if limit is None:  # nothing searched yet
            return rows
        return rows[(np.sqrt(best_cost[rows]) > limit) | (best_penalty[rows] > 0.0)]

    pending = np.arange(n)
    if first is not None:
        first = np.minimum(np.maximum(first, low), high)
        best[:] = first[:, 0]
        for k in range(first.shape[1]):
            rows = pending if first_usable is None else pending[first_usable[pending, k]]
            if len(rows):
                attempt(rows, first[rows, k])
                pending = unsolved(pending)
            if not len(pending):
                return best, best_cost
    nearest = nearest_stored(tree, targets[pending])
    if first is None:
        best[:] = starts[nearest]
    attempt(pending, starts[nearest])
    pending = unsolved(pending)
    if not len(pending) or n_starts == 1:
        return best, best_cost
    # The further starts, for the queries left (the first of them is the nearest point, tried already).
    pool = min(_POOL_PER_START * n_starts, tree.n)
    _, candidates = tree.query(targets[pending], k=pool)
    chosen, count = _choose_starts(candidates.reshape(len(pending), pool), n_starts, apart)
    position = np.empty(n, dtype=np.intp)
    position[pending] = np.arange(len(pending))
    for k in range(1, n_starts):
        # A query out of distinct starts is done: a repeated start repeats its answer.
        pending = pending[count[position[pending]] > k]
        if not len(pending):
            break
        attempt(pending, starts[chosen[position[pending], k]])
        pending = unsolved(pending)
    return best, best_cost
