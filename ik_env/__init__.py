"""The robot world: a PyBullet-simulated PUMA 560 with perturbable geometry, as Gymnasium envs.

Three objects: a robot (the ``Robot`` protocol; ``SimulatedRobot`` is the PyBullet one), a
task (``IKTask``: targets, errors, success, reward) and the env that joins them
(``PumaIKEnv``). Importing the package registers the envs listed in ``ENV_IDS``::

    import gymnasium as gym
    import ik_env

    env = gym.make("PumaIK-v0", workspace="paper-psom")
    robot = env.unwrapped.robot  # or ik_env.as_robot(env)
    pose = robot.move(robot.workspace.center)
"""

from gymnasium.envs.registration import register, registry

from ik_env.env import PumaIKEnv
from ik_env.geometry import PUMA560, DHGeometry, Perturbation, real_array
from ik_env.kinematics import (
    Pose,
    as_joints,
    cross_point,
    forward_kinematics,
    geodesic_angle,
    orientation_five,
    pose_array,
    project_to_so3,
    rotation_from_rotvec,
    trig_basis,
    trig_basis_jacobian,
)
from ik_env.protocol import Robot, as_robot
from ik_env.robot import SimulatedRobot, as_generator
from ik_env.task import IKTask
from ik_env.workspace import WORKSPACE_NAMES, Workspace, make_workspace

__all__ = [
    "ENV_IDS",
    "PUMA560",
    "WORKSPACE_NAMES",
    "DHGeometry",
    "IKTask",
    "Perturbation",
    "Pose",
    "PumaIKEnv",
    "Robot",
    "SimulatedRobot",
    "Workspace",
    "as_generator",
    "as_joints",
    "as_robot",
    "cross_point",
    "forward_kinematics",
    "geodesic_angle",
    "make_workspace",
    "orientation_five",
    "pose_array",
    "project_to_so3",
    "real_array",
    "rotation_from_rotvec",
    "trig_basis",
    "trig_basis_jacobian",
]

# id -> (constructor arguments, time limit). One IK query per episode, or reaching until success.
_ENVS = {
    "PumaIK-v0": ({}, 1),
    "PumaIKReach-v0": ({"mode": "reach"}, 50),
}
ENV_IDS = tuple(_ENVS)

for _env_id, (_kwargs, _steps) in _ENVS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point="ik_env.env:PumaIKEnv", kwargs=_kwargs, max_episode_steps=_steps)
