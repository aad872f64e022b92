"""The true pose of one row of joints, as the env's reset draws a target each episode.

``SimulatedRobot.true_pose(q).to_array()[0]`` for one row goes through the batch machinery: joint
checks twice, the seven frames, the wrist centre, a ``Pose`` and its pose array. The reset needs
the pose array alone. Here the same frames (:meth:`ik_env.chain.JointChain.frames`, the same BLAS
products) give it without the rest, bit for bit; with no tool, the tool's products (by the identity
and by zero) are skipped, which changes no value.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["one_true_pose"]

# The last robot state asked about: (perturbation, geometry, geometric only, no tool). Both are
# replaced, never changed, when the robot is perturbed; a race between threads only recomputes it.
_last_state: tuple[object, object, bool, bool] = (None, None, False, False)


def one_true_pose(robot: Any, joints: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """``robot.true_pose(joints).to_array()[0]`` for one row, or None where that needs the general path.

    Parameters
    ----------
    robot : SimulatedRobot
        Its current geometry and perturbation; None is returned unless the perturbation is
        geometric only (no periodic errors, compliance or thermal growth, whose true joints need
        the batch's machinery).
    joints : ndarray, shape (1, 6), float64, rad
        Commanded joints, inside the joint limits.

    Returns
    -------
    ndarray, shape (12,) or None
        Position (m), then the rotation row-major.
    """
    global _last_state
    if type(joints) is not np.ndarray or joints.shape != (1, 6):
        return None
    perturbation, geometry = robot.perturbation, robot.geometry
    state = _last_state
    if state[0] is not perturbation or state[1] is not geometry:
        no_tool = not np.any(geometry.tool_translation) and not np.any(geometry.tool_rotation)
        state = _last_state = (perturbation, geometry, perturbation.is_geometric, no_tool)
    if not state[2]:
        return None
    flange = geometry.chain.frames(joints + geometry.theta_offset)[:, 6]
    if state[3]:
        return np.concatenate((flange[0, :3, 3], flange[0, :3, :3].reshape(9)))
    rotation = flange[:, :3, :3]
    position = flange[:, :3, 3] + rotation @ geometry.tool_translation  # forward_kinematics' own products
    return np.concatenate((position[0], (rotation @ geometry.tool_rotation_matrix)[0].reshape(9)))
