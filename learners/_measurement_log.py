"""The measurement log: joint readings with what a tracker saw of the tool, in SI units.

The value read, checked and fitted by :mod:`learners.measurements` and
:mod:`learners.registration`: per configuration the six joint readings and either one to three
points on the tool or the tool's full pose, in the tracker's frame; and :func:`triad_frames`,
the tool frames of marker triads.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.closed_form import homogeneous

__all__ = ["MeasurementLog", "triad_frames"]


@dataclass(frozen=True, eq=False)
class MeasurementLog:
    """Joint readings and tracker measurements of the tool, in SI units, one row per configuration.

    Exactly one of ``points`` and ``positions``/``rotations`` is given.

    Parameters
    ----------
    joints : ndarray, shape (n, 6), rad
        The joint readings (commanded angles as the controller reports them).
    points : ndarray, shape (n, K, 3), m, optional
        K = 1 to 3 points fixed on the tool (reflectors), in the tracker's frame.
    positions : ndarray, shape (n, 3), m, optional
        The tool frame's origin in the tracker's frame (full-pose logs).
    rotations : ndarray, shape (n, 3, 3), optional
        The tool frame's orientation in the tracker's frame (full-pose logs).
    rows : ndarray of int, shape (n,), optional
        Each configuration's row in its file (1-based data rows), for messages; ``1 .. n`` by default.
    source : str
        Where the log comes from (a file name), quoted in messages.
    """

    joints: NDArray[np.float64]
    points: NDArray[np.float64] | None = None
    positions: NDArray[np.float64] | None = None
    rotations: NDArray[np.float64] | None = None
    rows: NDArray[np.intp] | None = None
    source: str = field(default="log")

    def __post_init__(self) -> None:
        joints = np.asarray(self.joints, dtype=np.float64)
        if joints.ndim != 2 or joints.shape[1] != 6:
            raise ValueError(f"{self.source}: joints must have shape (n, 6) in rad, got {joints.shape}")
        n = len(joints)
        if (self.points is None) == (self.positions is None):
            raise ValueError(f"{self.source}: give either points (n, K, 3) or positions (n, 3) with rotations")
        if self.points is not None:
            points = np.asarray(self.points, dtype=np.float64)
            if points.ndim != 3 or points.shape[0] != n or points.shape[2] != 3 or not 1 <= points.shape[1] <= 3:
                raise ValueError(f"{self.source}: points must have shape ({n}, K, 3) with K 1 to 3, got {points.shape}")
            object.__setattr__(self, "points", points)
            if self.rotations is not None:
                raise ValueError(f"{self.source}: rotations go with positions, not with points")
        else:
            positions = np.asarray(self.positions, dtype=np.float64)
            if self.rotations is None:
                raise ValueError(f"{self.source}: a full-pose log needs rotations (n, 3, 3) with its positions")
            rotations = np.asarray(self.rotations, dtype=np.float64)
            if positions.shape != (n, 3) or rotations.shape != (n, 3, 3):
                raise ValueError(
                    f"{self.source}: positions must have shape ({n}, 3) and rotations ({n}, 3, 3), got "
                    f"{positions.shape} and {rotations.shape}"
                )
            object.__setattr__(self, "positions", positions)
            object.__setattr__(self, "rotations", rotations)
        rows = np.arange(1, n + 1) if self.rows is None else np.asarray(self.rows, dtype=np.intp)
        if rows.shape != (n,):
            raise ValueError(f"{self.source}: rows must have shape ({n},), got {rows.shape}")
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "rows", rows)

    def __len__(self) -> int:
        return len(self.joints)

    @property
    def kind(self) -> str:
        """``"points"`` or ``"pose"``."""
        return "points" if self.points is not None else "pose"

    @property
    def n_points(self) -> int:
        """Points measured per configuration (0 for a full-pose log)."""
        return 0 if self.points is None else self.points.shape[1]

    def subset(self, index: ArrayLike) -> MeasurementLog:
        """The configurations ``index`` (integer indices or a boolean mask) as a new log."""
        index = np.asarray(index)
        return MeasurementLog(
            self.joints[index],
            points=None if self.points is None else self.points[index],
            positions=None if self.positions is None else self.positions[index],
            rotations=None if self.rotations is None else self.rotations[index],
            rows=self.rows[index],
            source=self.source,
        )

    def as_poses(self) -> MeasurementLog:
        """This log as full poses: itself, or the frames of its marker triad (:func:`triad_frames`)."""
        if self.kind == "pose":
            return self
        if self.n_points != 3:
            raise ValueError(f"{self.source}: a tool pose needs three points per configuration, got {self.n_points}")
        T = triad_frames(self.points)
        return MeasurementLog(
            self.joints, positions=T[:, :3, 3], rotations=T[:, :3, :3], rows=self.rows, source=self.source
        )

    def measurements(self) -> NDArray[np.float64]:
        """Every measured coordinate per row, (n, 3K) for points or (n, 12) for poses (position, rotation row-major)."""
        if self.points is not None:
            return self.points.reshape(len(self), -1)
        return np.hstack([self.positions, self.rotations.reshape(-1, 9)])


def triad_frames(points: ArrayLike) -> NDArray[np.float64]:
    """The frames (n, 4, 4) m of marker triads (n, 3, 3) m: a tool pose from three points on the tool.

    Origin at the triad's centroid, x from point 1 to point 2, z normal to the triad's plane (along
    ``(p2 - p1) x (p3 - p1)``), y completing the right-handed frame.
    """
    p = np.asarray(points, dtype=np.float64)
    x = p[:, 1] - p[:, 0]
    z = np.cross(x, p[:, 2] - p[:, 0])
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    return homogeneous(p.mean(axis=1), np.stack([x, np.cross(z, x), z], axis=-1))
