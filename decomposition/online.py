"""On-line learning of ``DecomposedIK`` (paper Sec. III-C, Fig. 10): new movements update the fit.

Functions and small values over what the estimator has learned (a ``FittedDecomposition``, its
``Memory`` and its history of Omega_0's residual): they return the attributes that change, and
``DecomposedIK.partial_fit_records`` assigns them. Incremental components are updated with the new
samples labelled by the current ones; any other regressor keeps its records in a ``Memory`` and
is refitted from it on the memory's schedule. A stored record that a new one contradicts stops
teaching tau (``Memory.add``), judged in the forward direction: the cross-point it observed at its
theta against the new record's at the new theta, after the local linear trend. Omega_0's and
phi_0's records follow the change through the label solver, which re-solves every label from the
records at each refit, and ``forget_radius``.

With ``learn_omega0="auto"`` Omega_0's residual on each batch of new records (the angle between
Omega_0(theta_i) Omega_i and phi_0^-1(nu_i), median) decides (:class:`Omega0Schedule`): Omega_0's
learning is suspended once the residual stops falling (its median over the last ``_SETTLED``
updates is no lower than over the ``_SETTLED`` before, and not above sqrt(``omega0_tolerance``)
times it: a jump is a change, not convergence) and resumed once it rises (the median of the last
``_RISEN`` updates above ``omega0_tolerance`` times its level at suspension).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition._fitting import COMPONENTS, Components
from decomposition.cross_point import changed_offset, cross_point_inputs
from decomposition.fitted import FittedDecomposition
from decomposition.records import Memory, Records
from decomposition.training_range import TrainingRange

__all__ = ["Omega0Schedule", "OnlineLearning", "followed_offset"]

# The newest records (at least) a change of the tool offset is judged on: 84 unknowns (the 27-term
# cross-point of three outputs and t), so a few times that many equations.
_NEWEST = 200

_SETTLED = 10
"""Updates over which Omega_0's residual must have stopped falling before its learning is suspended."""
_RISEN = 3
"""Updates over which a risen residual resumes Omega_0's learning (one batch may be an outlier)."""

Event = dict[str, Any]


@dataclass(frozen=True)
class Omega0Schedule:
    """Whether Omega_0 learns from a batch: ``learn_omega0`` and, for ``"auto"``, its residual's history.

    Parameters
    ----------
    setting : bool or "auto"
        ``DecomposedIK.learn_omega0``.
    tolerance : float > 1
        ``DecomposedIK.omega0_tolerance``.
    """

    setting: bool | str
    tolerance: float

    def decide(
        self,
        residual: NDArray[np.float64],
        rows: NDArray[np.bool_],
        history: list[float],
        events: list[Event],
        movements: int,
    ) -> tuple[bool, list[float], list[Event]]:
        """Whether Omega_0 learns from this batch, and the history and events with the batch's.

        Parameters
        ----------
        residual : ndarray, shape (n,), rad
            The angle between Omega_0(theta_i) Omega_i and phi_0^-1(nu_i) of the batch's records
            (``FittedDecomposition.consistency``).
        rows : ndarray of bool, shape (n,)
            The records that teach both Omega_0 and phi_0: their median residual joins ``history``.
        history : list of float, rad
            Each update's median residual so far (``DecomposedIK.omega0_residual_``).
        events : list of dict
            The suspensions and resumptions so far (``DecomposedIK.omega0_events_``).
        movements : int
            Movements learned before this batch (an event's ``movement``).

        Returns
        -------
        learn : bool
        history : list of float, rad
        events : list of dict
            New lists (the arguments are not changed); with ``"auto"``, a decision that changes
            the state adds an event (``update``, ``movement``, ``state``, ``residual_rad``).
        """
        if rows.any():
            history = [*history, float(np.median(residual[rows]))]
        if self.setting != "auto":
            return bool(self.setting), history, events

        def event(state: str, level: float) -> list[Event]:
            return [*events, {"update": len(history), "movement": movements, "state": state, "residual_rad": level}]

        last = events[-1] if events else None
        since = np.asarray(history[last["update"] if last else 0 :])
        if last is not None and last["state"] == "suspended":
            risen = len(since) >= _RISEN and np.median(since[-_RISEN:]) > self.tolerance * last["residual_rad"]
            if risen:
                return True, history, event("resumed", float(np.median(since[-_RISEN:])))
            return False, history, events
        if len(since) >= 2 * _SETTLED:
            recent, before = np.median(since[-_SETTLED:]), np.median(since[-2 * _SETTLED : -_SETTLED])
            # Stopped falling, but not risen: a residual that jumps (a change) is no evidence of convergence.
            if before <= recent <= np.sqrt(self.tolerance) * before:
                return False, history, event("suspended", float(np.median(since[-2 * _SETTLED :])))
        return True, history, events


def followed_offset(memory: Memory, offset: NDArray[np.float64]) -> NDArray[np.float64]:
    """The offset t after a change of the tool, judged on the newest records of ``memory``.

    Parameters
    ----------
    memory : Memory
        The records (columns joints, rotation, tau_input). Where t changed, its tau_input column
        is replaced by the cross-points at the new t.
    offset : ndarray, shape (3,), m
        The current t, in the gripper frame.

    Returns
    -------
    ndarray, shape (3,), m
        The new t, or ``offset`` itself where the records show no change.
    """
    rotation, tau_input = memory["rotation"], memory["tau_input"]
    newest = slice(-max(_NEWEST, memory.since_fit), None)
    position = tau_input[newest] + rotation[newest] @ offset
    changed = changed_offset(memory["joints"][newest], position, rotation[newest], offset)
    if changed is None:
        return offset
    memory.columns = {**memory.columns, "tau_input": tau_input + rotation @ (offset - changed)}
    return changed


