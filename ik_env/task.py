"""``IKTask``: what the ``ArmIK`` and ``PumaIK`` envs ask of the robot, and how an answer is scored.

The env joins two objects: a robot (an :class:`ik_env.Robot`, which moves and observes) and
this task (which draws target poses, measures how far a pose is from its target, decides
success and gives the reward). Goals travel as 12-column pose arrays: position (m), then the
rotation matrix row-major.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env._one_pose import one_true_pose
from ik_env._pose_errors import one_pose_errors, pose_errors
from ik_env.errors import MAX_THERMAL_GROWTH
from ik_env.geometry import PUMA560
from ik_env.kinematics import as_joints
from ik_env.protocol import Robot
from ik_env.robot import SimulatedRobot
from ik_env.validators import MAX_REACH, is_real_number, real_array

__all__ = ["IKTask"]

_REWARD_TYPES = ("dense", "sparse")
_FLOATS = (np.dtype(np.float32), np.dtype(np.float64))


# A target orientation must be a rotation to this accuracy (|R^T R - I| entries, |det R - 1|).
_ROTATION_TOL = 1e-6

# No legal arm, perturbed and warmed as far as allowed, reaches farther; the env's goal space ends there too.
_MAX_TARGET_DISTANCE = (1.0 + MAX_THERMAL_GROWTH) * MAX_REACH

# The PUMA 560's defaults, which other arms scale by their reach (see IKTask).
_POSITION_TOLERANCE, _POSITION_WEIGHT = 0.01, 10.0


def _positive(name: str, value: Any) -> float:
    if not is_real_number(value) or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0 (int or float), got {value!r}")
    return float(value)


def _target_pose(value: ArrayLike) -> NDArray[np.float64]:
    pose = real_array(value, "target_pose", "a (12,) pose array: position (m), then rotation row-major")
    if pose.shape != (12,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"target_pose must be a finite (12,) pose array, got shape {pose.shape}")
    distance = float(np.linalg.norm(pose[:3]))
    if distance > _MAX_TARGET_DISTANCE:
        raise ValueError(
            f"target_pose[:3] is {distance:.6g} m from the base, beyond the reach of any arm "
            f"({_MAX_TARGET_DISTANCE:.6g} m: ik_env.geometry.MAX_REACH grown by the largest thermal growth); "
            f"expected a position in m within it, got {pose[:3].tolist()}"
        )
    R = pose[3:].reshape(3, 3)
    drift = np.max(np.abs(R.T @ R - np.eye(3)))
    det = np.linalg.det(R)
    if not (drift <= _ROTATION_TOL and abs(det - 1.0) <= _ROTATION_TOL):
        raise ValueError(
            f"target_pose[3:] must be a rotation matrix row-major (orthonormal within {_ROTATION_TOL:g}, det +1), "
            f"got max |R^T R - I| = {drift:.3g} and det {det:.6g}: {R.tolist()}"
        )
    return pose


def _one_pose(value: object) -> bool:
    """Whether ``value`` is one (12,) float32 or float64 array: the pair the one-pair errors take as it is."""
    return type(value) is np.ndarray and value.shape == (12,) and value.dtype in _FLOATS


def _goals(value: ArrayLike, name: str) -> NDArray[np.float64]:
    goals = np.asarray(value, dtype=np.float64)
    if goals.ndim == 0 or goals.shape[-1] != 12:
        raise ValueError(f"{name} must be pose arrays of shape (12,) or (..., 12), got shape {goals.shape}")
    return goals


class IKTask:
    """Put the gripper at a target pose: targets, errors, success and reward.

    Parameters
    ----------
    robot : Robot
        Its ``workspace`` is where target joints are drawn and its ``true_pose`` turns them
        into target poses.
    reward_type : {"dense", "sparse"}
        ``"dense"``: ``-(position_weight * e_p + orientation_weight * e_o)``; ``"sparse"``:
        0 when :meth:`is_success`, -1 otherwise.
    position_weight : float, 1/m, optional
        Dense weight of the position error ``e_p``. None: ``10 / s``, with ``s`` the arm's
        size relative to the PUMA 560, ``robot.geometry.reach / PUMA560.reach``.
    orientation_weight : float, 1/rad
        Dense weight of the geodesic orientation error ``e_o``.
    position_tolerance : float, m, optional
        Success needs ``e_p`` at most this. None: ``0.01 * s`` m. Scaling both with the arm's
        size keeps a target equally hard, and a position error weighing the same against an
        orientation error, on a 0.7 m arm and on a 2.6 m one; on the PUMA they are 0.01 m
        and 10 per m exactly.
    orientation_tolerance : float, rad
        Success needs ``e_o`` at most this.

    Attributes
    ----------
    goal : ndarray, shape (12,)
        The current target pose; the pose of the workspace centre until :meth:`reset`.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        reward_type: str = "dense",
        position_weight: float | None = None,
        orientation_weight: float = 1.0,
        position_tolerance: float | None = None,
        orientation_tolerance: float = 0.05,
    ) -> None:
        if reward_type not in _REWARD_TYPES:
            raise ValueError(f"reward_type must be one of {list(_REWARD_TYPES)}, got {reward_type!r}")
        if not isinstance(robot, Robot):
            raise TypeError(f"robot must implement ik_env.Robot, got {type(robot).__name__}")
        size = None
        if position_weight is None or position_tolerance is None:
            size = float(robot.geometry.reach) / PUMA560.reach  # exactly 1.0 for the PUMA
        self.reward_type: str = reward_type
        self.position_weight: float = _positive(
            "position_weight", _POSITION_WEIGHT / size if position_weight is None else position_weight
        )
        self.orientation_weight: float = _positive("orientation_weight", orientation_weight)
        self.position_tolerance: float = _positive(
            "position_tolerance", _POSITION_TOLERANCE * size if position_tolerance is None else position_tolerance
        )
        self.orientation_tolerance: float = _positive("orientation_tolerance", orientation_tolerance)
        self.robot: Robot = robot
        self.goal: NDArray[np.float64] = robot.true_pose(robot.workspace.center).to_array()[0]

    def reset(
        self,
        rng: np.random.Generator,
        *,
        target_joints: ArrayLike | None = None,
        target_pose: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Set a new :attr:`goal`.

        Parameters
        ----------
        rng : numpy.random.Generator
            Draws the target joints uniformly in the robot's workspace (one ``uniform`` call of
            6 numbers) when neither target is given; untouched otherwise.
        target_joints : array-like, shape (6,), rad, optional
            The goal is the true pose of these joints, which must lie inside the joint limits.
        target_pose : array-like, shape (12,), optional
            The goal itself; its rotation must be proper (orthonormal within 1e-6, det +1) and its
            position within ``1.01 MAX_REACH`` m of the base (:data:`ik_env.geometry.MAX_REACH`).

        Returns
        -------
        ndarray, shape (12,)
            The new goal: position (m), then rotation row-major.
        """
        if target_joints is not None and target_pose is not None:
            raise ValueError("give target_joints or target_pose, not both")
        if target_pose is not None:
            self.goal = _target_pose(target_pose)
            return self.goal
        if target_joints is None:
            q = self.robot.workspace.sample(1, rng)
        else:
            q = self._target_joints(target_joints)
        # The pose array alone, where the robot is the simulated one: true_pose's Pose is not needed.
        goal = one_true_pose(self.robot, q) if type(self.robot).true_pose is SimulatedRobot.true_pose else None
        if goal is None:
            pose = self.robot.true_pose(q)
            goal = np.concatenate((pose.position[0], pose.rotation[0].reshape(9)))  # pose.to_array()[0]
        self.goal = goal
        return self.goal

    def _target_joints(self, value: ArrayLike) -> NDArray[np.float64]:
        q = as_joints(value, "target_joints")
        if np.shape(value) != (6,):
            raise ValueError(f"target_joints must be one joint vector of shape (6,), got shape {np.shape(value)}")
        limits = self.robot.geometry.joint_limits
        outside = (q[0] < limits[:, 0]) | (q[0] > limits[:, 1])
        if outside.any():
            joint = int(np.argmax(outside))
            low, high = np.degrees(limits[joint])
            raise ValueError(
                f"target_joints[{joint}] = {q[0, joint]:.6g} rad is outside the joint limits "
                f"[{low:.0f}, {high:.0f}] deg of joint {joint + 1}: the robot could not reach that target"
            )
        return q

    @staticmethod
    def errors(achieved_goal: ArrayLike, desired_goal: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Position error (m) and geodesic orientation error (rad) of achieved against desired goals.

        Parameters
        ----------
        achieved_goal, desired_goal : array-like, shape (12,) or (..., 12)
            Pose arrays; leading axes broadcast.

        Returns
        -------
        position_error, orientation_error : ndarray, shape of the broadcast leading axes
        """
        if _one_pose(achieved_goal) and _one_pose(desired_goal):  # the env's step: one pair, on floats
            position_error, orientation_error = one_pose_errors(achieved_goal.tolist(), desired_goal.tolist())
            return np.float64(position_error), np.float64(orientation_error)
        a = _goals(achieved_goal, "achieved_goal")
        d = _goals(desired_goal, "desired_goal")
        try:
            if a.shape != d.shape:  # skipped in the common case: it costs more than the norm
                a, d = np.broadcast_arrays(a, d)
        except ValueError as error:
            raise ValueError(
                f"achieved_goal and desired_goal must broadcast, got shapes {a.shape} and {d.shape}"
            ) from error
        return pose_errors(a, d)

    def score(self, achieved_goal: ArrayLike, desired_goal: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Reward and success of achieved against desired goals, from one evaluation of the errors.

        The one success rule: :meth:`is_success`, :meth:`compute_reward`, the env's step (its
        reward, ``info["is_success"]`` and the end of a ``"reach"`` episode) all come from here.

        Parameters
        ----------
        achieved_goal, desired_goal : array-like, shape (12,) or (..., 12)
            Pose arrays; leading axes broadcast.

        Returns
        -------
        reward : ndarray of float64, shape of the broadcast leading axes
            ``-(position_weight * e_p + orientation_weight * e_o)`` when dense; 0 on success
            and -1 otherwise when sparse.
        success : ndarray of bool, same shape
            ``e_p <= position_tolerance`` and ``e_o <= orientation_tolerance``.
        """
        position_error, orientation_error = self.errors(achieved_goal, desired_goal)
        success = (position_error <= self.position_tolerance) & (orientation_error <= self.orientation_tolerance)
        if self.reward_type == "sparse":
            return success.astype(np.float64) - 1.0, success
        return -(self.position_weight * position_error + self.orientation_weight * orientation_error), success

    def is_success(self, achieved_goal: ArrayLike, desired_goal: ArrayLike) -> NDArray[np.bool_]:
        """Whether both errors are within their tolerances (see :meth:`score`), vectorised."""
        return self.score(achieved_goal, desired_goal)[1]

    def compute_reward(self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any) -> NDArray[np.float64]:
        """Reward of achieved against desired goals (see :meth:`score`), vectorised for HER.

        Parameters
        ----------
        achieved_goal, desired_goal : array-like, shape (12,) or (batch, 12)
        info : Any
            Unused; accepted for the goal-env interface.

        Returns
        -------
        ndarray, shape () or (batch,)
        """
        return self.score(achieved_goal, desired_goal)[0]

    def terms(self, achieved_goal: ArrayLike, desired_goal: ArrayLike) -> dict[str, float]:
        """The errors of one pose against one goal, and the two weighted dense reward terms.

        Parameters
        ----------
        achieved_goal, desired_goal : array-like, shape (12,)

        Returns
        -------
        dict
            ``position_error`` (m), ``orientation_error`` (rad), ``reward_position`` and
            ``reward_orientation`` (their sum is the dense reward).
        """
        position_error, orientation_error = (float(e) for e in self.errors(achieved_goal, desired_goal))
        return {
            "position_error": position_error,
            "orientation_error": orientation_error,
            "reward_position": -self.position_weight * position_error,
            "reward_orientation": -self.orientation_weight * orientation_error,
        }

    def __repr__(self) -> str:
        return (
            f"IKTask(reward_type={self.reward_type!r}, position_weight={self.position_weight}, "
            f"orientation_weight={self.orientation_weight}, position_tolerance={self.position_tolerance}, "
            f"orientation_tolerance={self.orientation_tolerance})"
        )
