"""``predict_all`` and ``predict_weighted`` of ``CalibratedIK`` and ``AdaptiveIK``.

Every solution (``decomposition.solutions``): the calibrated model is solved by damped least
squares, unbounded, from each of the nominal arm's eight closed-form solutions corrected for it
(``_calibrated_model.closed_form_starts``), or, without a closed form, from its own answer and the
joints of the training samples nearest the query; the searches that reach the pose (1e-9 m) are
its solutions. ``AdaptiveIK`` follows each of them through its fixed-point iteration on the
corrected model (``learners.adaptive``): the calibrated model asked for the query moved by minus
the correction, from the previous answer, until the correction settles.

Where ``CalibratedIK``'s compiled kernels apply (``learners._calibrated_fast``), the candidates of
both come from them (``_calibrated_kernels.candidates``, ``_adaptive_kernels.solutions``): the same
steps per row, stopping the damped least squares at the 1e-26 m^2 rounding floor; answers equal to
the numpy path's to 1e-9 rad.

Weighted and position-only queries: ``decomposition.weighted`` on the learner's own model, from
``q_hint`` or ``decomposition.weighted.search_starts``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.utils.validation import check_is_fitted

from decomposition.self_check import pose_misfit
from decomposition.solutions import Solutions, collect, damped_least_squares
from decomposition.validation import check_hint, pose_queries
from decomposition.weighted import check_weights, search_starts, split_query, weighted_answer
from ik_env import forward_kinematics, geodesic_angle, rotation_from_rotvec
from learners import _adaptive_kernels as adaptive_kernels
from learners import _calibrated_kernels as kernels
from learners._adaptive_fast import MAX_ITERATIONS as _MAX_ITERATIONS
from learners._adaptive_fast import SETTLED as _SETTLED
from learners._adaptive_fast import model_arrays
from learners._calibrated_fast import search_arrays
from learners._calibrated_model import closed_form_starts, features

__all__ = ["AdaptiveSolutions", "CalibratedSolutions", "calibrated_candidates", "numpy_candidates"]

_REACHED = 1e-9  # m: a search of the calibrated model that ends this close reaches the pose


def calibrated_candidates(calibration: Any, X: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Ends of the calibrated model's searches for poses X (n, 12): joints (n, c, 6) rad, reached (n, c).

    By the compiled kernel where it applies (``learners._calibrated_fast``), the numpy path otherwise
    and for the poses it hands back (the same steps: :func:`numpy_candidates`).
    """
    arrays = search_arrays(calibration)
    if arrays is None:
        return numpy_candidates(calibration, X)
    n = len(X)
    joints, misfit, status = np.empty((n, 8, 6)), np.empty((n, 8)), np.empty(n, dtype=np.int64)
    kernels.candidates(*arrays, np.ascontiguousarray(X, dtype=np.float64), joints, misfit, status)
    reached = misfit <= _REACHED
    back = status != kernels.ANSWERED
    if back.any():
        joints[back], reached[back] = numpy_candidates(calibration, X[back])
    return joints, reached


