"""The payload as an input of tau and Omega_0: ``DecomposedIK(payload_input=True)``.

The paper's future work: "include the weight changes as an extra variable ... add this variable as
an input in the learning of Omega_0 and tau". tau then learns (X*, w) -> theta and Omega_0 learns
(theta, w) -> rotation, w the payload (kg) each record carried (``Records.payload``); phi_0 and
phi_0^-1 keep their three inputs. The operation, the second search of tau's branches and the
self-check are the decomposition's own, run once per distinct payload of a query with tau and Omega_0
bound to it (:class:`AtPayload`): the queries that share a payload are one batch, and a tau that
inverts a forward model of (theta, w) (``learners.InverseByForward(conditions=1)``) keeps its
forward model, so the self-check and the branch search still judge its answers.

Only the strategies whose Omega_0 labels are exact are supported (independent and partially
overlapped: every record holds the arm at theta_0 or the wrist at nu'); the fully overlapped label
solver, the joint solve and on-line learning label Omega_0 by its own inputs and are refused, as
is ``residual`` (its nominal components take three inputs).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.compose import TransformedTargetRegressor
from sklearn.pipeline import Pipeline

from decomposition._base import split_poses
from decomposition._fast import Kernels, kernel
from decomposition.branches import answer
from decomposition.fitted import FittedDecomposition
from decomposition.records import Records
from decomposition.solutions import box_starts
from ik_env import Pose
from ik_env.loads import carried_payloads

__all__ = ["AtPayload", "check_payload", "check_payload_records", "payload_answer", "payload_pose"]

SUPPORTED = "the independent and partially overlapped strategies (exact Omega_0 labels), off-line"


def check_payload(payload: ArrayLike | None, n: int, takes: bool) -> NDArray[np.float64] | None:
    """The payload (n,) kg of ``n`` queries, or None for a learner blind to it; anything else raises.

    Parameters
    ----------
    payload : float or array-like of shape (n,), kg, or None
    n : int
        Queries.
    takes : bool
        ``payload_input``: the payload is then required; without, it is refused.

    Returns
    -------
    ndarray, shape (n,), or None

    Raises
    ------
    ValueError
        For a payload missing or given against ``takes``, of another shape, or not finite masses in
        [0, ``ik_env.MAX_PAYLOAD``] kg.
    """
    if not takes:
        if payload is not None:
            raise ValueError(f"payload was given to a DecomposedIK blind to it (payload_input=False): {payload!r:.80}")
        return None
    if payload is None:
        raise ValueError(
            f"payload is required by DecomposedIK(payload_input=True): the payload (kg) each of the {n} "
            "queries is for, a number or shape (n,)"
        )
    return carried_payloads(payload, n)


def check_payload_records(records: Records, residual: bool) -> None:
    """Refuse records (or settings) whose Omega_0 labels the payload-aware decomposition cannot learn from.

    Parameters
    ----------
    records : Records
    residual : bool
        ``DecomposedIK.residual``.

    Raises
    ------
    ValueError
        For ``residual``, or records that teach Omega_0 or phi_0 without holding the arm or the
        wrist (the fully overlapped scheme's, or ``fit``'s arbitrary samples).
    """
    if residual:
        raise ValueError("payload_input=True supports residual=False only: the nominal components take three inputs")
    free = (records.held == "none") & (records.omega0 | records.nu)
    if free.any():
        raise ValueError(
            f"payload_input=True supports {SUPPORTED}: {int(free.sum())} of the {len(records)} records teach "
            "Omega_0 or phi_0 without holding the arm at theta_0 or the wrist at nu' (fully overlapped, or "
            "fit(X, y)'s arbitrary samples)"
        )


def _bare_forward(component: Any) -> Any:
    """The forward model (theta, w) -> X* of a bare fitted tau that takes conditions, else None."""
    if isinstance(component, TransformedTargetRegressor | Pipeline) or getattr(component, "conditions", 0) != 1:
        return None
    forward = getattr(component, "forward_", None)
    return forward if callable(getattr(forward, "predict", None)) else None


class _ForwardAtPayload:
    """A forward model of (theta, w) as one of theta, w held: what ``forward_model`` reads of :class:`AtPayload`."""

    def __init__(self, forward: Any, payload: float) -> None:
        self.forward, self.payload = forward, payload

    def predict(self, Y: NDArray[np.float64]) -> NDArray[np.float64]:
        Y = np.asarray(Y, dtype=np.float64)
        return self.forward.predict(np.column_stack([Y, np.full(len(Y), self.payload)]))


class AtPayload:
    """A fitted component that takes the payload as its last input, asked at one payload.

    Parameters
    ----------
    component : fitted estimator
        ``DecomposedIK.tau_`` or ``omega0_`` of a payload-aware fit (inputs (n, 4)).
    payload : float, kg

    Attributes
    ----------
    forward_ : object with ``predict``
        Where ``component`` is a bare ``InverseByForward(conditions=1)``: its forward model with the
        payload held, theta (n, 3) rad -> X* (n, 3) m (``decomposition.fitted.forward_model``).
    """

    component: Any
    payload: float
    forward_: Any

    def __init__(self, component: Any, payload: float) -> None:
        self.component, self.payload = component, float(payload)
        self._kernel, _ = kernel(component)
        forward = _bare_forward(component)
        if forward is not None:
            self.forward_ = _ForwardAtPayload(forward, self.payload)

    def predict(self, X: ArrayLike, q_hint: ArrayLike | None = None) -> NDArray[np.float64]:
        """The component's answer for inputs X (n, 3) with the payload appended as a fourth column."""
        X = np.asarray(X, dtype=np.float64)
        return np.asarray(self._kernel(np.column_stack([X, np.full(len(X), self.payload)]), q_hint))


