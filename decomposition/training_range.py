"""What a learner was trained within, as a value: the box of its training joints and its training positions.

``DirectIK`` (tool positions), ``DecomposedIK`` (tau's inputs, the cross-points) and
``learners.CalibratedIK`` (tool positions) keep one :class:`TrainingRange` each, so that all
three flag the same queries ``outside`` by one rule: a position farther from every training
position than :data:`OUTSIDE_DISTANCE` times the diagonal of their extent. Learning more makes a
new range (:meth:`TrainingRange.extended`), so an update that fails leaves the old one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = ["KEEP_APART", "OUTSIDE_DISTANCE", "TrainingRange"]

OUTSIDE_DISTANCE = 0.5
"""A query is outside when farther from every training position than this fraction of the diagonal
of their extent. Inside the workspace, 28 random samples left no query that far (worst of 20 draws,
on each named workspace; a quarter of the diagonal flagged up to 4%); the PUMA's diagonal is at most
3 m, so a query 2 m from every training position is flagged."""
KEEP_APART = 0.02
"""On-line, a position this close to a kept one (as a fraction of the diagonal) hardly changes the
distance to the nearest: it is not kept, so what is kept stays bounded however long the robot learns."""
# Stored positions a query is first compared with, before the tree is asked: the nearest of them
# is never nearer than the nearest of all, so one within the limit settles the question exactly,
# in 2 us against 12 us for the tree (nearly every query in a workspace has one).
_LANDMARKS = 32


def _frozen(array: NDArray[np.float64]) -> NDArray[np.float64]:
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class TrainingRange:
    """The box of the training joints and the training positions; which queries lie outside them.

    Build one with :meth:`of`; :meth:`extended` adds on-line data.

    Parameters
    ----------
    joint_low, joint_high : ndarray, shape (6,), rad
        The box of the training joints (read-only).
    positions : scipy.spatial.cKDTree
        The training positions (3-D, m) kept: all of a fit's, then those of on-line data that are
        not within :data:`KEEP_APART` of the diagonal of a kept one.

    Attributes
    ----------
    limit : float, m
        :data:`OUTSIDE_DISTANCE` times the diagonal: a position farther than this from every
        training position is ``outside``.
    """

    joint_low: NDArray[np.float64]
    joint_high: NDArray[np.float64]
    positions: cKDTree
    limit: float = field(init=False)
    _landmarks: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        data = self.positions.data
        object.__setattr__(self, "limit", OUTSIDE_DISTANCE * self.diagonal)
        object.__setattr__(self, "_landmarks", data[:: max(1, len(data) // _LANDMARKS)])

    @classmethod
    def of(cls, joints: NDArray[np.float64], positions: NDArray[np.float64]) -> TrainingRange:
        """The range of a fit's training data.

        Parameters
        ----------
        joints : ndarray, shape (n, 6), rad
            The training joints.
        positions : ndarray, shape (m, 3), m
            The training positions the queries are judged against.

        Returns
        -------
        TrainingRange
        """
        return cls(_frozen(joints.min(axis=0)), _frozen(joints.max(axis=0)), cKDTree(positions))

    def extended(self, joints: NDArray[np.float64], positions: NDArray[np.float64]) -> TrainingRange:
        """This range and on-line data, the positions near kept ones left out.

        Parameters
        ----------
        joints : ndarray, shape (n, 6), rad
            New training joints: the box grows to hold them.
        positions : ndarray, shape (m, 3), m
            New training positions: kept where farther than :data:`KEEP_APART` times the
            diagonal from every kept one.

        Returns
        -------
        TrainingRange
            A new range; this one is unchanged.
        """
        box = np.vstack([self.joint_low, self.joint_high, joints])
        distance, _ = self.positions.query(positions)
        far = positions[distance > KEEP_APART * self.diagonal]
        tree = cKDTree(np.vstack([self.positions.data, far]))
        return TrainingRange(_frozen(box.min(axis=0)), _frozen(box.max(axis=0)), tree)

    @property
    def diagonal(self) -> float:
        """The diagonal (m) of the training positions' extent."""
        return float(np.linalg.norm(np.ptp(self.positions.data, axis=0)))

    def outside(self, positions: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each position lies farther from every training position than :attr:`limit`.

        Parameters
        ----------
        positions : ndarray, shape (n, 3), m

        Returns
        -------
        ndarray of bool, shape (n,)
        """
        if len(positions) == 1:
            # Squared distances, and a margin of 1e-9 for their rounding: only a clear case is settled here.
            nearest = float(np.min(np.sum((self._landmarks - positions) ** 2, axis=1)))
            if nearest < (1.0 - 1e-9) * self.limit**2:
                return np.zeros(1, dtype=bool)
        distance, _ = self.positions.query(positions)
        return distance > self.limit

    def clip(self, joints: NDArray[np.float64], outside: NDArray[np.bool_], part: slice) -> NDArray[np.float64]:
        """``joints`` clipped to the box in the rows ``outside``; ``joints`` itself where none is.

        Parameters
        ----------
        joints : ndarray, shape (n, k), rad
            Answers, the box's columns ``part`` (k of the six joints).
        outside : ndarray of bool, shape (n,)
            The rows to clip.
        part : slice
            Which joints the columns of ``joints`` are.

        Returns
        -------
        ndarray, shape (n, k), rad
        """
        if not outside.any():
            return joints
        return np.where(outside[:, None], np.clip(joints, self.joint_low[part], self.joint_high[part]), joints)