def numpy_candidates(calibration: Any, X: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """:func:`calibrated_candidates` by numpy.

    Parameters
    ----------
    calibration : CalibratedIK
        Fitted.
    X : ndarray, shape (n, 12)
        Validated poses.

    Returns
    -------
    joints : ndarray, shape (n, c, 6), rad
    reached : ndarray of bool, shape (n, c)
        Whether each search reaches its pose (to 1e-9 m, the rotation weighted by ``length_scale``).
    """
    n, free = len(X), np.full(6, np.inf)
    targets = features(X, float(calibration.length_scale))
    if calibration.closed_form_ is not None:
        model = (calibration.closed_form_, calibration.nominal, calibration.calibrated_geometry_)
        seeds, _ = closed_form_starts(
            *model, calibration.training_range_, calibration._joint_tree, X, -free, free, np.zeros(6)
        )
        seeds = seeds[:, :8]  # unbounded: the second eight (turned past a limit) are the first
    else:
        k = min(int(calibration.n_starts), len(calibration._joints))
        _, nearest = calibration._tree.query(targets, k=k)
        own = calibration.predict(X)[:, None]
        seeds = np.concatenate([own, calibration._joints[np.reshape(nearest, (n, k))]], axis=1)
    c = seeds.shape[1]
    joints, misfit = damped_least_squares(
        calibration._forward, np.repeat(targets, c, axis=0), seeds.reshape(-1, 6), max_iter=int(calibration.max_iter)
    )
    return joints.reshape(n, c, 6), (misfit <= _REACHED).reshape(n, c)


def _adaptive_candidates(ik: Any, X: NDArray, mass: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """``AdaptiveIK``'s candidates (n, c, 6) rad for poses X (n, 12), whether each is reached (n, c),
    and their self-checks (n, c) m: by the compiled kernel where it applies, else by numpy."""
    arrays = search_arrays(ik.calibration_)
    if arrays is None:
        return _numpy_adaptive_candidates(ik, X, mass)
    n = len(X)
    joints, reached, residual = np.empty((n, 8, 6)), np.empty((n, 8), dtype=bool), np.empty((n, 8))
    status = np.empty(n, dtype=np.int64)
    corrected, fixed = model_arrays(ik), (_MAX_ITERATIONS, _SETTLED)
    X = np.ascontiguousarray(X, dtype=np.float64)
    mass = np.ascontiguousarray(mass, dtype=np.float64)
    adaptive_kernels.solutions(corrected, *arrays, fixed, X, mass, _REACHED, joints, reached, residual, status)
    back = status != kernels.ANSWERED
    if back.any():
        joints[back], reached[back], residual[back] = _numpy_adaptive_candidates(ik, X[back], mass[back])
    return joints, reached, residual


def _numpy_adaptive_candidates(ik: Any, X: NDArray, mass: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`_adaptive_candidates` by numpy: each calibrated candidate followed through the fixed point."""
    calibration = ik.calibration_
    joints, reached = numpy_candidates(calibration, X)
    n, c, _ = joints.shape
    q, X_all = joints.reshape(-1, 6), np.repeat(X, c, axis=0)
    mass = np.repeat(mass, c)
    previous = np.zeros((len(q), 6))
    position, rotation = X_all[:, :3], X_all[:, 3:].reshape(-1, 3, 3)
    for _ in range(_MAX_ITERATIONS):
        delta = ik._layers.delta(q, mass)
        if np.abs(delta - previous).max(initial=0.0) < _SETTLED:
            break
        previous = delta
        turn = rotation_from_rotvec(-delta[:, 3:] / ik.length_scale)
        moved = np.hstack([position - delta[:, :3], (turn @ rotation).reshape(-1, 9)])
        q, misfit = damped_least_squares(
            calibration._forward, features(moved, float(ik.length_scale)), q, max_iter=int(calibration.max_iter)
        )
        reached &= (misfit <= _REACHED).reshape(n, c)
    residual = _residual(ik._corrected(q, ik._layers.delta(q, mass)), X_all).reshape(n, c)
    return q.reshape(n, c, 6), reached, residual


def _residual(pose: Any, X: NDArray) -> NDArray[np.float64]:
    return pose_misfit(
        np.linalg.norm(pose.position - X[:, :3], axis=1), geodesic_angle(pose.rotation, X[:, 3:].reshape(-1, 3, 3))
    )


def _reference(learner: Any) -> NDArray[np.float64]:
    return (learner.joint_low_ + learner.joint_high_) / 2.0


class CalibratedSolutions:
    """``CalibratedIK.predict_all`` and ``predict_weighted`` (module docstring)."""

    def predict_all(self, X: ArrayLike, q_hint: ArrayLike | None = None) -> Solutions:
        """Every configuration with which the calibrated model reaches each pose (n, 12).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        q_hint : array-like, shape (n, 6), rad, optional
            Inside the nominal joint limits: the solutions are ordered by distance to it.

        Returns
        -------
        decomposition.solutions.Solutions
            Up to 8 per pose with their self-checks (m) and whether they lie inside the nominal
            joint limits; complete where the nominal arm has a closed form.
        """
        X = pose_queries(self, X)
        limits = self.nominal.joint_limits
        hint = check_hint(q_hint, len(X), 6, limits)
        joints, reached = calibrated_candidates(self, X)
        n, c, _ = joints.shape
        residual = _residual(forward_kinematics(self.calibrated_geometry_, joints.reshape(-1, 6)), np.repeat(X, c, 0))
        return collect(joints, residual.reshape(n, c), reached, limits, hint, _reference(self))

    def predict_weighted(
        self,
        X: ArrayLike,
        weights: ArrayLike | None = None,
        q_hint: ArrayLike | None = None,
        return_residual: bool = False,
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad minimising the weighted misfit of poses (n, 12) or positions (n, 3) by the model.

        As ``decomposition.DecomposedIK.predict_weighted`` (``decomposition.weighted``), on the
        calibrated model, inside the nominal joint limits.
        """
        check_is_fitted(self)
        X = split_query(X, self)
        w = check_weights(weights, X.shape[1] == 3)
        limits = self.nominal.joint_limits
        hint = check_hint(q_hint, len(X), 6, limits)
        start = search_starts(X, hint, _reference(self), limits, self.predict_all)
        joints, residual = weighted_answer(_calibrated_pose(self.calibrated_geometry_), X, w, start, limits, hint)
        return (joints, residual) if return_residual else joints


def _calibrated_pose(geometry: Any) -> Any:
    def pose_at(q: NDArray, rows: NDArray) -> tuple[NDArray, NDArray]:
        pose = forward_kinematics(geometry, q)
        return pose.position, pose.rotation

    return pose_at


class AdaptiveSolutions:
    """``AdaptiveIK.predict_all`` and ``predict_weighted`` (module docstring)."""

    def predict_all(self, X: ArrayLike, payload: ArrayLike | None = None, q_hint: ArrayLike | None = None) -> Solutions:
        """Every configuration with which the corrected model reaches each pose (n, 12).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        payload : array-like, shape (n,), kg, optional
            The payload each answer is for.
        q_hint : array-like, shape (n, 6), rad, optional
            Inside the nominal joint limits: the solutions are ordered by distance to it.

        Returns
        -------
        decomposition.solutions.Solutions
            The calibrated model's solutions (``CalibratedIK.predict_all``) each followed to the
            corrected model; those whose self-check is within ``self_check_tolerance``.
        """
        check_is_fitted(self)
        calibration = self.calibration_
        X = pose_queries(calibration, X)
        limits = self.nominal.joint_limits
        hint = check_hint(q_hint, len(X), 6, limits)
        mass = self._payload(payload, len(X), self.payload_input_)
        q, reached, residual = _adaptive_candidates(self, X, mass)
        reached &= residual <= float(self.self_check_tolerance)
        return collect(q, residual, reached, limits, hint, _reference(calibration))

    def predict_weighted(
        self,
        X: ArrayLike,
        weights: ArrayLike | None = None,
        payload: ArrayLike | None = None,
        q_hint: ArrayLike | None = None,
        return_residual: bool = False,
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad minimising the weighted misfit of poses (n, 12) or positions (n, 3) by the model.

        As ``decomposition.DecomposedIK.predict_weighted`` (``decomposition.weighted``), on the
        corrected model (with ``payload`` (n,) kg), inside the nominal joint limits.
        """
        check_is_fitted(self)
        calibration = self.calibration_
        X = split_query(X, self)
        w = check_weights(weights, X.shape[1] == 3)
        limits = self.nominal.joint_limits
        hint = check_hint(q_hint, len(X), 6, limits)
        mass = self._payload(payload, len(X), self.payload_input_)
        start = search_starts(X, hint, _reference(calibration), limits, lambda P: self.predict_all(P, payload=mass))

        def pose_at(q: NDArray, rows: NDArray) -> tuple[NDArray, NDArray]:
            pose = self.predict_pose(q, mass[rows])
            return pose.position, pose.rotation

        joints, residual = weighted_answer(pose_at, X, w, start, limits, hint)
        return (joints, residual) if return_residual else joints