def _groups(payload: NDArray[np.float64]) -> list[tuple[float, NDArray[np.intp]]]:
    values, group = np.unique(payload, return_inverse=True)
    return [(float(value), np.flatnonzero(group.ravel() == k)) for k, value in enumerate(values)]


def _at(fitted: FittedDecomposition, payload: float) -> FittedDecomposition:
    # Fresh kernels: the bound components are new objects at every call.
    return dataclasses.replace(
        fitted, tau=AtPayload(fitted.tau, payload), omega0=AtPayload(fitted.omega0, payload), kernels=Kernels()
    )


def payload_answer(
    estimator: Any,
    X: NDArray[np.float64],
    payload: NDArray[np.float64],
    hint: NDArray[np.float64] | None,
    kept: Callable[[NDArray[np.float64], NDArray[np.bool_], slice], NDArray[np.float64]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``DecomposedIK.predict``'s numpy path for a payload-aware fit: the operation per distinct payload.

    Parameters
    ----------
    estimator : DecomposedIK
        Fitted with ``payload_input=True``.
    X : ndarray, shape (n, 12)
        Validated poses: position (m), then the rotation row-major.
    payload : ndarray, shape (n,), kg
        Validated (:func:`check_payload`).
    hint : ndarray, shape (n, 6), rad, or None
        Validated hints.
    kept : callable
        As for ``decomposition._compiled.numpy_answer``.

    Returns
    -------
    joints : ndarray, shape (n, 6), rad
    residual : ndarray, shape (n,), m
        ``decomposition.branches.answer``'s, by the forward models at each query's payload.
    """
    position, rotation = split_poses(X)
    outside = estimator.training_range_.outside(position - rotation @ estimator.tool_offset_)
    starts = box_starts(estimator.joint_low_[:3], estimator.joint_high_[:3])
    fitted = estimator.fitted_decomposition()
    joints, residual = np.empty((len(X), 6)), np.empty(len(X))
    for value, rows in _groups(payload):
        part = None if hint is None else hint[rows]
        joints[rows], residual[rows] = answer(
            _at(fitted, value), position[rows], rotation[rows], part, outside[rows], kept, starts
        )
    return joints, residual


def payload_pose(fitted: FittedDecomposition, joints: NDArray[np.float64], payload: NDArray[np.float64]) -> Pose:
    """``FittedDecomposition.predict_pose`` at each row's payload (n,) kg: the pose (n,) at joints (n, 6) rad."""
    position, rotation, cross = np.empty((len(joints), 3)), np.empty((len(joints), 3, 3)), np.empty((len(joints), 3))
    for value, rows in _groups(payload):
        pose = _at(fitted, value).predict_pose(joints[rows])
        position[rows], rotation[rows], cross[rows] = pose.position, pose.rotation, pose.cross_point
    return Pose(position, rotation, cross)
