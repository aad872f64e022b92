"""The calibrated model of ``CalibratedIK``: identifying it from (pose, joints) pairs, and its IK starts.

Functions of the nominal arm, the data and the settings they need, so that the estimator
(``learners.calibration``) keeps to parameters, validation and answering: :func:`identify` is the
identifiability analysis and the least-squares fit (``CalibratedIK``'s Notes), :func:`closed_form_starts`
the nominal arm's closed-form solutions corrected for the calibrated model and ordered like the
training data.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from decomposition import TrainingRange
from ik_env import ArmGeometry, forward_kinematics, frames
from ik_env.closed_form import OPWStructure, homogeneous, invert
from ik_env.offset_closed_form import ParallelAxesStructure, nominal_closed_form
from learners._error_model import PARAMETER_NAMES, ErrorModel, hat, identifiable, residuals

__all__ = ["beyond_reach", "bounded_refinement", "closed_form_starts", "features", "features_and_jacobian", "identify"]

# Closed-form answers corrected for the calibrated model's difference before the searches: each
# correction divides the pose error by about 10 (bent gripper, shifted encoders).
_CORRECTIONS = 2


def identify(
    nominal: ArmGeometry,
    X: NDArray,
    y: NDArray,
    start: NDArray,
    *,
    length_scale: float,
    rcond: float,
    closed_form: bool,
) -> dict[str, Any]:
    """The identifiability analysis and the fit of the error model: ``CalibratedIK``'s attributes, by name.

    Parameters
    ----------
    nominal : ArmGeometry
        The arm's nominal description.
    X : ndarray, shape (n, 12)
        Observed poses: position (m), then rotation row-major.
    y : ndarray, shape (n, 6), rad
        The joints they were observed at.
    start : ndarray, shape (48,)
        Where the fit starts (rad and m, in the order of ``PARAMETER_NAMES``).
    length_scale : float > 0, m/rad
        Weight of the orientation residuals.
    rcond : float in (0, 1)
        Relative threshold of identifiability.
    closed_form : bool
        Whether the IK starts from the nominal arm's closed form (``closed_form_``).

    Returns
    -------
    dict
        ``parameters_``, ``standard_errors_``, ``identifiable_``, ``identified_``, ``rank_``,
        ``condition_number_``, ``singular_values_``, ``position_rms_``, ``orientation_rms_``,
        ``calibrated_geometry_``, ``closed_form_``, what ``pose_covariance`` needs (``_model``,
        ``_covariance``, ``_estimated``) and what the IK searches start from (``_X``, ``_joints``,
        ``_tree``, ``_joint_tree``). Nothing is set: the caller sets them all at once, once nothing
        else can fail.
    """
    model = ErrorModel(nominal)
    L = float(length_scale)
    _, J0 = residuals(model, np.zeros(48), X, y, L)
    norms = np.linalg.norm(J0, axis=0)
    scale = np.where(norms > 0.0, norms, 1.0)
    kept, singular = identifiable(J0 / scale, float(rcond))
    kept_singular = np.linalg.svd(J0[:, kept] / scale[kept], compute_uv=False)

    def full(z: NDArray) -> NDArray:
        p = np.zeros(48)
        p[kept] = z / scale[kept]
        return p

    solution = least_squares(
        lambda z: residuals(model, full(z), X, y, L)[0],
        start[kept] * scale[kept],
        jac=lambda z: residuals(model, full(z), X, y, L)[1][:, kept] / scale[kept],
        method="lm",  # kept columns are independent, so there are at least as many residuals
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    p = full(solution.x)
    residual, J = residuals(model, p, X, y, L)
    covariance = _covariance(J[:, kept] / scale[kept], residual) / np.outer(scale[kept], scale[kept])
    errors = np.zeros(48)
    errors[kept] = np.sqrt(np.diag(covariance))
    pairs = residual.reshape(-1, 2, 3)

    return {
        "parameters_": np.asarray(p, dtype=np.float64),
        "standard_errors_": errors,
        "identifiable_": np.isin(np.arange(48), kept),
        "identified_": {PARAMETER_NAMES[j]: (float(p[j]), float(errors[j])) for j in kept},
        "rank_": len(kept),
        "condition_number_": float(kept_singular[0] / kept_singular[-1]),
        "singular_values_": np.concatenate([singular, np.zeros(48 - len(singular))]),
        "position_rms_": float(np.sqrt(np.mean(np.sum(pairs[:, 0] ** 2, axis=1)))),
        "orientation_rms_": float(np.sqrt(np.mean(np.sum(pairs[:, 1] ** 2, axis=1)))) / L,
        "calibrated_geometry_": model.geometry(p, nominal),
        "_model": model,
        "_covariance": covariance,
        "_estimated": kept,
        "closed_form_": nominal_closed_form(nominal) if closed_form else None,
        "_X": X.copy(),
        "_joints": y.copy(),
        "_tree": cKDTree(features(X, L)),
        "_joint_tree": cKDTree(y),
    }


def closed_form_starts(
    closed_form: OPWStructure | ParallelAxesStructure,
    nominal: ArmGeometry,
    calibrated: ArmGeometry,
    training: TrainingRange,
    training_joints: cKDTree,
    X: NDArray,
    low: NDArray,
    high: NDArray,
    inset: NDArray,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The nominal arm's eight solutions of each pose as IK starts (n, 16, 6), those like the training joints first.

    Each angle is moved by whole turns to the one nearest the middle of the training box, or, if
    that is beyond a joint limit, to the next inside. Solutions reachable and inside the limits
    come first, then those inside the training box (or least beyond it), then those nearest a
    training sample's joints: the training data's configuration branch (the order of the nominal
    solutions, before each is corrected twice for the calibrated model). The others still start
    searches, later: the calibrated arm may reach what the nominal one does not. A solution beyond
    a joint limit in every turn starts once from each side of the gap (the eight solutions, then
    the eight turned once more), each start moved inside the limits by ``inset``.

    Parameters
    ----------
    closed_form : OPWStructure or ParallelAxesStructure
        The nominal arm's closed form (:func:`ik_env.nominal_closed_form`).
    nominal, calibrated : ArmGeometry
        The nominal arm and the calibrated model (``CalibratedIK.calibrated_geometry_``).
    training : TrainingRange
        What the model was trained within: its joint box (rad).
    training_joints : cKDTree
        The training joints (6-D, rad).
    X : ndarray, shape (n, 12)
        The queried poses: position (m), then rotation row-major.
    low, high : ndarray, shape (6,), rad
        The joint limits.
    inset : ndarray, shape (6,), rad
        How far inside the limits a start begins: one on a limit stops at a minimum there.

    Returns
    -------
    starts : ndarray, shape (n, 16, 6), rad
    usable : ndarray of bool, shape (n, 16)
        Whether each start is one (the second eight only where turning moved a solution).
    """
    n, branch = len(X), np.arange(8)
    goal = homogeneous(X[:, :3], X[:, 3:].reshape(-1, 3, 3))[:, None]
    solutions, reachable = closed_form.solve(X[:, :3], X[:, 3:].reshape(-1, 3, 3))
    # Ordered on the nominal solutions, so that a search can correct its branch alone when its turn
    # comes (the compiled kernel does): the correction moves a solution by millimetres' worth.
    turned, inside = _turned(solutions, training, low, high)
    beyond = np.sum(
        np.maximum(training.joint_low - turned, 0.0) + np.maximum(turned - training.joint_high, 0.0), axis=2
    )
    nearest, _ = training_joints.query(turned.reshape(-1, 6))
    # Lexicographic: unreachable or beyond the limits, then beyond the training box, then the nearest.
    key = np.lexsort((nearest.reshape(beyond.shape), beyond, ~(reachable & inside)), axis=-1)
    for _ in range(_CORRECTIONS):
        # Ask the nominal arm, on each branch, for the pose that puts the calibrated one at X if
        # their tool-side difference stayed as at the last answer: a Newton step on the branch.
        q = solutions.reshape(-1, 6)
        at_nominal, at_calibrated = (forward_kinematics(g, q) for g in (nominal, calibrated))
        difference = invert(homogeneous(at_nominal.position, at_nominal.rotation)) @ homogeneous(
            at_calibrated.position, at_calibrated.rotation
        )
        asked = (goal @ invert(difference).reshape(n, 8, 4, 4)).reshape(-1, 4, 4)
        every, _ = closed_form.solve(asked[:, :3, 3], asked[:, :3, :3])
        solutions = every.reshape(n, 8, 8, 6)[:, branch, branch]
    solutions = np.take_along_axis(_turned(solutions, training, low, high)[0], key[:, :, None], axis=1)
    other = np.where(solutions > high, solutions - 2.0 * np.pi, solutions)
    other = np.where(solutions < low, solutions + 2.0 * np.pi, other)
    differs = np.any(other != solutions, axis=2)
    usable = np.concatenate([np.ones(differs.shape, dtype=bool), differs], axis=1)
    return np.clip(np.concatenate([solutions, other], axis=1), low + inset, high - inset), usable


