"""What ``train`` needs of a learner: a typed contract, not a class to inherit from.

``train`` hands a strategy's observed :class:`~decomposition.records.Records` to the learner
through two public methods; any estimator that has them trains with the ``"standard"``
strategy (``DirectIK``, ``learners.CalibratedIK``, a user's own). The decomposition's strategies
also ask the learner where it wants the arm and the wrist held (its references theta_0 and nu')
and how it finds the cross-point: :class:`DecompositionLearner`.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from decomposition.records import Records
from ik_env import ArmGeometry

__all__ = ["DecompositionLearner", "RecordLearner"]


@runtime_checkable
class RecordLearner(Protocol):
    """A learner ``train`` can feed: it learns from a strategy's records, at once or on-line."""

    def fit_records(
        self, records: Records, *, reference: ArrayLike | None = None, nominal_geometry: ArmGeometry | None = None
    ) -> Any:
        """Learn from ``records``, forgetting what was learned before; returns the learner.

        A learner may ignore ``reference`` and ``nominal_geometry``.

        Parameters
        ----------
        records : Records
            The strategy's observed movements (joints, poses and their roles).
        reference : array-like, shape (6,), rad, optional
            The (theta_0, nu') the strategy's movements held, where it held any.
        nominal_geometry : ArmGeometry, optional
            The robot's nominal description.

        Returns
        -------
        self
            The learner itself, fitted.
        """
        ...

    def partial_fit_records(self, records: Records) -> Any:
        """Learn from new ``records`` on-line, keeping what was learned; returns the learner.

        Parameters
        ----------
        records : Records
            The new movements observed since the last fit.

        Returns
        -------
        self
            The learner itself, updated.
        """
        ...


@runtime_checkable
class DecompositionLearner(RecordLearner, Protocol):
    """A learner of the decomposition's strategies: it also says which movements they must hold."""

    cross_point: str
    """How it finds the cross-point: "estimated" (the strategies spend three movements on it), "sensed", "nominal"."""

    def references(self, default: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """theta_0 and nu' (3,) rad, given the workspace centre ``default`` (6,) rad.

        Parameters
        ----------
        default : array-like, shape (6,), rad
            The workspace centre, used where the learner has no references of its own.

        Returns
        -------
        theta0 : ndarray, shape (3,), rad
            The arm configuration the strategies hold while the wrist moves.
        nu_ref : ndarray, shape (3,), rad
            The wrist configuration nu' held while the arm moves.
        """
        ...
