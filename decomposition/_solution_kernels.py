"""Compiled searches of ``DecomposedIK.predict_all``: tau's and phi_0's forward models solved from every branch's start.

``predict_all`` solves each component's forward model from up to eight starts a pose (the nominal
arm's closed-form configurations, ``decomposition._decomposed_solutions``). On its numpy path each
solve is a vectorised damped least squares whose Jacobian comes from central differences: tens of
milliseconds a pose, nearly all of it array dispatch. For the exact set-up (forward models linear
in the kinematic basis, ``decomposition._compiled``'s "exact" kind) this kernel runs
``decomposition._kernels.levenberg_marquardt``, the compiled operation's own search with the
basis' analytic Jacobian, once per start, unbounded as the numpy path's solves are.
"""

from __future__ import annotations

import math

import numpy as np

from decomposition._kernels import _jit, levenberg_marquardt


@_jit
def solve_from(targets, starts, coef, intercept, degree, max_iter, tol, solutions, misfit):
    """Each target (m, d) solved from its start (m, 3): solutions (m, 3) rad and misfits (m,) written.

    ``coef`` (d, T), ``intercept`` (d,) and ``degree`` are the forward model's basis map. A misfit is
    the Euclidean residual at the end, in the targets' units; infinite where a damped system was
    singular (no root found from that start).
    """
    low, high = np.full(3, -np.inf), np.full(3, np.inf)
    s = np.empty(3)
    for row in range(targets.shape[0]):
        cost = levenberg_marquardt(targets[row], starts[row], low, high, max_iter, tol, coef, intercept, degree, s)
        solutions[row] = s
        misfit[row] = math.sqrt(cost) if cost >= 0.0 else np.inf