def _turned(
    solutions: NDArray, training: TrainingRange, low: NDArray, high: NDArray
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Solutions (n, 8, 6) rad turned nearest the training box's middle, or next inside a limit, and
    whether each (n, 8) lies inside the limits."""
    middle = (training.joint_low + training.joint_high) / 2.0
    turned = solutions + 2.0 * np.pi * np.round((middle - solutions) / (2.0 * np.pi))
    turned = np.where((turned > high) & (turned - 2.0 * np.pi >= low), turned - 2.0 * np.pi, turned)
    turned = np.where((turned < low) & (turned + 2.0 * np.pi <= high), turned + 2.0 * np.pi, turned)
    return turned, np.all((turned >= low) & (turned <= high), axis=2)


def reach_sphere(geometry: ArmGeometry) -> tuple[NDArray[np.float64], float]:
    """Centre (3,) m and radius (m) of a sphere the arm's tool point never leaves, whatever its joints.

    The base frame's origin, and the sum of the lengths of the chain's fixed translations and the
    tool's: each frame's origin is the one before moved by a rotated translation of that length.
    """
    chain = geometry.chain
    lengths = np.linalg.norm(chain.links[:, :3, 3], axis=1).sum() + np.linalg.norm(geometry.tool_translation)
    return np.array(chain.base[:3, 3], dtype=np.float64), float(lengths)


def beyond_reach(geometry: ArmGeometry, position: NDArray) -> NDArray[np.bool_]:
    """Whether each position (n, 3) m lies beyond :func:`reach_sphere` (by more than 1e-9 m of rounding)."""
    centre, radius = reach_sphere(geometry)
    return np.linalg.norm(position - centre, axis=1) > radius + 1e-9


def features(X: NDArray, length_scale: float) -> NDArray[np.float64]:
    """What IK matches, (n, 12) m, of poses X (n, 12): the position, and ``length_scale`` (m/rad) times the rotation."""
    return np.hstack([X[:, :3], length_scale * X[:, 3:]])


def features_and_jacobian(calibrated: ArmGeometry, q: NDArray, length_scale: float) -> tuple[NDArray, NDArray]:
    """The calibrated model's :func:`features` (B, 12) at joints q (B, 6) rad and their Jacobian (B, 12, 6).

    Parameters
    ----------
    calibrated : ArmGeometry
        The calibrated model (``CalibratedIK.calibrated_geometry_``).
    q : ndarray, shape (B, 6), rad
    length_scale : float, m/rad

    Returns
    -------
    features : ndarray, shape (B, 12), m
    jacobian : ndarray, shape (B, 12, 6), m/rad
    """
    T = frames(calibrated, q)
    end = T[:, 6]
    position, rotation = end[:, :3, 3], end[:, :3, :3]
    axes, origins = T[:, :6, :3, 2], T[:, :6, :3, 3]
    jacobian = np.empty((len(q), 12, 6))
    jacobian[:, :3] = np.swapaxes(np.cross(axes, position[:, None] - origins), 1, 2)
    turned = hat(axes) @ rotation[:, None]  # d R / d q_i = [axis_i] R
    jacobian[:, 3:] = length_scale * np.moveaxis(turned.reshape(len(q), 6, 9), 1, 2)
    return features(np.hstack([position, rotation.reshape(-1, 9)]), length_scale), jacobian


def bounded_refinement(
    forward: Any, targets: NDArray, best: NDArray, cost: NDArray, low: NDArray, high: NDArray, *, solved: float
) -> NDArray[np.float64]:
    """``best`` (n, 6) rad with each answer whose residual is above ``solved`` refined by a bounded trust-region solve.

    The batched Levenberg-Marquardt search only clips its steps at the joint limits, which can stall
    it on one; ``scipy.optimize.least_squares`` treats ``low``, ``high`` (6,) rad as bounds.

    Parameters
    ----------
    forward : callable
        Joints (B, 6) rad -> features (B, 12) m and their Jacobian (B, 12, 6).
    targets : ndarray, shape (n, 12), m
        The queries' features.
    best, cost : ndarray, shape (n, 6) rad and (n,) m^2
        The search's answers and their squared residuals. ``best`` is changed in place.
    low, high : ndarray, shape (6,), rad
    solved : float, m
        A residual at or below this is exact.

    Returns
    -------
    ndarray, shape (n, 6), rad
        ``best``, each refined answer kept only where its cost is lower.
    """
    for row in np.flatnonzero(np.sqrt(cost) > solved):
        solution = least_squares(
            lambda v, target=targets[row]: forward(v[None])[0][0] - target,
            best[row],
            jac=lambda v: forward(v[None])[1][0],
            bounds=(low, high),
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        if 2.0 * solution.cost < cost[row]:
            best[row] = solution.x
    return best


def _covariance(J: NDArray, residual: NDArray) -> NDArray[np.float64]:
    """``sigma^2 (J^T J)^-1`` with sigma^2 the residual variance; NaN without spare equations."""
    dof = J.shape[0] - J.shape[1]
    if dof <= 0:
        return np.full((J.shape[1], J.shape[1]), np.nan)
    _, s, Vt = np.linalg.svd(J, full_matrices=False)
    variance = float(residual @ residual) / dof
    return variance * (Vt.T / s**2) @ Vt
