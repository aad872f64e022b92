"""The exact set-up's rows that the compiled operation hands back, answered by its kernels one search at a time.

About one query in a thousand on ``paper-psom`` leaves the compiled operation
(``decomposition._kernels.operation``): tau's search ends beyond the joint limits and takes the
numpy search's last resort, scipy's trust region, or the first answer fails its self-check and
the second search (``decomposition.branches.search_branches``) tries every closed-form branch and
the training box's starts. On the numpy path that query costs 50-200 ms (a few dozen damped
least-squares searches in numpy), as much as a thousand others in a control loop.

:func:`searched_again` answers those rows as the numpy path does, in its order, with each search
by the kernels: ``InverseByForward.predict`` for one query is the kernels' ``search`` (the hinted
start, then the nearest training samples'), and where that finds nothing good enough inside the
limits, scipy's ``least_squares`` from its best answer, on the same box and tolerances as
``InverseByForward`` runs it but with the forward model and Jacobian evaluated by the kernels'
``basis_model`` (the same function to rounding). Only queries without a hint come here (a hinted
query's numpy path first follows the hint, ``decomposition._decomposed_solutions.tracked``); a
row outside the training data goes on to the numpy path, which clips it.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from decomposition.residual import closed_form, nominal_component
from decomposition.solutions import box_starts

__all__ = ["searched_again", "warm"]

_NO_HINT = np.zeros(3)


class _Searches:
    """The kernels' pieces of one fitted exact decomposition, as Python calls on one query."""

    def __init__(self, kernels: ModuleType, arguments: tuple) -> None:
        self.k = kernels
        self.frame, self.tau, self.omega0, self.phi0, self.phi0_inverse = arguments
        self.work = {id(model): kernels.workspace(model[0].shape[0], model[7]) for model in (self.tau, self.phi0)}
        self.basis = {id(model): kernels.basis_work(model[7]) for model in (self.tau, self.phi0)}  # scipy's calls

    def forward(self, model: tuple, s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A search model's forward map at s (3,) rad: f (d,) and df/ds (d, 3)."""
        coef, intercept, degree = model[0], model[1], model[7]
        f, J = np.empty(coef.shape[0]), np.empty((coef.shape[0], 3))
        q = np.ascontiguousarray(s, dtype=np.float64)
        self.k.basis_model(q, degree, coef, intercept, f, J, *self.basis[id(model)])
        return f, J

    def inverse(self, model: tuple, target: NDArray[np.float64], hint: NDArray[np.float64] | None) -> NDArray | None:
        """``InverseByForward.predict`` of one target (d,) from ``hint`` (3,) rad or its nearest start; None if NaN."""
        out = np.empty(3)
        first = _NO_HINT if hint is None else hint
        if self.k.search(target, hint is not None, first, model, out, self.work[id(model)]):
            return out
        # Nothing within the good-enough level and the limits: InverseByForward's last resort, from
        # its best answer (the kernels' search leaves it in ``out``), on the box within the limits.
        _, _, low, high, limits, _, _, _, has_limits, _, _, _, _, _ = model
        f, _ = self.forward(model, out)
        cost = float(np.sum((target - f) ** 2))
        if not math.isfinite(cost):
            return None
        inside = not has_limits or bool(np.all((out >= limits[:, 0]) & (out <= limits[:, 1])))
        if has_limits:
            low, high = np.maximum(low, limits[:, 0]), np.minimum(high, limits[:, 1])
        solution = least_squares(
            lambda v: self.forward(model, v)[0] - target,
            np.clip(out, low, high),
            jac=lambda v: self.forward(model, v)[1],
            bounds=(low, high),
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        if 2 * solution.cost < cost or not inside:
            out = solution.x
        return np.clip(out, limits[:, 0], limits[:, 1]) if has_limits else out

    def rotation(self, map_: tuple, q: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """A rotation map (coef, intercept, degree) at q (3,) rad, projected onto SO(3); None where it cannot be."""
        R = np.empty((3, 3))
        ok = self.k.rotation_of(map_, np.ascontiguousarray(q), R, np.empty(9), self.k.basis_work(map_[2]))
        return R if ok else None

    def answer(
        self, p: NDArray[np.float64], R: NDArray[np.float64], cross: NDArray[np.float64], hint: NDArray | None
    ) -> tuple[float, NDArray[np.float64], NDArray[np.float64]] | None:
        """tau from ``hint`` (or its nearest start), phi_0 from its nearest: misfit (m), theta, nu; None for NaN."""
        t, five, length = self.frame[0], self.frame[3], self.frame[6]
        theta = self.inverse(self.tau, cross, hint)
        omega = None if theta is None else self.rotation(self.omega0, theta)
        if omega is None:
            return None
        A = np.empty((3, 3))
        self.k.product3(omega, R, False, A)
        features = np.empty(self.phi0[0].shape[0])
        self.k.orientation_features(A, five, features)
        nu = self.inverse(self.phi0, features, None)
        reference = None if nu is None else self.rotation(self.phi0_inverse, nu)
        if reference is None:
            return None
        basis = self.basis[id(self.tau)]
        misfit = self.k.self_check(theta, omega, reference, A, p, self.tau, t, length, np.empty(3), basis)
        return (misfit, theta, nu) if math.isfinite(misfit) else None


def warm(kernels: ModuleType, arguments: tuple) -> None:
    """Load the kernels :func:`searched_again` calls from Python, once per process, with the operation's arguments.

    Their versions for Python's arrays are separate compilations from those inside the operation:
    loaded from numba's cache at their first call, they take 0.3-0.7 s, which would fall on the
    first query handed back, at any time of a control loop, instead of on the first query.
    """
    searches, R = _Searches(kernels, arguments), np.eye(3)
    frame, tau, phi0 = searches.frame, searches.tau, searches.phi0
    kernels.query_status(R, np.zeros(3), frame[0], frame[1], frame[2], frame[4], np.empty(3))
    features = np.empty(phi0[0].shape[0])
    kernels.orientation_features(R, frame[3], features)
    for model, target in ((tau, np.zeros(3)), (phi0, features)):
        out = np.empty(3)
        kernels.search(target, True, np.zeros(3), model, out, searches.work[id(model)])
        searches.forward(model, out)
    omega, reference = (
        searches.rotation(searches.omega0, np.zeros(3)),
        searches.rotation(searches.phi0_inverse, np.zeros(3)),
    )
    if omega is not None and reference is not None:
        basis = searches.basis[id(tau)]
        kernels.self_check(np.zeros(3), omega, reference, R, np.zeros(3), tau, frame[0], frame[6], np.empty(3), basis)


def searched_again(
    ik: Any,
    kernels: ModuleType,
    rows: NDArray[np.float64],
    back: NDArray[np.intp],
    arguments: tuple,
    joints: NDArray[np.float64],
    residual: NDArray[np.float64],
) -> NDArray[np.intp]:
    """The rows ``back`` of a query without hints answered by the kernels' searches; those left for the numpy path.

    Parameters
    ----------
    ik : DecomposedIK
        Fitted, with the exact set-up's kernels (``decomposition._compiled``).
    kernels : module
        ``decomposition._kernels``, compiled.
    rows : ndarray, shape (n, 12)
        The validated, contiguous query.
    back : ndarray of int, shape (m,)
        The rows the operation handed back.
    arguments : tuple
        The operation's arguments (frame, tau, omega0, phi0, phi0_inverse).
    joints, residual : ndarray, shape (n, 6) rad and (n,) m
        The operation's answers, completed in place for the rows answered here.

    Returns
    -------
    ndarray of int
        The rows of ``back`` the numpy path is to answer: outside the training data, or a NaN met.
    """
    searches = _Searches(kernels, arguments)
    frame = searches.frame
    fitted = None
    box = None
    left = []
    for row in back:
        p, R = rows[row, :3], rows[row, 3:].reshape(3, 3).copy()
        cross = np.empty(3)
        if kernels.query_status(R, p, frame[0], frame[1], frame[2], frame[4], cross) != kernels.ANSWERED:
            left.append(row)
            continue
        best = searches.answer(p, R, cross, None)
        if best is not None and best[0] > frame[5]:  # the second search (branches.search_branches)
            if fitted is None:
                fitted = ik.fitted_decomposition()
                box = box_starts(ik.joint_low_[:3], ik.joint_high_[:3])
            branches = (
                nominal_component(fitted.nominal, "tau", fitted.theta0)(cross[None])[0]
                if closed_form(fitted.nominal) is not None
                else np.empty((0, 3))
            )
            for k, start in enumerate([*branches, *box]):
                # Every closed-form branch is tried (the most consistent wins); the box's starts only while needed.
                if k >= len(branches) and best[0] <= frame[5]:
                    break
                candidate = searches.answer(p, R, cross, np.ascontiguousarray(start, dtype=np.float64))
                if candidate is None:
                    best = None
                    break
                if candidate[0] < best[0]:
                    best = candidate
        if best is None:
            left.append(row)
            continue
        residual[row], joints[row, :3], joints[row, 3:] = best
    return np.asarray(left, dtype=np.intp)
