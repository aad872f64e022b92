"""On-line learning of ``DecomposedIK`` (paper Sec. III-C, Fig. 10): new movements update the fit.

A mixin so that the estimator's module keeps to fitting and operation: incremental components
are updated with the new samples labelled by the current ones; any other regressor keeps its
records in a ``Memory`` and is refitted from it on the memory's schedule.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from decomposition._fitting import COMPONENTS
from decomposition.records import Records
from ik_env import project_to_so3

if TYPE_CHECKING:
    from decomposition.decomposed import DecomposedIK

__all__ = ["OnlineLearning"]


class OnlineLearning:
    """``partial_fit`` and ``partial_fit_records`` of ``DecomposedIK``."""

    def partial_fit(
        self: DecomposedIK, X: ArrayLike, y: ArrayLike, cross_points: ArrayLike | None = None
    ) -> DecomposedIK:
        """Learn on-line from new (pose, joints) samples (paper Fig. 10); the first call is ``fit``.

        When every component's regressor has ``partial_fit``, each is updated with the new
        samples labelled by the current components (the paper's on-line rule, the known point
        (theta_0, I) presented with every update). Otherwise the records are kept in
        ``memory_`` and the components refitted, after two labelling rounds over it, once the
        new records reach ``refit_every`` of it, so the cost per sample stays bounded.
        """
        if not hasattr(self, "tau_"):
            return self.fit(X, y, cross_points)
        return self.partial_fit_records(self._records(X, y, cross_points, reset=False))

    def partial_fit_records(self: DecomposedIK, records: Records) -> DecomposedIK:
        """``partial_fit`` on a strategy's records (their roles are those of arbitrary movements)."""
        if not hasattr(self, "tau_"):
            return self.fit_records(records)
        self._check_params()
        self._validate_training(records.pose.to_array(), records.joints, reset=False)
        theta, nu, rotation = records.joints[:, :3], records.joints[:, 3:], records.pose.rotation
        tau_input = self._tau_inputs(records.pose, self.tool_offset_)
        components = self._components()
        if self.memory_ is None:
            fitted = {name: getattr(self, f"{name}_") for name in COMPONENTS}
            learned = components.update(fitted, self.theta0_, theta, nu, rotation, tau_input, self.learn_omega0)
            self.__dict__.update({f"{name}_": value for name, value in learned.items()})
        else:
            labels = project_to_so3(self._ask("omega0", theta, 9))
            n = len(records)
            new = {"joints": records.joints, "rotation": rotation, "tau_input": tau_input, "labels": labels}
            new.update(
                known=np.zeros(n, dtype=bool),
                tau=records.tau,
                omega0=records.omega0,
                nu=records.nu,
            )
            memory = copy.copy(self.memory_)  # all or nothing: kept only once every refit succeeded
            memory.add(new, memory=self.memory, forget_radius=self.forget_radius)
            if memory.refit_due(self.refit_every):
                kept = None if self.learn_omega0 else self.omega0_
                fitted = components.fit(memory, rounds=2, theta0=self.theta0_, omega0=kept)
                fitted["consistency_"] = self.consistency_ + fitted["consistency_"]
                self.__dict__.update(fitted)
            self.memory_ = memory
        self.movements_ += len(records)
        self._bound(records.joints, tau_input[records.tau], reset=False)
        return self
