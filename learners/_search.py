"""What the PSOM and ``InverseByForward`` share: their numerical search, and a parameter constraint.

``levenberg_marquardt`` solves a batch of independent small least-squares problems at once:
each problem i minimises |x_i - f(s_i)|^2 over s_i in a box, one call of ``model`` evaluates f
and its Jacobian for every problem still running, so the cost is a few vectorised calls per
iteration whatever the batch size, and each problem stops on its own.

``multi_start_search`` runs it from several starts per query: the stored point (a PSOM node, a
training sample) nearest the query, then next-nearest ones lying apart from every start before,
until the query's residual is good enough.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from sklearn.utils._param_validation import Interval

__all__ = ["NumericInterval", "levenberg_marquardt", "multi_start_search"]

# Candidates per start drawn from the nearest stored points: enough that ``n_starts`` of them
# usually lie apart from each other.
_POOL_PER_START = 8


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

    Returns
    -------
    s : ndarray, shape (B, m)
    cost : ndarray, shape (B,)
        The final squared residual norms.
    """
    s = np.array(start, dtype=np.float64)
    values, jacobian = model(s)
    residual = targets - values
    cost = np.sum(residual**2, axis=1)
    lam = np.full(len(s), 1e-3)
    active = np.arange(len(s))
    eye = np.eye(s.shape[1])
    for _ in range(max_iter):
        J = jacobian[active]
        JtJ = np.einsum("bdi,bdj->bij", J, J)
        g = np.einsum("bdi,bd->bi", J, residual[active])
        diagonal = np.diagonal(JtJ, axis1=1, axis2=2)[:, None, :] * eye
        step = _damped_step(JtJ + lam[active, None, None] * (diagonal + 1e-12 * eye), g[..., None])
        trial = np.clip(s[active] + step, low, high)
        t_values, t_jacobian = model(trial)
        t_residual = targets[active] - t_values
        t_cost = np.sum(t_residual**2, axis=1)
        accept = t_cost < cost[active]
        rows = active[accept]
        s[rows], cost[rows], residual[rows], jacobian[rows] = (
            trial[accept],
            t_cost[accept],
            t_residual[accept],
            t_jacobian[accept],
        )
        lam[active] = np.where(accept, lam[active] / 3.0, lam[active] * 4.0)
        done = (np.max(np.abs(step), axis=1) < tol) | (lam[active] > 1e10) | (cost[active] < 1e-26)
        active = active[~done]
        if not len(active):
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
    acceptable: Callable[[NDArray], NDArray] | None = None,
) -> tuple[NDArray, NDArray]:
    """Minimise |targets - f(s)|^2 per row by Levenberg-Marquardt from up to ``n_starts`` starts.

    The starts of a query are stored points: the one nearest the query, then the next-nearest
    ones (among the ``8 n_starts`` nearest) that are ``apart`` from every start before, since a
    poor minimum's neighbours tend to lie in its basin. Attempt k runs, batched, on the queries
    whose best residual so far is above the good-enough level and which have a k-th start; each
    query keeps its best answer.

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
        Most starts per query, >= 1.
    apart : callable
        ``apart(a, b)`` with ids a, b (B,) says (B,) bool whether point a may start after b.
    good_enough : float or callable
        A residual norm |targets - f(s)| at or below which a query stops, or a function of the
        first attempt's residual norms (B,) returning it.
    max_iter : int
        Levenberg-Marquardt iterations per attempt.
    tol : float
        A search stops when its step is below this, in the units of s.
    acceptable : callable, optional
        ``acceptable(s)`` with s (B, m) says (B,) bool whether an answer may be kept (e.g. inside
        a robot's joint limits): an acceptable answer beats any other, and a query whose best
        answer is not acceptable goes on to its next start.

    Returns
    -------
    s : ndarray, shape (B, m)
        Each query's best answer.
    cost : ndarray, shape (B,)
        Its squared residual norm.
    """
    pool = min(_POOL_PER_START * n_starts, tree.n)
    _, candidates = tree.query(targets, k=pool)
    chosen, count = _choose_starts(candidates.reshape(len(targets), pool), n_starts, apart)
    best = starts[chosen[:, 0]].astype(np.float64)
    best_cost = np.full(len(targets), np.inf)
    best_ok = np.zeros(len(targets), dtype=bool)
    pending = np.arange(len(targets))
    for attempt in range(n_starts):
        # A query out of distinct starts is done: a repeated start repeats its answer.
        pending = pending[count[pending] > attempt]
        if not len(pending):
            break
        s, cost = levenberg_marquardt(
            model, targets[pending], starts[chosen[pending, attempt]], low, high, max_iter=max_iter, tol=tol
        )
        ok = np.ones(len(s), dtype=bool) if acceptable is None else acceptable(s)
        was_ok = best_ok[pending]
        better = (ok & ~was_ok) | ((ok == was_ok) & (cost < best_cost[pending]))
        rows = pending[better]
        best[rows], best_cost[rows], best_ok[rows] = s[better], cost[better], ok[better]
        if attempt == 0:
            limit = good_enough(np.sqrt(cost)) if callable(good_enough) else good_enough
        pending = pending[(np.sqrt(best_cost[pending]) > limit) | ~best_ok[pending]]
    return best, best_cost
