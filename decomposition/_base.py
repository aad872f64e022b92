"""What both IK estimators share: pose inputs, parameter checks, scoring and tags."""

from __future__ import annotations

from numbers import Integral, Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, MetaEstimatorMixin, RegressorMixin
from sklearn.neighbors import KNeighborsRegressor
from sklearn.utils import Tags
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions

from decomposition._component import regressor_tags
from decomposition.validation import pose_queries, pose_training_data
from ik_env import orientation_five

__all__ = ["ORIENTATIONS", "PoseRegressor", "default_regressor", "orientation_features", "split_poses"]

ORIENTATIONS = ("five", "matrix")

REGRESSOR = [None, HasMethods(["fit", "predict"])]
MEMORY_CONSTRAINTS = {
    "orientation": [StrOptions(set(ORIENTATIONS))],
    "normalize": ["boolean"],
    "memory": [None, Interval(Integral, 1, None, closed="left")],
    "forget_radius": [Interval(Real, 0, None, closed="left")],
    "refit_every": [Interval(Real, 0, None, closed="neither")],
    "contradiction": [None, Interval(Real, 1, None, closed="left")],
}


def orientation_features(rotation: ArrayLike, orientation: str) -> NDArray[np.float64]:
    """Learner input for orientations (n, 3, 3): the paper's five elements, or all nine."""
    if orientation == "five":
        return orientation_five(rotation)
    return np.asarray(rotation).reshape(-1, 9)


def split_poses(X: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pose arrays (n, 12) as positions (n, 3) and rotations (n, 3, 3)."""
    return X[:, :3], X[:, 3:].reshape(-1, 3, 3)


def default_regressor(estimator: Any) -> Any:
    """The user's regressor, or the paper's 1-nearest neighbour."""
    return KNeighborsRegressor(n_neighbors=1) if estimator is None else estimator


class PoseRegressor(RegressorMixin, MetaEstimatorMixin, BaseEstimator):
    """Poses X (n, 12) (position in m, then the rotation row-major) -> joints (n, 6) rad."""

    def _check_params(self) -> None:
        """Every parameter against ``_parameter_constraints``, each failure a ValueError naming it."""
        self._validate_params()
        for name, constraints in self._parameter_constraints.items():
            integral = any(isinstance(c, Interval) and c.type is Integral for c in constraints)
            if integral and isinstance(getattr(self, name), bool | np.bool_):
                raise ValueError(f"The {name!r} parameter of {type(self).__name__} must be an int, got a bool")

    def _validate_training(
        self, X: ArrayLike, y: ArrayLike, reset: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return pose_training_data(self, X, y, reset)

    def _validate_query(self, X: ArrayLike) -> NDArray[np.float64]:
        return pose_queries(self, X)

    def score(self, X: ArrayLike, y: ArrayLike, sample_weight: ArrayLike | None = None) -> float:
        """R^2 of the predicted joints, as for any scikit-learn regressor (higher is better).

        It ranks IK learners badly: an answer on another branch than ``y`` (the wrist flip) reaches
        the pose and scores low. Select models with ``scoring=decomposition.pose_error_scorer(...)``
        (pose misfit by the arm's forward kinematics or the learner's own self-check) and judge
        them on the robot with ``decomposition.evaluate``.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position in m, then the rotation row-major.
        y : array-like, shape (n, 6), rad
            The joints that reached them.
        sample_weight : array-like, shape (n,), optional

        Returns
        -------
        float
            R^2 over the six joints (1 is perfect).
        """
        return super().score(X, y, sample_weight=sample_weight)

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        regressor = default_regressor(getattr(self, "estimator", None))
        tags.non_deterministic = regressor_tags(regressor).non_deterministic  # the user's regressor's own say
        tags.target_tags.single_output = False
        tags.target_tags.multi_output = True
        tags.target_tags.required = True
        return tags
