"""A fitted calibration's errors on held-out measurements: position and, where a tool frame exists, orientation."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ik_env import geodesic_angle
from learners._measurement_log import MeasurementLog, triad_frames

__all__ = ["held_out_errors"]


def held_out_errors(model: Any, log: MeasurementLog, target: str) -> dict[str, NDArray[np.float64]]:
    """A fitted model's errors on ``log``: position (n,) m and, where a tool frame exists, orientation (n,) rad.

    ``target="points"``: the mean over the points of their position errors, and for three points
    the angle between the measured and predicted triad frames; ``"pose"``: the tool frame's origin
    and orientation errors (for a log of points, of their triad frames).
    """
    if target == "points":
        predicted = model.predict_points(log.joints)
        errors = {"position": np.linalg.norm(predicted - log.points, axis=2).mean(axis=1)}
        if log.n_points == 3:
            errors["orientation"] = geodesic_angle(triad_frames(predicted)[:, :3, :3], log.as_poses().rotations)
        return errors
    poses = log.as_poses()
    predicted = model.predict_pose(poses.joints)
    return {
        "position": np.linalg.norm(predicted[:, :3, 3] - poses.positions, axis=1),
        "orientation": geodesic_angle(predicted[:, :3, :3], poses.rotations),
    }
