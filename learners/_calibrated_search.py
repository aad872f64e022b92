"""``CalibratedIK``'s multi-start search by numpy, and the constants its compiled twin shares.

:func:`multi_start_answers` is what ``CalibratedIK.predict`` runs for the queries its hint leaves
unsolved where the compiled kernel does not apply (``learners._calibrated_fast``) or hands a row back.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from learners._calibrated_model import beyond_reach, bounded_refinement, closed_form_starts
from learners._search import multi_start_search

__all__ = ["APART", "INSET", "MARGIN", "SOLVED", "multi_start_answers"]

# An IK answer whose residual (m: position, and length_scale times the rotation matrix) is below
# this is exact: float64 rounding over a 2 m arm leaves 1e-15.
SOLVED = 1e-10
# An answer counts as on the training data's branch inside their joint box widened by this fraction
# of its width on each side: a dozen random samples fall short of their workspace's edges.
MARGIN = 0.25
# Starts beyond a joint limit are moved inside it by this fraction of the joint's range.
INSET = 0.01
# Training samples whose joints lie this far apart (rad, Euclidean over the six) start separate
# searches: closer ones fall in the same basin.
APART = 0.3


def multi_start_answers(ik: Any, targets: NDArray, X: NDArray, low: NDArray, high: NDArray, inset: NDArray) -> NDArray:
    """``CalibratedIK``'s answers (n, 6) rad for features ``targets`` (n, 12) of poses X (n, 12), without a hint.

    The project's multi-start search (``learners._search``) from the closed form's solutions,
    then the training samples: an answer solves a query when it reaches the pose and lies in
    the training box widened by :data:`MARGIN`; failing that, one that reaches the pose beats
    one that does not, among those that do the one least beyond the box wins, and among the
    others the lower residual.
    """
    joints = ik._joints
    width = ik.joint_high_ - ik.joint_low_
    box_low, box_high = ik.joint_low_ - MARGIN * width, ik.joint_high_ + MARGIN * width

    def apart(a: NDArray, b: NDArray) -> NDArray[np.bool_]:
        return np.linalg.norm(joints[a] - joints[b], axis=1) >= APART

    def beyond_box(s: NDArray, cost: NDArray) -> NDArray[np.float64]:
        # Reaching the pose comes first (an answer that does not is never preferred), then the box.
        beyond = np.sum(np.maximum(box_low - s, 0.0) + np.maximum(s - box_high, 0.0), axis=1)
        return np.where(np.sqrt(cost) <= SOLVED, beyond, np.inf)

    first, usable = np.zeros((len(X), 0, 6)), np.zeros((len(X), 0), dtype=bool)
    if ik.closed_form_ is not None:
        model = (ik.closed_form_, ik.nominal, ik.calibrated_geometry_)
        first, usable = closed_form_starts(*model, ik.training_range_, ik._joint_tree, X, low, high, inset)
    starts = np.clip(joints, low + inset, high - inset)

    def search(rows: NDArray, n_starts: int, k: int | None) -> tuple[NDArray, NDArray]:
        settings = {"apart": apart, "good_enough": SOLVED, "penalty": beyond_box, **ik._lm()}
        hints = {"first": first[rows, :k], "first_usable": usable[rows, :k]} if first.shape[1] else {}
        return multi_start_search(
            ik._forward, targets[rows], ik._tree, starts, low, high, n_starts=n_starts, **settings, **hints
        )

    # A position beyond the model's reach sphere: no start reaches it, so its answer is the best of
    # the first closed-form start and the nearest sample's, unrefined (the full search took 1 s).
    far = beyond_reach(ik.calibrated_geometry_, X[:, :3])
    best, cost = np.empty((len(X), 6)), np.zeros(len(X))
    if far.any():
        best[far] = search(far, 1, 1)[0]
    if (~far).any():
        best[~far], cost[~far] = search(~far, int(ik.n_starts), None)
    # The batched search only clips its steps at the joint limits, which can stall it on one.
    return bounded_refinement(ik._forward, targets, best, cost, low, high, solved=SOLVED)
