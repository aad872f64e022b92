"""Levenberg-Marquardt for a batch of independent small least-squares problems at once.

Each problem i minimises |x_i - f(s_i)|^2 over s_i in a box; one call of ``model`` evaluates
f and its Jacobian for every problem still running, so the cost is a few vectorised calls per
iteration whatever the batch size, and each problem stops on its own.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["levenberg_marquardt"]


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
        step = np.linalg.solve(JtJ + lam[active, None, None] * (diagonal + 1e-12 * eye), g[..., None])[..., 0]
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
