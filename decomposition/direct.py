"""``DirectIK``: the paper's standard procedure, one regressor from poses to joints."""

from __future__ import annotations

import copy
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.utils._param_validation import Interval, StrOptions

from decomposition._base import (
    MEMORY_CONSTRAINTS,
    REGRESSOR,
    PoseRegressor,
    default_regressor,
    orientation_features,
    split_poses,
)
from decomposition._component import fit_component, is_incremental, partial_fit_component
from decomposition._fast import KernelCache
from decomposition.fitted import forward_model
from decomposition.records import Memory, Records
from decomposition.self_check import FAILURE_POLICIES, TOLERANCE, apply_failure_policy, pose_misfit
from decomposition.training_range import TrainingRange
from decomposition.validation import check_hint
from ik_env import geodesic_angle, project_to_so3

__all__ = ["DirectIK"]


def _angle_between(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle (n,) rad between the directions of rows a and b (n, 3); a zero row is pi away."""
    norm = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
    cross = np.linalg.norm(np.cross(a, b), axis=1)
    return np.where(norm > 0, np.arctan2(cross, np.sum(a * b, axis=1)), np.pi)


class DirectIK(KernelCache, PoseRegressor):
    """The paper's standard procedure: one regressor learns (X, Omega) -> joints directly.

    Parameters
    ----------
    estimator : regressor, default 1-nearest neighbour
        Any object with ``fit(X, y)`` and ``predict(X)``; cloned in ``fit``.
    orientation : {"five", "matrix"}
        Orientation input: the paper's five rotation-matrix elements, or all nine.
    normalize : bool
        Standardise each input and output column before the regressor sees it.
    memory : int or None
        On-line learning (``partial_fit``) keeps at most this many newest samples.
    forget_radius : float, rad
        On-line, a stored sample whose joints lie within this distance of a new sample's is
        dropped: the newest wins.
    refit_every : float
        On-line, a memory-based regressor is refitted once the samples added since the last fit
        reach this fraction of the memory, so the cost per sample stays bounded.
    contradiction : float >= 1 or None
        On-line, a stored sample near a new one in joint space stops being learned from when its
        pose disagrees with the new one's, after the local linear trend, by more than this many
        times the noise estimated from the stored neighbours' own disagreement (``Memory.add``):
        the same joints give the same pose on an unchanged arm, so the robot has changed there.
        None keeps only ``forget_radius``.
    on_failure : {"warn", "raise", "nan"}
        What ``predict`` does with answers whose self-check exceeds ``self_check_tolerance``: keep
        them and warn once a call (``SelfCheckWarning``), raise ``SelfCheckError``, or return NaN rows.
    self_check_tolerance : float > 0, m
        The residual above which an answer fails (``decomposition.self_check``: 1e-3 is 1 mm and 0.01 rad).

    Attributes
    ----------
    model_ : estimator
        The fitted component: the regressor's clone, standardised when ``normalize``.
    memory_ : Memory or None
        On-line, the samples kept (``memory_["X"]``, ``memory_["y"]``); None for a regressor
        that learns incrementally.
    movements_ : int
        Movements (samples) the current fit has learned from.
    training_range_ : TrainingRange
        What it was trained within: the box of the joints and the tool positions (``outside``).
    joint_low_, joint_high_ : ndarray, shape (6,), rad
        The box of the joints trained on (on-line, of every sample learned from).

    Notes
    -----
    Queries outside the workspace. :meth:`outside` says which poses lie outside what the learner
    was trained on: farther from every training position than half the diagonal of their extent
    (on-line, of every sample learned from); the orientation is not judged. Their answers are
    clipped to ``joint_low_``, ``joint_high_``, so that the robot accepts them and no component
    is asked far from where it learned. Other queries get the regressor's answer as it is, which
    near the workspace's edges, or on another branch of the IK, may lie beyond that box.
    ``DecomposedIK`` does the same with cross-points, tau's inputs, clipping theta before
    Omega_0 is asked.
    """

    _parameter_constraints: dict = {  # noqa: RUF012 - sklearn's convention
        "estimator": REGRESSOR,
        **MEMORY_CONSTRAINTS,
        "on_failure": [StrOptions(set(FAILURE_POLICIES))],
        "self_check_tolerance": [Interval(Real, 0, None, closed="neither")],
    }

    def __init__(
        self,
        estimator: Any = None,
        *,
        orientation: str = "five",
        normalize: bool = True,
        memory: int | None = None,
        forget_radius: float = 0.02,
        refit_every: float = 0.1,
        contradiction: float | None = 4.0,
        on_failure: str = "warn",
        self_check_tolerance: float = TOLERANCE,
    ) -> None:
        self.estimator = estimator
        self.orientation = orientation
        self.normalize = normalize
        self.memory = memory
        self.forget_radius = forget_radius
        self.refit_every = refit_every
        self.contradiction = contradiction
        self.on_failure = on_failure
        self.self_check_tolerance = self_check_tolerance

    def _inputs(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        position, rotation = split_poses(X)
        return np.hstack([position, orientation_features(rotation, self.orientation)])

    def _memory(self, X: NDArray[np.float64], y: NDArray[np.float64]) -> Memory:
        return Memory({"X": X, "y": y, "learn": np.ones(len(X), dtype=bool)}, locate="y", roles={"learn": slice(0, 6)})

    def fit(self, X: ArrayLike, y: ArrayLike) -> DirectIK:
        """Learn poses X (n, 12) -> joints y (n, 6) rad; forgets what was learned before.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Observed poses: position (m), then rotation row-major.
        y : array-like, shape (n, 6), rad
            The joints that produced them.

        Returns
        -------
        self
        """
        self._check_params()
        X, y = self._validate_training(X, y, reset=True)
        prototype = default_regressor(self.estimator)
        model = fit_component(prototype, self.normalize, self._inputs(X), y, "estimator")
        self.model_: Any = model
        self.memory_: Memory | None = None if is_incremental(prototype) else self._memory(X, y)
        self.movements_: int = len(X)
        self._set_range(TrainingRange.of(y, X[:, :3]))
        return self

    def _set_range(self, training: TrainingRange) -> None:
        self.training_range_ = training
        self.joint_low_, self.joint_high_ = training.joint_low, training.joint_high

    def fit_records(self, records: Records, **context: Any) -> DirectIK:
        """``fit`` on the poses and joints of a strategy's records.

        Parameters
        ----------
        records : Records
        **context
            What ``train`` hands a decomposition (references, nominal geometry): not needed.

        Returns
        -------
        self
        """
        return self.fit(records.pose.to_array(), records.joints)

    def partial_fit(self, X: ArrayLike, y: ArrayLike) -> DirectIK:
        """Add samples on-line; memory-based regressors are refitted on a bounded schedule.

        The first call is ``fit``. A regressor with ``partial_fit`` is updated with the new
        samples; any other is refitted on the memory once ``refit_every`` of it is new.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Observed poses: position (m), then rotation row-major.
        y : array-like, shape (n, 6), rad
            The joints that produced them.

        Returns
        -------
        self
        """
        if not hasattr(self, "model_"):
            return self.fit(X, y)
        self._check_params()
        X, y = self._validate_training(X, y, reset=False)
        prototype = default_regressor(self.estimator)
        if self.memory_ is None:
            self.model_ = partial_fit_component(self.model_, prototype, self.normalize, self._inputs(X), y, "estimator")
        else:
            memory = copy.copy(self.memory_)  # all or nothing: kept only once the refit succeeded
            memory.add(
                {"X": X, "y": y, "learn": np.ones(len(X), dtype=bool)},
                memory=self.memory,
                forget_radius=self.forget_radius,
                # Forward direction, poses (m and rotation elements) at the joints: one pose per joints.
                answers={"learn": (memory["X"], X)},
                contradiction=self.contradiction,
            )
            if memory.refit_due(self.refit_every):
                stored_X, stored_y = memory["X"], memory["y"]
                self.model_ = fit_component(prototype, self.normalize, self._inputs(stored_X), stored_y, "estimator")
                memory.fitted()
            self.memory_ = memory
        self.movements_ += len(X)
        self._set_range(self.training_range_.extended(y, X[:, :3]))
        return self

    def partial_fit_records(self, records: Records) -> DirectIK:
        """``partial_fit`` on the poses and joints of a strategy's records.

        Parameters
        ----------
        records : Records

        Returns
        -------
        self
        """
        return self.partial_fit(records.pose.to_array(), records.joints)

    def predict(
        self, X: ArrayLike, q_hint: ArrayLike | None = None, return_residual: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad for poses X (n, 12), clipped to the joint box for those ``outside`` (Notes).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        q_hint : array-like, shape (n, 6), rad, optional
            A guess of each answer, such as the previous answer in a control loop: a regressor
            that searches (``learners.InverseByForward``) starts there; others ignore it.
        return_residual : bool
            Also return each answer's self-check.

        Returns
        -------
        joints : ndarray, shape (n, 6), rad
            An answer whose self-check fails is dealt with by ``on_failure``.
        residual : ndarray, shape (n,), m
            With ``return_residual``: the pose misfit the regressor's own forward model predicts for
            each answer (``decomposition.self_check``); NaN for a regressor without one (only
            ``learners.InverseByForward`` has one). With the paper's five orientation elements the
            orientation misfit is the larger of the angles between the predicted and the queried
            third column and third row of the rotation: zero exactly when those five elements
            agree, a lower bound of the full angle.
        """
        X = self._validate_query(X)
        hint = check_hint(q_hint, len(X), 6)
        joints = self._component_kernels().ask("estimator", self.model_, self._inputs(X), 6, hint)
        joints = self.training_range_.clip(joints, self.training_range_.outside(X[:, :3]), slice(0, 6))
        residual = self._self_check(joints, X)
        joints = apply_failure_policy(joints, residual, self.self_check_tolerance, self.on_failure, type(self).__name__)
        return (joints, residual) if return_residual else joints

    def _self_check(self, joints: NDArray[np.float64], X: NDArray[np.float64]) -> NDArray[np.float64]:
        """The residual (n,) m of answers (n, 6) rad to poses X (n, 12) by the regressor's forward model."""
        forward = forward_model(self.model_)
        if forward is None:
            return np.full(len(X), np.nan)
        predicted = forward(joints)
        position, rotation = split_poses(X)
        if self.orientation == "matrix":
            angle = geodesic_angle(project_to_so3(predicted[:, 3:]), rotation)
        else:
            column, row = predicted[:, 3:6], np.hstack([predicted[:, 6:8], predicted[:, 5:6]])
            angle = np.maximum(_angle_between(column, rotation[:, :, 2]), _angle_between(row, rotation[:, 2, :]))
        return pose_misfit(np.linalg.norm(predicted[:, :3] - position, axis=1), angle)

    def outside(self, X: ArrayLike) -> NDArray[np.bool_]:
        """Whether each pose (n, 12) lies outside what the learner was trained on, shape (n,).

        True where the position is farther from every training position than half the diagonal of
        their extent (Notes).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.

        Returns
        -------
        ndarray of bool, shape (n,)
        """
        return self.training_range_.outside(self._validate_query(X)[:, :3])

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "model_")
