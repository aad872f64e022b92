"""The env's spaces and what it reports: actions, observations and step info of a robot and a task.

:class:`ik_env.ArmIKEnv` builds its spaces and its observations here from its robot and its
task; nothing here moves the robot or counts.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from ik_env.errors import MAX_THERMAL_GROWTH
from ik_env.geometry import MAX_REACH
from ik_env.kinematics import Pose
from ik_env.robot import SimulatedRobot
from ik_env.task import IKTask

__all__ = ["action_space", "observation_space", "observe", "step_info"]

# numpy's normal sampler (a ziggurat whose tail draws from 53-bit uniforms) never goes beyond 13.7
# standard deviations, so noisy positions stay within this many of the true ones.
_NOISE_REACH = 14.0


def action_space() -> spaces.Box:
    """``Box(-1, 1, (6,), float32)``: one normalised action per joint, affine onto the workspace box.

    Returns
    -------
    gymnasium.spaces.Box
        Shape (6,), float32, dimensionless (-1 is the workspace's low corner, +1 its high one).
    """
    return spaces.Box(-1.0, 1.0, shape=(6,), dtype=np.float32)


def observation_space(robot: SimulatedRobot) -> spaces.Dict:
    """The ``Dict`` of ``observation``, ``achieved_goal`` and ``desired_goal`` for ``robot``.

    Positions cannot leave the reach of the largest legal arm, grown by the largest legal thermal
    growth, plus the farthest noise draw: the space holds whatever perturbations the robot is given.

    Parameters
    ----------
    robot : SimulatedRobot
        Its joint limits (rad, as actions), position noise (m) and cross-point sensor shape the space.

    Returns
    -------
    gymnasium.spaces.Dict
        float32 boxes: ``observation`` (18,) or (21,) with the cross-point sensor (joints as
        actions, pose, cross-point), the goals (12,) (position in m, rotation row-major).
    """
    bound = np.ceil((1.0 + MAX_THERMAL_GROWTH) * MAX_REACH + _NOISE_REACH * robot.position_noise)
    limits = robot.nominal_geometry.joint_limits
    joint_low = np.floor(robot.workspace.to_action(limits[:, 0]))
    joint_high = np.ceil(robot.workspace.to_action(limits[:, 1]))
    pose_high = np.concatenate([np.full(3, bound), np.ones(9)])
    cross_high = [np.full(3, bound)] if robot.cross_point_sensor else []
    obs_low = np.concatenate([joint_low, -pose_high, *(-c for c in cross_high)])
    obs_high = np.concatenate([joint_high, pose_high, *cross_high])
    goal = spaces.Box(-pose_high.astype(np.float32), pose_high.astype(np.float32), dtype=np.float32)
    return spaces.Dict(
        {
            "observation": spaces.Box(obs_low.astype(np.float32), obs_high.astype(np.float32), dtype=np.float32),
            "achieved_goal": goal,
            "desired_goal": goal,
        }
    )


def observe(robot: SimulatedRobot, task: IKTask) -> dict[str, NDArray[np.float32]]:
    """The observation of ``robot`` as it was last observed, for ``task``'s current goal.

    Parameters
    ----------
    robot : SimulatedRobot
        Its last commanded joints (rad) and last observed pose.
    task : IKTask
        Its current goal, shape (12,): position (m), then rotation row-major.

    Returns
    -------
    dict of float32 arrays
        ``observation`` (18,) or (21,), ``achieved_goal`` (12,), ``desired_goal`` (12,).
    """
    pose = robot.last_pose
    parts = [robot.workspace.to_action(robot.joints), pose.position[0], pose.rotation[0].reshape(9)]
    if pose.cross_point is not None:
        parts.append(pose.cross_point[0])
    observation = np.concatenate(parts).astype(np.float32)
    return {
        "observation": observation,
        "achieved_goal": observation[6:18].copy(),  # the pose's own float32 numbers, an array of its own
        "desired_goal": task.goal.astype(np.float32),
    }


def step_info(robot: SimulatedRobot, task: IKTask, pose: Pose, success: bool) -> dict[str, Any]:
    """The ``info`` of a reset or a step: the last observed pose, the task's terms, the robot's state.

    Parameters
    ----------
    robot : SimulatedRobot
        After the movement.
    task : IKTask
        Its errors and reward terms are computed at full precision against its goal.
    pose : Pose
        What the movement observed; its last row is reported.
    success : bool
        As judged with the reward, on the float32 goals of the observation.

    Returns
    -------
    dict
        ``pose`` (12,) (m, row-major rotation), ``joints`` (6,) rad, ``movements``, the task's
        terms (errors in m and rad), ``is_success``, ``perturbation`` and, with the
        cross-point sensor, ``cross_point`` (3,) m.
    """
    achieved = np.concatenate((pose.position[-1], pose.rotation[-1].reshape(9)))  # pose.to_array()[-1], one row
    info = {
        "pose": achieved,
        "joints": robot.joints.copy(),
        "movements": robot.movements,
        **task.terms(achieved, task.goal),
        "is_success": success,
        "perturbation": robot.perturbation,
    }
    if pose.cross_point is not None:
        info["cross_point"] = pose.cross_point[-1].copy()
    return info
