"""Answers phi_0 cannot complete, searched again on the arm's other branches.

tau answers a cross-point with one arm configuration. Near axis 1 (within the shoulder offset, on
the PUMA) or near the workspace's edges, the configuration it finds may be one for which no wrist
solution lies inside the joint limits; phi_0 then ends on the edge of its box and the answer
misses the pose by millimetres (one query in a few hundred on ``paper-psom``). That shows, without
the robot, in the decomposition's own consistency: the reference orientation phi_0^-1(nu) should
equal Omega_0(theta) Omega. In a wide workspace (``"full"``) tau's search can also end in another
basin, a configuration whose cross-point misses the query's by centimetres; that shows in tau's own
forward model. Where an answer's self-check (``FittedDecomposition.check``: both, as one residual
in metres) exceeds ``decomposition.self_check.TOLERANCE`` (1 mm, or :data:`TOLERANCE` rad), tau
searches again from each of the nominal arm's closed-form configurations for that cross-point
(given as hints), where the nominal arm has a closed form (``ik_env.opw_structure``), then from
fixed starts spread over the training box, and the most consistent answer is kept: never a worse
one than the first.

Only for a tau that inverts a forward model by a search that takes hints (a fitted ``forward_``
and ``q_hint`` in ``predict``: ``learners.InverseByForward``); anything else answers as before.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.compose import TransformedTargetRegressor
from sklearn.pipeline import Pipeline

from decomposition._base import orientation_features
from decomposition._decomposed_solutions import tracked
from decomposition.fitted import FittedDecomposition
from decomposition.residual import closed_form, nominal_component
from decomposition.self_check import ORIENTATION_LENGTH
from decomposition.self_check import TOLERANCE as SELF_CHECK_TOLERANCE
from decomposition.solutions import box_starts

__all__ = ["TOLERANCE", "answer", "box_starts", "search_branches"]

TOLERANCE = 0.01
"""rad. A consistent answer of the exact set-up is within 1e-6 rad (1e-3 under 0.1 mm / 0.001 rad
sensor noise); one on a branch the wrist cannot complete misses by 0.09 rad and more."""


@functools.lru_cache(maxsize=32)
def _takes_hint(kind: type) -> bool:
    try:
        return "q_hint" in inspect.signature(kind.predict).parameters
    except (TypeError, ValueError, AttributeError):
        return False


def _searches(component: Any) -> bool:
    """Whether a fitted component inverts a forward model by a search that takes a ``q_hint``.

    A PSOM searches too, but its answers are as inexact as its grid (0.004-0.03 rad on
    ``paper-psom``), beyond :data:`TOLERANCE`: its searches are left as they are.
    """
    if isinstance(component, TransformedTargetRegressor):
        component = component.regressor_
    if isinstance(component, Pipeline):
        component = component.steps[-1][1]
    return hasattr(component, "forward_") and _takes_hint(type(component))


def _known(residual: NDArray[np.float64], angle: NDArray[np.float64]) -> NDArray[np.float64]:
    # Without a position model (NaN residual), the orientation's consistency alone judges an answer.
    return np.where(np.isnan(residual), ORIENTATION_LENGTH * angle, residual)


def search_branches(
    fitted: FittedDecomposition,
    cross: NDArray[np.float64],
    position: NDArray[np.float64],
    rotation: NDArray[np.float64],
    theta: NDArray[np.float64],
    nu: NDArray[np.float64],
    omega0: NDArray[np.float64],
    rows: NDArray[np.bool_],
    starts: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """theta, nu (n, 3) rad with the inconsistent answers among ``rows`` searched again, and their residuals.

    Parameters
    ----------
    fitted : FittedDecomposition
    cross, position : ndarray, shape (n, 3), m
        tau's inputs and the queries' positions.
    rotation : ndarray, shape (n, 3, 3)
        The queries' orientations.
    theta, nu : ndarray, shape (n, 3), rad
        The first answers.
    omega0 : ndarray, shape (n, 3, 3)
        Omega_0(theta).
    rows : ndarray of bool, shape (n,)
        The queries that may be searched again (those inside the training data).
    starts : ndarray, shape (m, 3), rad
        Arm configurations tau's search also starts from, besides the nominal arm's closed-form
        configurations (a wide workspace's other basins).

    Returns
    -------
    theta, nu : ndarray, shape (n, 3), rad
    residual : ndarray, shape (n,), m
        Each answer's self-check (``FittedDecomposition.check``); never larger than the first answer's.
    """
    residual, angle = fitted.check(theta, nu, position, rotation, omega0)
    if not _searches(fitted.tau):
        return theta, nu, residual
    known = _known(residual, angle)
    bad = np.flatnonzero(rows & (known > SELF_CHECK_TOLERANCE))
    if not len(bad):
        return theta, nu, residual
    theta, nu, residual = theta.copy(), nu.copy(), residual.copy()
    best_theta, best_nu, best, best_known = theta[bad], nu[bad], residual[bad], known[bad]
    hints = [np.broadcast_to(start, (len(bad), 3)) for start in starts]
    branches = 0
    if closed_form(fitted.nominal) is not None:
        configurations = nominal_component(fitted.nominal, "tau", fitted.theta0)(cross[bad])  # (m, 4, 3)
        branches = configurations.shape[1]
        hints = [configurations[:, k] for k in range(branches)] + hints
    for k, hint in enumerate(hints):
        # Every closed-form branch is tried (the most consistent wins); the other starts only while needed.
        if k >= branches and not (best_known > SELF_CHECK_TOLERANCE).any():
            break
        candidate = fitted.ask("tau", cross[bad], 3, np.ascontiguousarray(hint))
        candidate_nu, candidate_omega0 = fitted.completed(candidate, rotation[bad])
        candidate_residual, candidate_angle = fitted.check(
            candidate, candidate_nu, position[bad], rotation[bad], candidate_omega0
        )
        candidate_known = _known(candidate_residual, candidate_angle)
        better = candidate_known < best_known
        best_theta[better], best_nu[better] = candidate[better], candidate_nu[better]
        best[better], best_known[better] = candidate_residual[better], candidate_known[better]
    theta[bad], nu[bad], residual[bad] = best_theta, best_nu, best
    return theta, nu, residual


def answer(
    fitted: FittedDecomposition,
    position: NDArray[np.float64],
    rotation: NDArray[np.float64],
    hint: NDArray[np.float64] | None,
    outside: NDArray[np.bool_],
    clip: Callable[[NDArray[np.float64], NDArray[np.bool_], slice], NDArray[np.float64]],
    starts: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The operation (Fig. 7) with the second search: joints (n, 6) rad and their self-check (n,) m.

    Parameters
    ----------
    fitted : FittedDecomposition
    position, rotation : ndarray, shape (n, 3) m and (n, 3, 3)
        The queries.
    hint : ndarray, shape (n, 6), rad, or None
        Where tau's and phi_0's searches start: first their forward models solved from it
        (``decomposition._decomposed_solutions.tracked``), the answer on the hint's branch wherever
        it reaches the pose (self-check) inside the nominal joint limits, even ``outside`` the
        training data; the operation's own search (with its clipping) elsewhere.
    outside : ndarray of bool, shape (n,)
        Queries outside the training data: ``clip`` bounds their theta before Omega_0 is asked
        and their nu after; they are not searched again.
    clip : callable
        ``clip(joints, outside, columns)``: joints (n, k) rad with the rows ``outside`` bounded,
        ``columns`` the slice of the six joints they are (the estimator's training box).
    starts : ndarray, shape (m, 3), rad
        The second search's starts besides the closed form's (``decomposition.branches``).

    Returns
    -------
    joints : ndarray, shape (n, 6), rad
        theta, then nu; rows ``outside`` the training data bounded by ``clip``.
    residual : ndarray, shape (n,), m
        Each answer's self-check (``FittedDecomposition.check``); NaN where tau has no forward model.
    """
    if hint is not None:
        follow = tracked(
            fitted, position, rotation, hint, limits=fitted.nominal.joint_limits, tolerance=SELF_CHECK_TOLERANCE
        )
        if follow is not None:
            joints, residual, kept = follow
            # Outside the training data too: a hinted answer that passes its self-check needs no clip.
            rest = np.flatnonzero(~kept)
            if len(rest):
                parts = (position[rest], rotation[rest], hint[rest], outside[rest])
                joints[rest], residual[rest] = _operation(fitted, *parts, clip, starts)
            return joints, residual
    return _operation(fitted, position, rotation, hint, outside, clip, starts)


def _operation(
    fitted: FittedDecomposition,
    position: NDArray[np.float64],
    rotation: NDArray[np.float64],
    hint: NDArray[np.float64] | None,
    outside: NDArray[np.bool_],
    clip: Callable[[NDArray[np.float64], NDArray[np.bool_], slice], NDArray[np.float64]],
    starts: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`answer` by the components' own searches (started at ``hint`` where given)."""
    cross = position - rotation @ fitted.tool_offset
    theta_hint, nu_hint = (None, None) if hint is None else (hint[:, :3], hint[:, 3:])
    theta = clip(fitted.ask("tau", cross, 3, theta_hint), outside, slice(0, 3))
    omega0 = fitted.rotation_to_reference(theta)
    nu = fitted.ask("phi0", orientation_features(omega0 @ rotation, fitted.orientation), 3, nu_hint)
    theta, nu, residual = search_branches(fitted, cross, position, rotation, theta, nu, omega0, ~outside, starts)
    kept = clip(nu, outside, slice(3, 6))
    if kept is not nu:  # clipped answers reach another pose than the one checked
        rows = np.flatnonzero(outside)
        residual[rows] = fitted.check(theta[rows], kept[rows], position[rows], rotation[rows])[0]
    return np.hstack([theta, kept]), residual
