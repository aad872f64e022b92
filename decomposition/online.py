"""On-line learning of ``DecomposedIK`` (paper Sec. III-C, Fig. 10): new movements update the fit.

A mixin so that the estimator's module keeps to fitting and operation: incremental components
are updated with the new samples labelled by the current ones; any other regressor keeps its
records in a ``Memory`` and is refitted from it on the memory's schedule. A stored record that a
new one contradicts stops teaching tau (``Memory.add``), judged in the forward direction: the
cross-point it observed at its theta against the new record's at the new theta, after the
local linear trend. Omega_0's and phi_0's records follow the change through the label solver,
which re-solves every label from the records at each refit, and ``forget_radius``.

With ``learn_omega0="auto"`` Omega_0's residual on each batch of new records (the angle between
Omega_0(theta_i) Omega_i and phi_0^-1(nu_i), median) decides: Omega_0's learning is suspended
once the residual stops falling (its median over the last ``_SETTLED`` updates is no lower than
over the ``_SETTLED`` before, and not above sqrt(``omega0_tolerance``) times it: a jump is a
change, not convergence) and resumed once it rises (the median of the last ``_RISEN`` updates
above ``omega0_tolerance`` times its level at suspension).
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from decomposition._base import split_poses
from decomposition._fitting import COMPONENTS
from decomposition.cross_point import changed_offset
from decomposition.records import Memory, Records
from ik_env import Pose, project_to_so3

if TYPE_CHECKING:
    from decomposition.decomposed import DecomposedIK

__all__ = ["OnlineLearning"]

# The newest records (at least) a change of the tool offset is judged on: 84 unknowns (the 27-term
# cross-point of three outputs and t), so a few times that many equations.
_NEWEST = 200

_SETTLED = 10
"""Updates over which Omega_0's residual must have stopped falling before its learning is suspended."""
_RISEN = 3
"""Updates over which a risen residual resumes Omega_0's learning (one batch may be an outlier)."""


