"""``SimulatedRobot.move`` of one row of joints, as a control loop calls it: validated once, nothing spare.

The general path of ``move`` validates a batch with numpy (``as_joints``, a bounds test over the
array), splits it at scheduled perturbations and adds the non-geometric errors; for one (6,)
float64 row on a robot with none of those to do, most of its cost is that bookkeeping. Here the
bounds are tested on Python floats and the arithmetic is ``move``'s own (the same numbers, bit for
bit), so that one movement costs little more than PyBullet's reset and read.
"""

from __future__ import annotations

from operator import add, le
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ik_env.kinematics import Pose

__all__ = ["NOTHING_CARRIED", "move_one"]

NOTHING_CARRIED = np.zeros(1)
"""``last_payloads`` after a one-row move that carried nothing: shared, so read-only (no allocation per move)."""
NOTHING_CARRIED.flags.writeable = False


def move_one(robot: Any, joints: NDArray[np.float64], rng: np.random.Generator) -> Pose | None:
    """``robot.move(joints, rng)`` for one row (6,) float64 rad, or None for ``move``'s general path.

    Parameters
    ----------
    robot : SimulatedRobot
    joints : ndarray, shape (6,), float64, rad
        Commanded joints.
    rng : numpy.random.Generator
        Source of sensor noise.

    Returns
    -------
    Pose or None
        The observed pose (1, ...), counted; None (nothing done) where a joint is outside the
        limits or not finite (``move`` raises there), a scheduled perturbation falls due at this
        movement, or the robot has non-geometric errors or thermal growth.
    """
    values, cached = joints.tolist(), robot.__dict__.get("_one_move_lists")
    if cached is None or cached[0] is not robot.nominal_geometry or cached[1] is not robot.geometry:
        bounds = robot.nominal_geometry.joint_limits
        cached = robot._one_move_lists = (
            robot.nominal_geometry,
            robot.geometry,
            bounds[:, 0].tolist(),
            bounds[:, 1].tolist(),
            robot.geometry.theta_offset.tolist(),
        )
    _, geometry, low, high, offsets = cached
    if not (all(map(le, low, values)) and all(map(le, values, high))):  # False for NaN too
        return None
    if not robot._geometric_only or robot._thermal:
        return None
    schedule, upcoming = robot.schedule, robot._next_scheduled
    if upcoming < len(schedule) and schedule[upcoming][0] <= robot.movements + 1:  # due before or after it
        return None
    # The true joints summed on floats, as ``joints + theta_offset`` sums them; one row of read's buffer.
    row = np.array(robot._arm.read_one(list(map(add, values, offsets))))
    position, rotation, cross = row[None, :3], row[3:12].reshape(1, 3, 3), row[None, 12:]
    if not robot._no_tool:
        position = position + rotation @ geometry.tool_translation
        rotation = rotation @ robot._tool_rotation
    robot.movements += 1
    robot.joints = joints.copy()
    if robot.position_noise or robot.orientation_noise:
        pose = robot._observe(position, rotation, cross, rng)
    else:  # _observe's noise-free Pose, without the call
        pose = Pose(position, rotation, cross if robot.cross_point_sensor else None)
    robot._last = (pose, 0)
    return pose
