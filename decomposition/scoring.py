"""Model selection by pose error: a scorer for ``GridSearchCV``, ``cross_val_score`` and the like.

An estimator's ``score`` is scikit-learn's R^2 of the joints. For inverse kinematics that ranks
badly: an arm reaches most poses by several joint vectors (the wrist flip, elbow up or down), and
an exact learner that answers on another branch than the held-out joints has a low R^2 with every
pose reached. What IK is judged by is the pose its answer reaches, so the scorer made here
measures that, by one of two forward models:

- an arm's description (``ArmGeometry``): its forward kinematics, which in simulation is the
  robot's own geometry (``env.unwrapped.robot.geometry``) and for a real arm its best known model;
- ``None``: the estimator's own self-check (``predict(X, return_residual=True)``), which needs
  the estimator to have forward models (the decomposition with ``InverseByForward`` components,
  ``CalibratedIK``); without them it has no residual and the scorer says so.

The score is minus the mean pose misfit in metres, ``decomposition.pose_misfit`` of each answer
(max of the position error and 0.1 m/rad times the orientation error), so that higher is better
as scikit-learn expects, and -1e-3 means answers 1 mm (or 0.01 rad) off on average.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from decomposition.self_check import pose_misfit
from ik_env import ArmGeometry, forward_kinematics, geodesic_angle

__all__ = ["pose_error_scorer"]

Scorer = Callable[[Any, ArrayLike, ArrayLike | None], float]


def pose_error_scorer(arm: ArmGeometry | None = None) -> Scorer:
    """A scorer ``scorer(estimator, X, y=None) -> float``: minus the mean pose misfit (m) of its answers.

    Parameters
    ----------
    arm : ArmGeometry or None
        Whose forward kinematics judges the answers: in simulation the robot's geometry
        (``env.unwrapped.robot.geometry``). ``None``: the estimator's own self-check
        (``predict(X, return_residual=True)``); the scorer then raises ``ValueError`` for an
        estimator without forward models (its residuals are NaN).

    Returns
    -------
    callable
        ``scorer(estimator, X, y=None)`` for ``GridSearchCV(..., scoring=scorer)``. ``X`` (n, 12):
        poses (position in m, then the rotation row-major); ``y`` is not used (the held-out joints
        are one of several right answers). Returns ``-mean(misfit)`` in metres (higher is
        better); NaN if an answer is NaN (``on_failure="nan"``), which ``GridSearchCV`` ranks last.

    See ``examples/tune_with_gridsearch.py`` for a grid search that ranks by it.
    """
    if arm is not None and not isinstance(arm, ArmGeometry):
        raise TypeError(
            f"arm must be an ik_env.ArmGeometry (e.g. env.unwrapped.robot.geometry) or None for the "
            f"estimator's own self-check, got {type(arm).__name__}"
        )

    def scorer(estimator: Any, X: ArrayLike, y: ArrayLike | None = None) -> float:
        poses = np.asarray(X, dtype=np.float64)
        if poses.ndim != 2 or poses.shape[1] != 12:
            raise ValueError(f"X must be poses of shape (n, 12), got shape {poses.shape}")
        if arm is None:
            return -float(np.mean(_self_check(estimator, poses)))
        joints = np.asarray(estimator.predict(poses), dtype=np.float64)
        answered = np.isfinite(joints).all(axis=1)
        if not answered.all():
            return float("nan")  # a refused answer has no pose error; ranked last, not averaged away
        reached = forward_kinematics(arm, joints)
        position = np.linalg.norm(reached.position - poses[:, :3], axis=1)
        angle = geodesic_angle(reached.rotation, poses[:, 3:].reshape(-1, 3, 3))
        return -float(np.mean(pose_misfit(position, angle)))

    return scorer


def _self_check(estimator: Any, poses: np.ndarray) -> np.ndarray:
    """The estimator's own residuals (n,) m for its answers to ``poses``."""
    # Asked of the signature, so that a TypeError raised inside predict is not taken for this.
    if "return_residual" not in inspect.signature(estimator.predict).parameters:
        raise ValueError(
            f"pose_error_scorer(None) needs predict(X, return_residual=True), which "
            f"{type(estimator).__name__} does not take; pass the arm's geometry instead"
        )
    _, residual = estimator.predict(poses, return_residual=True)
    residual = np.asarray(residual, dtype=np.float64)
    if np.isnan(residual).all():
        raise ValueError(
            f"{type(estimator).__name__} has no forward model to check its answers with (every residual is NaN, "
            f"e.g. a nearest-neighbour tau); pass the arm's geometry: pose_error_scorer(robot.geometry)"
        )
    return residual