class OnlineLearning:
    """``partial_fit`` and ``partial_fit_records`` of ``DecomposedIK``."""

    omega0_residual_: list[float]
    omega0_events_: list[dict[str, Any]]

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

    def _records(
        self: DecomposedIK, X: ArrayLike, y: ArrayLike, cross_points: ArrayLike | None, reset: bool
    ) -> Records:
        """(pose, joints) samples, validated, as records of arbitrary movements (``fit``, ``partial_fit``)."""
        X, y = self._validate_training(X, y, reset=reset)
        position, rotation = split_poses(X)
        cross = None
        if cross_points is not None:
            cross = np.asarray(cross_points, dtype=np.float64)
            if cross.shape != (len(X), 3) or not np.all(np.isfinite(cross)):
                raise ValueError(f"cross_points must be finite with shape ({len(X)}, 3) in m, got shape {cross.shape}")
        return Records.observed(y, Pose(position, rotation, cross))

    def partial_fit_records(self: DecomposedIK, records: Records) -> DecomposedIK:
        """``partial_fit`` on a strategy's records (their roles are those of arbitrary movements)."""
        if not hasattr(self, "tau_"):
            return self.fit_records(records)
        self._check_params()
        self._validate_training(records.pose.to_array(), records.joints, reset=False)
        if self._learn_jointly(records):  # Omega_0 and phi_0^-1 linear: decomposition.joint_solve
            return self
        theta, nu, rotation = records.joints[:, :3], records.joints[:, 3:], records.pose.rotation
        tau_input = self._tau_inputs(records.pose, self.tool_offset_)
        components = self._components()
        # What the current Omega_0 and phi_0^-1 say of the new records, before they learn from them.
        labels = project_to_so3(self._ask("omega0", theta, 9))
        residual = self.fitted_decomposition().consistency(theta, nu, rotation, labels)
        learn_omega0 = self._omega0_learning(residual, records.omega0 & records.nu)
        if self.memory_ is None:
            fitted = {name: getattr(self, f"{name}_") for name in COMPONENTS}
            learned = components.update(fitted, self.theta0_, theta, nu, rotation, tau_input, learn_omega0)
            self.__dict__.update({f"{name}_": value for name, value in learned.items()})
        else:
            n = len(records)
            new = {"joints": records.joints, "rotation": rotation, "tau_input": tau_input, "labels": labels}
            new.update(
                known=np.zeros(n, dtype=bool),
                tau=records.tau,
                omega0=records.omega0,
                nu=records.nu,
            )
            memory = copy.copy(self.memory_)  # all or nothing: kept only once every refit succeeded
            memory.add(
                new,
                memory=self.memory,
                forget_radius=self.forget_radius,
                # tau only: the cross-point is observed and a function of theta alone. Omega_0's and
                # phi_0's answers are solved labels, re-solved from every record at each refit; judged
                # by them, a static robot lost consistent records (1-NN, paper-nn, 3000 movements:
                # 0.034 rad against 0.024 rad of orientation error).
                answers={"tau": (self.memory_["tau_input"], tau_input)},
                contradiction=self.contradiction,
            )
            if memory.refit_due(self.refit_every):
                offset = self._followed_offset(memory)
                kept = None if learn_omega0 else self.omega0_
                fitted = components.fit(memory, rounds=2, theta0=self.theta0_, omega0=kept)
                fitted["consistency_"] = self.consistency_ + fitted["consistency_"]
                self.__dict__.update(fitted)
                self.tool_offset_ = offset
            self.memory_ = memory
        self.movements_ += len(records)
        self._bound(records.joints, tau_input[records.tau], reset=False)
        return self

    def _followed_offset(self: DecomposedIK, memory: Memory) -> NDArray[np.float64]:
        """The offset t (3,) m after a change of the tool, judged on the newest records; tau's inputs
        in ``memory`` are moved to it. With ``cross_point="estimated"`` only: a sensor or the nominal
        description gives t otherwise."""
        offset = self.tool_offset_
        if self.cross_point != "estimated":
            return offset
        rotation, tau_input = memory["rotation"], memory["tau_input"]
        newest = slice(-max(_NEWEST, memory.since_fit), None)
        position = tau_input[newest] + rotation[newest] @ offset
        changed = changed_offset(memory["joints"][newest], position, rotation[newest], offset)
        if changed is None:
            return offset
        memory.columns = {**memory.columns, "tau_input": tau_input + rotation @ (offset - changed)}
        return changed

    def _omega0_learning(self: DecomposedIK, residual: NDArray[np.float64], rows: NDArray[np.bool_]) -> bool:
        """Whether Omega_0 learns from this batch; records its residual on the batch.

        ``residual`` (n,) rad is the angle between Omega_0(theta_i) Omega_i and phi_0^-1(nu_i)
        (``FittedDecomposition.consistency``); ``rows`` the records that teach both. With
        ``learn_omega0="auto"`` the residual decides (module docstring), and each decision is kept
        in ``omega0_events_``.
        """
        if rows.any():
            self.omega0_residual_ = [*self.omega0_residual_, float(np.median(residual[rows]))]
        if self.learn_omega0 != "auto":
            return bool(self.learn_omega0)
        last = self.omega0_events_[-1] if self.omega0_events_ else None
        since = np.asarray(self.omega0_residual_[last["update"] if last else 0 :])
        suspended = last is not None and last["state"] == "suspended"
        if suspended:
            risen = len(since) >= _RISEN and np.median(since[-_RISEN:]) > self.omega0_tolerance * last["residual_rad"]
            if risen:
                self._omega0_event("resumed", float(np.median(since[-_RISEN:])))
            return risen
        if len(since) >= 2 * _SETTLED:
            recent, before = np.median(since[-_SETTLED:]), np.median(since[-2 * _SETTLED : -_SETTLED])
            # Stopped falling, but not risen: a residual that jumps (a change) is no evidence of convergence.
            if before <= recent <= np.sqrt(self.omega0_tolerance) * before:
                self._omega0_event("suspended", float(np.median(since[-2 * _SETTLED :])))
                return False
        return True

    def _omega0_event(self: DecomposedIK, state: str, residual: float) -> None:
        event = {"update": len(self.omega0_residual_), "movement": self.movements_, "state": state}
        self.omega0_events_ = [*self.omega0_events_, {**event, "residual_rad": residual}]