@dataclass(frozen=True)
class OnlineLearning:
    """``DecomposedIK``'s on-line update on the label solver's road: the parameters it reads.

    Parameters
    ----------
    components : Components
        The components' regressors and settings (``decomposition._fitting``).
    schedule : Omega0Schedule
        Whether Omega_0 learns from a batch.
    memory : int or None
        At most this many newest records are kept.
    forget_radius : float, rad
    refit_every : float
    contradiction : float or None
        As ``DecomposedIK``'s parameters of these names.
    cross_point : {"estimated", "sensed", "nominal"}
        How t is found: only an estimated t follows a change of the tool (a sensor or the nominal
        description gives it otherwise).
    """

    components: Components
    schedule: Omega0Schedule
    memory: int | None
    forget_radius: float
    refit_every: float
    contradiction: float | None
    cross_point: str

    @classmethod
    def of(cls, params: Mapping[str, Any], components: Components) -> OnlineLearning:
        """The on-line update of ``DecomposedIK``'s parameters.

        Parameters
        ----------
        params : mapping
            ``DecomposedIK.get_params(deep=False)``: read by name.
        components : Components
            The components' regressors, residual ones about the fitted theta_0 and nominal arm.

        Returns
        -------
        OnlineLearning
        """
        return cls(
            components,
            Omega0Schedule(params["learn_omega0"], params["omega0_tolerance"]),
            params["memory"],
            params["forget_radius"],
            params["refit_every"],
            params["contradiction"],
            params["cross_point"],
        )

    def learn(
        self,
        fitted: FittedDecomposition,
        records: Records,
        *,
        memory: Memory | None,
        consistency: list[float],
        history: list[float],
        events: list[Event],
        movements: int,
        training: TrainingRange,
    ) -> dict[str, Any]:
        """The fitted attributes that change when ``records`` are learned; nothing given is changed.

        Parameters
        ----------
        fitted : FittedDecomposition
            What the estimator has learned so far.
        records : Records
            The new records.
        memory : Memory or None
            ``DecomposedIK.memory_``: None when every component learns incrementally.
        consistency : list of float, rad
            ``DecomposedIK.consistency_``, which a refit's labelling rounds extend.
        history, events, movements
            ``DecomposedIK.omega0_residual_``, ``omega0_events_`` and ``movements_``
            (:meth:`Omega0Schedule.decide`).
        training : TrainingRange
            ``DecomposedIK.training_range_``, which the records' cross-points at the current t extend.

        Returns
        -------
        dict
            By attribute name: ``omega0_residual_``, ``omega0_events_``, ``movements_``,
            ``training_range_``, the updated components (``tau_`` ...); with a memory, ``memory_``
            and, once a refit is due, every component, ``consistency_`` and ``tool_offset_``.
        """
        theta, nu, rotation = records.joints[:, :3], records.joints[:, 3:], records.pose.rotation
        tau_input = cross_point_inputs(records.pose, fitted.tool_offset, sensed=self.cross_point == "sensed")
        # What the current Omega_0 and phi_0^-1 say of the new records, before they learn from them.
        labels = fitted.rotation_to_reference(theta)
        residual = fitted.consistency(theta, nu, rotation, labels)
        learn_omega0, history, events = self.schedule.decide(
            residual, records.omega0 & records.nu, history, events, movements
        )
        changes: dict[str, Any] = {
            "omega0_residual_": history,
            "omega0_events_": events,
            "movements_": movements + len(records),
            "training_range_": training.extended(records.joints, tau_input[records.tau]),
        }
        if memory is None:
            current = {name: getattr(fitted, name) for name in COMPONENTS}
            learned = self.components.update(current, fitted.theta0, theta, nu, rotation, tau_input, learn_omega0)
            changes.update({f"{name}_": value for name, value in learned.items()})
            return changes
        n = len(records)
        new = {"joints": records.joints, "rotation": rotation, "tau_input": tau_input, "labels": labels}
        new.update(known=np.zeros(n, dtype=bool), tau=records.tau, omega0=records.omega0, nu=records.nu)
        memory = copy.copy(memory)  # all or nothing: kept only once every refit succeeded
        memory.add(
            new,
            memory=self.memory,
            forget_radius=self.forget_radius,
            # tau only: the cross-point is observed and a function of theta alone. Omega_0's and
            # phi_0's answers are solved labels, re-solved from every record at each refit; judged
            # by them, a static robot lost consistent records (1-NN, paper-nn, 3000 movements:
            # 0.034 rad against 0.024 rad of orientation error).
            answers={"tau": (memory["tau_input"], tau_input)},
            contradiction=self.contradiction,
        )
        changes["memory_"] = memory
        if memory.refit_due(self.refit_every):
            estimated = self.cross_point == "estimated"
            offset = followed_offset(memory, fitted.tool_offset) if estimated else fitted.tool_offset
            kept = None if learn_omega0 else fitted.omega0
            refit = self.components.fit(memory, rounds=2, theta0=fitted.theta0, omega0=kept)
            changes.update(refit, consistency_=consistency + refit["consistency_"], tool_offset_=offset)
        return changes
