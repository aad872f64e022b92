"""The fully overlapped label solver: Omega_0's labels from the agreement of neighbouring records.

In fully overlapped (on-line) learning no movement holds the arm or the wrist at its
reference, so no record carries its Omega_0 label G_i = Omega_0(theta_i). The labels are
solved for instead. They must agree with their neighbours in theta (Omega_0 is a function of
theta: G_i ~ G_k) and, through phi_0^-1, in nu (the reference orientation is a function of nu:
G_i Omega_i ~ G_j Omega_j). Each round replaces every free label by the projected sum of what
its nearest theta- and nu-neighbours imply, with the known labels held fixed: the bootstrap
point (theta_0, I) and exact labels from off-line phases. Without exact labels the set is then
re-anchored so that it interpolates to I at theta_0 (agreement alone leaves a common rotation
free, which one bootstrap point would pin only slowly). Rounds stop when the mean disagreement
in nu stops improving.

A neighbour rule labels, not the user's regressor: a memory-based regressor asked at its own
points returns its own labels, which locks the loop at the trivial fixed point Omega_0 = I.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ik_env import geodesic_angle, project_to_so3

__all__ = ["relabel"]


def relabel(
    joints: NDArray[np.float64],
    rotation: NDArray[np.float64],
    labels: NDArray[np.float64],
    *,
    free: NDArray[np.bool_],
    omega0: NDArray[np.bool_],
    nu: NDArray[np.bool_],
    anchored: bool,
    theta0: NDArray[np.float64],
    neighbours: int,
    rounds: int,
) -> tuple[NDArray[np.float64], list[float]]:
    """Solve the free Omega_0 labels of a set of records by neighbour agreement.

    Parameters
    ----------
    joints : ndarray, shape (n, 6), rad
        The records' joints: theta (the first three), nu (the last three).
    rotation : ndarray, shape (n, 3, 3)
        Their observed orientations Omega_i.
    labels : ndarray, shape (n, 3, 3)
        Current labels G_i; those not ``free`` are kept.
    free : ndarray of bool, shape (n,)
        The labels to solve for.
    omega0, nu : ndarray of bool, shape (n,)
        Records that teach Omega_0 (the pool of theta-neighbours) and phi_0 (of nu-neighbours).
    anchored : bool
        Whether some Omega_0 record has an exact label; if not, every round re-anchors the set
        at theta_0.
    theta0 : ndarray, shape (3,), rad
        The reference arm configuration, where Omega_0 = I.
    neighbours : int
        How many theta- and nu-neighbours each label is made to agree with.
    rounds : int
        At most this many rounds.

    Returns
    -------
    labels : ndarray, shape (n, 3, 3)
    consistency : list of float
        Mean angle (rad) between G_i Omega_i and the nu-neighbours' G_j Omega_j after each round.
    """
    theta, wrist = joints[:, :3], joints[:, 3:]
    free_rows = np.flatnonzero(free)
    labels = labels.copy()
    consistency: list[float] = []
    if not len(free_rows) or rounds < 1:
        return labels, consistency
    scale_theta, scale_nu = theta.std(axis=0) + 1e-12, wrist.std(axis=0) + 1e-12
    pool_rows = np.flatnonzero(omega0)
    pool_ids = np.concatenate([[-1], pool_rows])  # -1: the bootstrap point (theta_0, I)
    k_theta = min(neighbours + 1, len(pool_ids))
    tree = cKDTree(np.vstack([theta0[None], theta[pool_rows]]) / scale_theta)
    _, theta_nbrs = tree.query(theta[free_rows] / scale_theta, k=k_theta)
    theta_nbrs = theta_nbrs.reshape(len(free_rows), -1)
    theta_keep = (pool_ids[theta_nbrs] != free_rows[:, None])[:, :, None, None]
    nu_rows = np.flatnonzero(nu)
    _, nu_nbrs = cKDTree(wrist[nu_rows] / scale_nu).query(
        wrist[free_rows] / scale_nu, k=min(neighbours + 1, len(nu_rows))
    )
    nu_nbrs = nu_rows[nu_nbrs.reshape(len(free_rows), -1)]
    nu_keep = nu_nbrs != free_rows[:, None]
    near_theta0 = np.atleast_1d(pool_ids[tree.query(theta0 / scale_theta, k=k_theta)[1]])
    near_theta0 = near_theta0[near_theta0 >= 0]
    anchored = anchored or not len(near_theta0)
    rotation_free_T = np.swapaxes(rotation[free_rows], 1, 2)
    best = np.inf
    for _ in range(rounds):
        pool = np.concatenate([np.eye(3)[None], labels[pool_rows]])
        from_theta = (pool[theta_nbrs] * theta_keep).sum(axis=1)
        references = labels[nu_nbrs] @ rotation[nu_nbrs]
        from_nu = (references * nu_keep[:, :, None, None]).sum(axis=1) @ rotation_free_T
        labels[free_rows] = project_to_so3(from_theta + from_nu)
        if not anchored:
            gauge = project_to_so3(labels[near_theta0].sum(axis=0))[0]
            labels[free_rows] = gauge.T @ labels[free_rows]
        own = np.repeat(labels[free_rows] @ rotation[free_rows], nu_nbrs.shape[1], axis=0)
        disagreement = geodesic_angle(own, (labels[nu_nbrs] @ rotation[nu_nbrs]).reshape(-1, 3, 3))
        residual = float(disagreement[nu_keep.reshape(-1)].mean())
        consistency.append(residual)
        if residual >= best * (1.0 - 1e-4):
            break
        best = residual
    return labels, consistency
