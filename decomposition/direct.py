"""``DirectIK``: the paper's standard procedure, one regressor from poses to joints."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from decomposition._base import (
    MEMORY_CONSTRAINTS,
    REGRESSOR,
    PoseRegressor,
    default_regressor,
    orientation_features,
    split_poses,
)
from decomposition._component import fit_component, is_incremental, partial_fit_component, predict_component
from decomposition.records import Memory, Records

__all__ = ["DirectIK"]


class DirectIK(PoseRegressor):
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

    Attributes
    ----------
    model_ : estimator
        The fitted component: the regressor's clone, standardised when ``normalize``.
    memory_ : Memory or None
        On-line, the samples kept (``memory_["X"]``, ``memory_["y"]``); None for a regressor
        that learns incrementally.
    movements_ : int
        Movements (samples) the current fit has learned from.
    """

    _parameter_constraints: dict = {"estimator": REGRESSOR, **MEMORY_CONSTRAINTS}  # noqa: RUF012 - sklearn's convention

    def __init__(
        self,
        estimator: Any = None,
        *,
        orientation: str = "five",
        normalize: bool = True,
        memory: int | None = None,
        forget_radius: float = 0.02,
        refit_every: float = 0.1,
    ) -> None:
        self.estimator = estimator
        self.orientation = orientation
        self.normalize = normalize
        self.memory = memory
        self.forget_radius = forget_radius
        self.refit_every = refit_every

    def _inputs(self, X: NDArray) -> NDArray:
        position, rotation = split_poses(X)
        return np.hstack([position, orientation_features(rotation, self.orientation)])

    def _memory(self, X: NDArray, y: NDArray) -> Memory:
        return Memory({"X": X, "y": y, "learn": np.ones(len(X), dtype=bool)}, locate="y", roles={"learn": slice(0, 6)})

    def fit(self, X: ArrayLike, y: ArrayLike) -> DirectIK:
        """Learn poses X (n, 12) -> joints y (n, 6) rad; forgets what was learned before."""
        self._check_params()
        X, y = self._validate_training(X, y, reset=True)
        prototype = default_regressor(self.estimator)
        model = fit_component(prototype, self.normalize, self._inputs(X), y, "estimator")
        self.model_ = model
        self.memory_ = None if is_incremental(prototype) else self._memory(X, y)
        self.movements_ = len(X)
        return self

    def fit_records(self, records: Records, **context: Any) -> DirectIK:
        """``fit`` on the poses and joints of a strategy's records (``context`` is not needed)."""
        return self.fit(records.pose.to_array(), records.joints)

    def partial_fit(self, X: ArrayLike, y: ArrayLike) -> DirectIK:
        """Add samples on-line; memory-based regressors are refitted on a bounded schedule.

        The first call is ``fit``. A regressor with ``partial_fit`` is updated with the new
        samples; any other is refitted on the memory once ``refit_every`` of it is new.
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
            )
            if memory.refit_due(self.refit_every):
                stored_X, stored_y = memory["X"], memory["y"]
                self.model_ = fit_component(prototype, self.normalize, self._inputs(stored_X), stored_y, "estimator")
                memory.fitted()
            self.memory_ = memory
        self.movements_ += len(X)
        return self

    def partial_fit_records(self, records: Records) -> DirectIK:
        """``partial_fit`` on the poses and joints of a strategy's records."""
        return self.partial_fit(records.pose.to_array(), records.joints)

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Joints (n, 6) rad for poses X (n, 12)."""
        X = self._validate_query(X)
        return predict_component(self.model_, self._inputs(X), 6, "estimator")

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "model_")
