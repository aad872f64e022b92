"""The joint solve's two least-squares systems: how their unknowns are laid out, and their rows.

The rotation system (``decomposition.joint_solve``) has three right-hand sides, one per row r of
the conditions; its unknowns x_r are C's rows 3r..3r+2 (phi_0^-1, ``3 |c|``), then A's (Omega_0,
``3 |b|``), and Omega_0(theta_0) = I is its constraint. The position system has one right-hand
side: F's three rows (tau's forward model, ``3 |f|``), then t where it is estimated.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition.linear import RIDGE, LeastSquares, LinearDesign, is_linear


def bases(prototypes: dict[str, Any], joints: NDArray[np.float64]) -> tuple[LinearDesign, LinearDesign, LinearDesign]:
    """The designs of Omega_0, phi_0^-1 and tau's forward model, preconditioned over the joints' box.

    tau's forward model takes the basis of ``tau``'s ``forward_estimator`` where that is linear,
    else Omega_0's; joints (n, 6) rad.
    """
    forward = getattr(prototypes["tau"], "forward_estimator", None)
    forward = forward if forward is not None and is_linear(forward) else prototypes["omega0"]
    low, high = joints.min(axis=0), joints.max(axis=0)
    return (
        LinearDesign(prototypes["omega0"], low[:3], high[:3]),
        LinearDesign(prototypes["phi0_inverse"], low[3:], high[3:]),
        LinearDesign(forward, low[:3], high[:3]),
    )


def systems(
    designs: tuple[LinearDesign, LinearDesign, LinearDesign],
    theta0: NDArray[np.float64],
    offset: NDArray[np.float64],
    estimate_offset: bool,
) -> tuple[LeastSquares, LeastSquares]:
    """Both systems with nothing learned: (C, A) anchored by Omega_0(theta_0) = I; (F, t), t's prior ``offset``."""
    omega0, phi0_inverse, forward = designs
    rn, rt, rf = phi0_inverse.size, omega0.size, forward.size
    anchor = np.zeros((3, 3 * (rn + rt)))
    for k in range(3):  # row k of Omega_0(theta_0) . x_r = I[r, k]
        anchor[k, 3 * rn + k * rt : 3 * rn + (k + 1) * rt] = omega0.basis(theta0[None])[0]
    rotation = LeastSquares(np.zeros((3 * (rn + rt), 3)), constraint=(anchor, np.eye(3)))
    prior = np.zeros((3 * rf + 3 * estimate_offset, 1))
    if estimate_offset:
        prior[3 * rf :, 0] = offset
    return rotation, LeastSquares(prior)


def condition_rows(
    designs: tuple[LinearDesign, LinearDesign, LinearDesign],
    joints: NDArray[np.float64],
    rotation: NDArray[np.float64],
    estimate_offset: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rows of both systems for n movements: (n, 3, rotation unknowns), (n, 3, position unknowns).

    ``designs`` are the bases of Omega_0, phi_0^-1 and tau's forward model; joints (n, 6) rad,
    rotations (n, 3, 3) the observed orientations.
    """
    omega0, phi0_inverse, forward = designs
    n = len(joints)
    bt, bn, bf = omega0.basis(joints[:, :3]), phi0_inverse.basis(joints[:, 3:]), forward.basis(joints[:, :3])
    rn, rt, rf = bn.shape[1], bt.shape[1], bf.shape[1]
    D = np.zeros((n, 3, 3 * (rn + rt)))
    P = np.zeros((n, 3, 3 * rf + 3 * estimate_offset))
    for c in range(3):
        D[:, c, c * rn : (c + 1) * rn] = -bn
        P[:, c, c * rf : (c + 1) * rf] = bf
    D[:, :, 3 * rn :] = (np.swapaxes(rotation, 1, 2)[:, :, :, None] * bt[:, None, None, :]).reshape(n, 3, 3 * rt)
    if estimate_offset:
        P[:, :, 3 * rf :] = rotation
    return D, P


def solve_given_omega0(system: LeastSquares, split: int) -> None:
    """Omega_0 suspended: its unknowns (after the first ``split``) stay, phi_0^-1's are solved given them."""
    information = system.information[:split, :split] + RIDGE * np.eye(split)
    rhs = RIDGE * system.solution[:split] - system.information[:split, split:] @ system.solution[split:]
    system.solution = np.vstack([np.linalg.solve(information, rhs), system.solution[split:]])


def rotation_coefficients(
    solution: NDArray[np.float64], rn: int, rt: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Omega_0's coefficients (9, rt) and phi_0^-1's (9, rn) from the rotation system's solution."""
    omega0 = solution[3 * rn :].reshape(3, rt, 3).transpose(2, 0, 1).reshape(9, rt)
    phi0_inverse = solution[: 3 * rn].reshape(3, rn, 3).transpose(2, 0, 1).reshape(9, rn)
    return omega0, phi0_inverse
