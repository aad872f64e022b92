"""The inverse of a product model ``T = A(theta) B(nu)``: pairs of stored halves, then Levenberg-Marquardt.

A query T* is reached by the pair (theta_i, nu_j) whose ``A_i B_j`` is nearest to it. For each
candidate arm half A_i, the wrist half it needs is ``A_i^-1 T*``; a k-d tree over the candidate
wrist halves finds the nearest one. Since A_i is a rigid transform (to the learning error), the
distance between ``A_i^-1 T*`` and B_j is the distance between T* and ``A_i B_j``: n_arm tree
queries search all n_arm x n_wrist pairs, which is how a decomposition multiplies the poses that
its movements cover. The pair is the answer of a regressor that only interpolates (a
nearest-neighbour table); a differentiable model refines it, and any other start, by damped
Gauss-Newton steps on the six joints (:func:`levenberg_marquardt`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from decomposition.self_check import ORIENTATION_LENGTH

__all__ = ["WEIGHTS", "PairSearch", "StoredStarts", "levenberg_marquardt", "pose_features"]

WEIGHTS = np.array([ORIENTATION_LENGTH] * 3 + [1.0])
"""Weights of the rotation's three columns and the position (m) in every pose distance here."""

_BATCH = 64  # queries searched at once: their candidate wrist halves are (batch, n_arm, 12) floats
_ITERATIONS = 60
_SETTLED = 1e-26  # m^2: a weighted squared misfit below this is rounding
_DAMPING = 1e-6  # initial damping, relative to the mean diagonal of J^T J


def pose_features(T: NDArray[np.float64], weights: NDArray[np.float64] = WEIGHTS) -> NDArray[np.float64]:
    """Transforms (..., 4, 4) or blocks (..., 3, 4) as 12-vectors (..., 12), columns weighted, for distances."""
    return (T[..., :3, :4] * weights).reshape(*T.shape[:-2], 12)


class PairSearch:
    """The nearest pair (arm half, wrist half) to each query, over candidate halves.

    Parameters
    ----------
    arm : ndarray, shape (n_arm, 4, 4)
        Candidate arm halves A_i.
    wrist : ndarray, shape (n_wrist, 4, 4)
        Candidate wrist halves B_j.
    weights : ndarray, shape (4,)
        Weights of the rotation's three columns and of the position in the distance (``WEIGHTS``:
        0.01 rad as 1 mm); any weights with equal rotation columns keep the distance rigid-invariant.
    """

    def __init__(
        self, arm: NDArray[np.float64], wrist: NDArray[np.float64], weights: NDArray[np.float64] = WEIGHTS
    ) -> None:
        self.arm_inverse = np.linalg.inv(arm)
        self.weights = weights
        self.tree = cKDTree(pose_features(wrist, weights))

    def nearest(self, targets: NDArray[np.float64], k: int = 1) -> tuple[NDArray[np.int_], NDArray[np.int_]]:
        """The indices (n, k) of the arm and wrist halves of the k best pairs (distinct arm halves) per target.

        Parameters
        ----------
        targets : ndarray, shape (n, 4, 4)
            Query poses.
        k : int
            Pairs per query, best first; at most the number of arm halves.

        Returns
        -------
        arm, wrist : ndarray of int, shape (n, k)
        """
        k = min(k, len(self.arm_inverse))
        arm_index, wrist_index = np.empty((len(targets), k), int), np.empty((len(targets), k), int)
        for start in range(0, len(targets), _BATCH):
            batch = targets[start : start + _BATCH]
            needed = self.arm_inverse[None] @ batch[:, None]  # (b, n_arm, 4, 4): A_i^-1 T*
            distance, nearest = self.tree.query(pose_features(needed, self.weights))
            best = np.argsort(distance, axis=1)[:, :k]
            arm_index[start : start + _BATCH] = best
            wrist_index[start : start + _BATCH] = np.take_along_axis(nearest, best, axis=1)
        return arm_index, wrist_index


def _newest_distinct(rows: NDArray[np.float64], k: int) -> NDArray[np.float64]:
    """The k newest distinct rows (m, 3), newest first, of rows stored oldest first (n, 3)."""
    newest_first = rows[::-1]
    _, first = np.unique(newest_first, axis=0, return_index=True)
    return newest_first[np.sort(first)[:k]]


