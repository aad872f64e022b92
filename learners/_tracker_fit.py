"""The maths of :class:`learners.registration.TrackerCalibration`: registration on the nominal arm, then identification.

:func:`register` estimates the tracker-from-base transform and the measured points (or tool) in
the tool frame on the nominal arm; :func:`identify` then fits the identifiable geometric errors
of the error model (:mod:`learners._error_model`) jointly with the points. :func:`check_count`
refuses a log of too few poses for the parameters asked, before anything is fitted.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from ik_env.closed_form import homogeneous, invert
from learners._error_model import ErrorModel, hat, identifiable, residuals
from learners._measurement_log import MeasurementLog
from learners._rigid import apply, kabsch, mean_transform, rigid

__all__ = ["check_count", "identify", "register", "stacked"]

# A point-frame column of the error model whose part outside the flange points' span is below this
# fraction of its norm is one of them (the tool's error, against the points' own positions).
_REDUNDANT = 1e-8
_ALTERNATIONS = 10


def check_count(log: MeasurementLog, parameters: int, what: str, equations_per_parameter: float) -> None:
    """``ValueError`` when ``log`` has fewer measured coordinates than ``equations_per_parameter`` per parameter."""
    per_pose = 3 * log.n_points if log.kind == "points" else 6
    needed = int(np.ceil(equations_per_parameter * parameters / per_pose))
    if len(log) < needed:
        raise ValueError(
            f"{log.source}: too few poses: {len(log)} poses give {per_pose * len(log)} measured coordinates for "
            f"{parameters} parameters ({what}); at least {needed} poses are needed "
            f"({equations_per_parameter:g} coordinates per parameter)"
        )


def register(model: ErrorModel, log: MeasurementLog, length_scale: float) -> tuple[NDArray, NDArray]:
    """Tracker-from-base (4, 4) and the points (K, 3) or tool (4, 4) in the tool frame, on the nominal arm."""
    P, R, _ = model.pose_jacobian(np.zeros(48), log.joints)
    if log.kind == "points":
        m = log.points
        G = kabsch(P, m.mean(axis=1))
        for _ in range(_ALTERNATIONS):
            u = np.einsum("nji,nkj->ki", R, apply(invert(G), m) - P[:, None]) / len(P)
            G = kabsch((P[:, None] + np.einsum("nij,kj->nki", R, u)).reshape(-1, 3), m.reshape(-1, 3))

        def stack(z: NDArray) -> NDArray:
            points = P[:, None] + np.einsum("nij,kj->nki", R, z[6:].reshape(-1, 3))
            return (apply(rigid(z[:3], z[3:6]), points) - m).ravel()

        start = np.concatenate([Rotation.from_matrix(G[:3, :3]).as_rotvec(), G[:3, 3], u.ravel()])
        z = least_squares(stack, start, method="lm", x_scale="jac").x
        return rigid(z[:3], z[3:6]), z[6:].reshape(-1, 3)
    F, T = homogeneous(P, R), homogeneous(log.positions, log.rotations)
    G = kabsch(P, log.positions)
    for _ in range(_ALTERNATIONS):
        X = mean_transform(invert(F) @ invert(G) @ T)
        G = mean_transform(T @ invert(X) @ invert(F))
    L = float(length_scale)

    def pose(z: NDArray) -> NDArray:
        M = rigid(z[:3], z[3:6]) @ F @ rigid(z[6:9], z[9:12])
        phi = Rotation.from_matrix(T[:, :3, :3] @ np.swapaxes(M[:, :3, :3], 1, 2)).as_rotvec()
        return np.hstack([T[:, :3, 3] - M[:, :3, 3], L * phi]).ravel()

    def vector(A: NDArray) -> NDArray:
        return np.concatenate([Rotation.from_matrix(A[:3, :3]).as_rotvec(), A[:3, 3]])

    z = least_squares(pose, np.concatenate([vector(G), vector(X)]), method="lm", x_scale="jac").x
    return rigid(z[:3], z[3:6]), rigid(z[6:9], z[9:12])


def stacked(
    model: ErrorModel, p: NDArray, local: NDArray, log: MeasurementLog, G: NDArray, length_scale: float
) -> tuple[NDArray, NDArray]:
    """Residuals and their Jacobian in the base frame over the 48 errors (then the points' 3K coordinates)."""
    q = log.joints
    if log.kind == "pose":
        back = invert(G)
        X = np.hstack([apply(back, log.positions), (back[:3, :3] @ log.rotations).reshape(-1, 9)])
        return residuals(model, p, X, q, float(length_scale))
    P, R, J = model.pose_jacobian(p, q)
    n, K = len(q), len(local)
    lever = np.einsum("nij,kj->nki", R, local)
    residual = apply(invert(G), log.points) - (P[:, None] + lever)
    Jp = J[:, None, :3, :] - hat(lever) @ J[:, None, 3:, :]  # (n, K, 3, 48)
    Ju = np.zeros((n, K, 3, 3 * K))
    for k in range(K):
        Ju[:, k, :, 3 * k : 3 * k + 3] = R
    return residual.ravel(), -np.concatenate([Jp, Ju], axis=3).reshape(n * K * 3, 48 + 3 * K)


def identify(
    model: ErrorModel,
    log: MeasurementLog,
    G: NDArray,
    local: NDArray,
    *,
    length_scale: float,
    rcond: float,
    equations_per_parameter: float,
) -> tuple[NDArray, NDArray, NDArray]:
    """The geometric errors (48,), the refined points or tool, and the indices of the errors estimated."""
    points = log.kind == "points"
    u0 = local if points else np.zeros((0, 3))
    _, J0 = stacked(model, np.zeros(48), u0, log, G, length_scale)
    Jg = J0[:, :48]
    norms = np.linalg.norm(Jg, axis=0)
    if points:  # what the points' own coordinates cannot explain
        Q, _ = np.linalg.qr(J0[:, 48:])
        Jg = Jg - Q @ (Q.T @ Jg)
    remaining = np.linalg.norm(Jg, axis=0)
    dead = remaining <= _REDUNDANT * np.maximum(norms, np.finfo(float).tiny)
    Jg = np.where(dead, 0.0, Jg)
    kept, _ = identifiable(Jg / np.where(dead, 1.0, remaining), float(rcond))
    kept = kept[~dead[kept]]
    extra = 3 * len(u0)
    what = f"{len(kept)} identifiable geometric errors and the registration"
    check_count(log, len(kept) + extra, what, equations_per_parameter)
    scale = np.concatenate([np.where(norms[kept] > 0, norms[kept], 1.0), np.ones(extra)])

    def unpack(z: NDArray) -> tuple[NDArray, NDArray]:
        p = np.zeros(48)
        x = z / scale
        p[kept] = x[: len(kept)]
        return p, x[len(kept) :].reshape(-1, 3)

    columns = np.concatenate([kept, 48 + np.arange(extra)])
    start = np.concatenate([np.zeros(len(kept)), u0.ravel()]) * scale
    solution = least_squares(
        lambda z: stacked(model, *unpack(z), log, G, length_scale)[0],
        start,
        jac=lambda z: stacked(model, *unpack(z), log, G, length_scale)[1][:, columns] / scale,
        method="lm",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
    )
    p, u = unpack(solution.x)
    return p, (u if points else local), kept
