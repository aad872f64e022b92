"""Rigid transforms (4, 4) for the tracker's registration: built, inverted, applied, fitted to points, averaged."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["apply", "kabsch", "mean_transform", "rigid"]


def rigid(rotvec: NDArray, translation: NDArray) -> NDArray[np.float64]:
    """The rigid transform (4, 4) of a rotation vector (3,) rad and a translation (3,) m."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.array(rotvec, dtype=np.float64)).as_matrix()
    T[:3, 3] = translation
    return T


def apply(T: NDArray, x: NDArray) -> NDArray[np.float64]:
    """Points x (..., 3) mapped by the rigid transform T (4, 4)."""
    return x @ T[:3, :3].T + T[:3, 3]


def kabsch(source: NDArray, target: NDArray) -> NDArray[np.float64]:
    """The rigid transform (4, 4) taking points source (m, 3) onto target (m, 3) in least squares."""
    a, b = source.mean(axis=0), target.mean(axis=0)
    U, _, Vt = np.linalg.svd((source - a).T @ (target - b))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, b - R @ a
    return T


def mean_transform(T: NDArray) -> NDArray[np.float64]:
    """The rigid transform nearest the mean of transforms (n, 4, 4): mean translation, projected mean rotation."""
    U, _, Vt = np.linalg.svd(T[:, :3, :3].mean(axis=0))
    out = np.eye(4)
    out[:3, :3] = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    out[:3, 3] = T[:, :3, 3].mean(axis=0)
    return out
