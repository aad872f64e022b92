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


def test_the_simulated_robot_and_the_unwrapped_env_are_robots(env):
    assert isinstance(env.unwrapped.robot, Robot)
    assert isinstance(env.unwrapped, Robot)
    robot = SimulatedRobot()
    assert isinstance(robot, Robot)
    robot.close()


def test_the_envs_delegations_are_the_robots(env):
    unwrapped, robot = env.unwrapped, env.unwrapped.robot
    env.reset(seed=0)
    q = unwrapped.workspace.sample(3, np.random.default_rng(0))
    unwrapped.move(q)
    assert unwrapped.movements == robot.movements == 3
    unwrapped.perturb(Perturbation(joint_offset=[0.01, 0, 0, 0, 0, 0]))
    assert unwrapped.geometry is robot.geometry and unwrapped.perturbation is robot.perturbation
    assert unwrapped.nominal_geometry is robot.nominal_geometry is PUMA560
    assert unwrapped.cross_point_sensor is robot.cross_point_sensor is False
    np.testing.assert_array_equal(unwrapped.true_pose(q).position, robot.true_pose(q).position)
    env.reset(seed=0)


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
