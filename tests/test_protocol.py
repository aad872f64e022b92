"""The Robot protocol: who implements it, as_robot, and a robot written outside the package."""

import gymnasium as gym
import numpy as np
import pytest

import ik_env
from ik_env import PUMA560, IKTask, Perturbation, Pose, Robot, SimulatedRobot, as_robot, forward_kinematics


class NumpyRobot:
    """A robot without PyBullet: the analytic FK of the PUMA 560, a workspace and a counter."""

    def __init__(self):
        self.workspace = ik_env.make_workspace("paper-nn", PUMA560)
        self.geometry = PUMA560
        self.movements = 0

    def move(self, joints, rng=None):
        q = ik_env.as_joints(joints, "joints")
        self.movements += len(q)
        return forward_kinematics(self.geometry, q)

    def true_pose(self, joints):
        return forward_kinematics(self.geometry, ik_env.as_joints(joints, "joints"))

    def perturb(self, perturbation):
        self.geometry = self.geometry.perturbed(perturbation)


@pytest.fixture(scope="module")
def env():
    env = gym.make("PumaIK-v0")
    yield env
    env.close()


def test_the_robot_has_one_door_and_the_env_reexports_none_of_it(env):
    # The env once re-exported nine robot members, so env.unwrapped.move and env.unwrapped.robot.move were two doors.
    assert isinstance(env.unwrapped.robot, Robot) and not isinstance(env.unwrapped, Robot)
    members = ("move", "true_pose", "perturb", "workspace", "movements", "geometry", "nominal_geometry", "perturbation")
    assert [name for name in (*members, "cross_point_sensor") if hasattr(env.unwrapped, name)] == []
    robot = SimulatedRobot()
    assert isinstance(robot, Robot)
    robot.close()


def test_the_env_joins_a_prebuilt_robot_and_task():
    robot = SimulatedRobot(workspace="paper-psom", cross_point_sensor=True)
    task = ik_env.IKTask(robot, reward_type="sparse", position_tolerance=0.02)
    env = ik_env.ArmIKEnv(robot=robot, task=task)
    assert env.robot is robot and env.task is task and env.observation_space["observation"].shape == (21,)
    obs, _ = env.reset(seed=0)
    assert robot.np_random is env.np_random
    np.testing.assert_array_equal(obs["desired_goal"], task.goal.astype(np.float32))
    _, reward, *_ = env.step(np.zeros(6, dtype=np.float32))
    assert reward in (0.0, -1.0) and robot.movements == 1
    with pytest.raises(
        ValueError, match=r"prebuilt SimulatedRobot, which has its own \['workspace', 'position_noise'\]"
    ):
        ik_env.ArmIKEnv("full", robot=robot, position_noise=1e-3)
    with pytest.raises(ValueError, match=r"task is prebuilt, which has its own \['reward_type'\]"):
        ik_env.ArmIKEnv(robot=robot, task=task, reward_type="sparse")
    other = SimulatedRobot()
    with pytest.raises(ValueError, match="task must be built on the env's robot"):
        ik_env.ArmIKEnv(robot=other, task=task)
    with pytest.raises(TypeError, match=r"task must be an ik_env\.IKTask"):
        ik_env.ArmIKEnv(robot=other, task="sparse")
    other.close()
    env.close()


def test_as_robot_finds_the_robot_behind_an_env_and_its_wrappers(env):
    robot = env.unwrapped.robot
    assert as_robot(env) is robot
    assert as_robot(env.unwrapped) is robot
    assert as_robot(gym.wrappers.RecordEpisodeStatistics(env)) is robot
    assert as_robot(robot) is robot


def test_as_robot_names_what_an_object_lacks():
    with pytest.raises(TypeError, match=r"object lacks \['move', 'true_pose', 'perturb', 'workspace', 'movements'"):
        as_robot(object())

    class Partial:
        workspace, movements, geometry = None, 0, PUMA560

        def move(self, joints, rng=None): ...

    with pytest.raises(TypeError, match=r"Partial lacks \['true_pose', 'perturb'\]"):
        as_robot(Partial())


def test_a_pure_numpy_robot_satisfies_the_protocol_and_serves_the_task():
    robot = NumpyRobot()
    assert isinstance(robot, Robot) and as_robot(robot) is robot
    q = robot.workspace.sample(4, np.random.default_rng(0))
    pose = robot.move(q)
    assert isinstance(pose, Pose) and robot.movements == 4
    task = IKTask(robot, reward_type="sparse")
    goal = task.reset(np.random.default_rng(1))
    assert task.compute_reward(goal, goal, None) == 0.0
    robot.perturb(Perturbation(joint_offset=[0, 0.1, 0, 0, 0, 0]))
    assert not np.allclose(robot.true_pose(q).position, pose.position)
    with pytest.raises(ValueError, match="joints must have shape"):
        robot.move(np.zeros(5))