class StoredStarts:
    """Search starts from stored movements, built once per fit rather than at every query.

    Parameters
    ----------
    arm_at, wrist_at : callable
        The fitted model's halves: joints (m, 3) rad -> transforms (m, 4, 4).
    joints : ndarray, shape (n, 6), rad
        The stored movements, oldest first.
    poses : ndarray, shape (n, 3, 4)
        Their measured poses, blocks [R | p].
    candidates : int
        The newest distinct halves of each kind the pair search starts from (on-line, the
        newest describe the arm as it is now).
    """

    def __init__(
        self,
        arm_at: Callable[[NDArray[np.float64]], NDArray[np.float64]],
        wrist_at: Callable[[NDArray[np.float64]], NDArray[np.float64]],
        joints: NDArray[np.float64],
        poses: NDArray[np.float64],
        candidates: int,
    ) -> None:
        self.theta, self.nu = _newest_distinct(joints[:, :3], candidates), _newest_distinct(joints[:, 3:], candidates)
        self.pairs = PairSearch(arm_at(self.theta), wrist_at(self.nu))
        self.joints = joints
        self.tree = cKDTree(pose_features(poses))

    def starts(self, targets: NDArray[np.float64], k: int) -> NDArray[np.float64]:
        """Starts (n, k' + 2, 6) rad for targets (n, 4, 4): the k best stored pairs, then the two nearest movements.

        On a noisy fit the pairs' searches can end on far branches; the stored movements nearest
        each query are the fallback.
        """
        arm, wrist = self.pairs.nearest(targets, k=k)
        paired = np.concatenate([self.theta[arm], self.nu[wrist]], axis=2)
        _, nearest = self.tree.query(pose_features(targets), k=min(2, len(self.joints)))
        return np.concatenate([paired, self.joints[np.reshape(nearest, (len(targets), -1))]], axis=1)


def levenberg_marquardt(
    pose_and_jacobian: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    starts: NDArray[np.float64],
    targets: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Joints minimising the weighted pose misfit to each target, from each start, all at once.

    Parameters
    ----------
    pose_and_jacobian : callable
        Joints (m, 6) rad -> blocks [R | p] (m, 3, 4) and their derivatives (m, 3, 4, 6).
    starts : ndarray, shape (m, 6), rad
    targets : ndarray, shape (m, 3, 4)
        The pose each start searches for.

    Returns
    -------
    joints : ndarray, shape (m, 6), rad
    cost : ndarray, shape (m,), m^2
        The weighted squared misfit left (``WEIGHTS``).
    """
    q = starts.copy()
    pose, jacobian = pose_and_jacobian(q)
    residual = ((pose - targets) * WEIGHTS).reshape(len(q), 12)
    cost = np.sum(residual**2, axis=1)
    J = (jacobian * WEIGHTS[None, None, :, None]).reshape(len(q), 12, 6)
    damping = np.full(len(q), _DAMPING)
    active = cost > _SETTLED
    for _ in range(_ITERATIONS):
        if not active.any():
            break
        rows = np.flatnonzero(active)
        normal = np.swapaxes(J[rows], 1, 2) @ J[rows]
        scale = np.mean(np.diagonal(normal, axis1=1, axis2=2), axis=1)
        normal = normal + (damping[rows] * np.maximum(scale, 1e-30))[:, None, None] * np.eye(6)
        gradient = np.einsum("nei,ne->ni", J[rows], residual[rows])
        step = -np.linalg.solve(normal, gradient[..., None])[..., 0]
        trial = q[rows] + step
        trial_pose, trial_jacobian = pose_and_jacobian(trial)
        trial_residual = ((trial_pose - targets[rows]) * WEIGHTS).reshape(len(rows), 12)
        trial_cost = np.sum(trial_residual**2, axis=1)
        better = trial_cost < cost[rows]
        taken = rows[better]
        q[taken], cost[taken], residual[taken] = trial[better], trial_cost[better], trial_residual[better]
        J[taken] = (trial_jacobian[better] * WEIGHTS[None, None, :, None]).reshape(len(taken), 12, 6)
        damping[taken] = np.maximum(damping[taken] / 10.0, 1e-12)
        damping[rows[~better]] *= 10.0
        small = np.max(np.abs(step), axis=1) < 1e-15
        active[rows] = (cost[rows] > _SETTLED) & ~small & (damping[rows] < 1e8)
    return q, cost
