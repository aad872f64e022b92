"""Bring-your-own URDF: ROS-Industrial-style files load without their meshes; broken ones say why."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import ik_env
from ik_env import PUMA560, ROBOTS, ChainGeometry, SimulatedRobot, forward_kinematics, geodesic_angle, load_urdf

DATA = Path(__file__).parent / "data"


def _same_poses(a, b, rng, position_tol=1e-12, orientation_tol=1e-9):
    q = rng.uniform(a.joint_limits[:, 0], a.joint_limits[:, 1], size=(500, 6))
    pa, pb = forward_kinematics(a, q), forward_kinematics(b, q)
    assert np.max(np.linalg.norm(pa.position - pb.position, axis=1)) < position_tol
    assert np.max(geodesic_angle(pa.rotation, pb.rotation)) < orientation_tol
    assert np.max(np.linalg.norm(pa.cross_point - pb.cross_point, axis=1)) < position_tol


@pytest.mark.parametrize(
    ("file", "robot"),
    [
        ("abb_irb2400_ros_industrial.urdf", "abb-irb2400"),
        ("kuka_kr6r700sixx_ros_industrial.urdf", "kuka-kr6-r700"),
        ("fanuc_r2000ib210f_ros_industrial.urdf", "fanuc-r2000ib-210f"),
    ],
)
def test_a_ros_industrial_style_urdf_loads_without_its_meshes_and_is_its_opw_arm(file, robot, rng):
    """The package:// meshes do not exist here; tool0 is the default tip, base_link the base."""
    arm = load_urdf(DATA / file)
    assert isinstance(arm, ChainGeometry) and arm.wrist_offset == 0.0
    assert len(arm.joint_names) == 6 and arm.reference is None
    np.testing.assert_allclose(arm.joint_limits, ROBOTS[robot].joint_limits, atol=1e-4)  # 4-digit limits in the file
    # The URDF's rpy of tool0 is rounded to 1e-11 rad in the ABB file.
    _same_poses(arm, ROBOTS[robot], rng, orientation_tol=1e-10)


def test_the_urdf_of_a_generated_puma_is_the_puma(rng):
    arm = load_urdf(str(DATA / "puma560_generated.urdf"))  # frame6 is the leaf with the most joints
    assert arm.name == "puma560" and arm.joint_names == tuple(f"joint{i}" for i in range(1, 7))
    np.testing.assert_array_equal(arm.joint_limits, PUMA560.joint_limits)
    _same_poses(arm, PUMA560, rng, orientation_tol=1e-12)


def test_base_tip_name_and_reference_can_be_chosen():
    flange = load_urdf(DATA / "fanuc_r2000ib210f_ros_industrial.urdf", tip_link="flange", name="r2000", reference=None)
    tool0 = load_urdf(DATA / "fanuc_r2000ib210f_ros_industrial.urdf")
    assert flange.name == "r2000"
    q = np.zeros(6)
    np.testing.assert_allclose(forward_kinematics(flange, q).position, forward_kinematics(tool0, q).position)
    np.testing.assert_allclose(forward_kinematics(flange, q).rotation[0], np.eye(3), atol=1e-12)  # Fanuc flange
    box = np.radians([[-10, 10]] * 6)
    assert np.array_equal(load_urdf(DATA / "abb_irb2400_ros_industrial.urdf", reference=box).reference, box)


def test_a_continuous_joint_gets_one_full_turn():
    arm = load_urdf(DATA / "irb2400_continuous.urdf")
    np.testing.assert_array_equal(arm.joint_limits[5], [-np.pi, np.pi])


@pytest.mark.parametrize(
    ("file", "kwargs", "error", "match"),
    [
        ("missing.urdf", {}, FileNotFoundError, "no URDF file at"),
        (".", {}, ValueError, "is not a file"),
        ("malformed.urdf", {}, ValueError, "not well-formed XML"),
        ("fixed_only.urdf", {}, ValueError, "no revolute chain between 'base_link' and 'tool0'"),
        ("irb2400_branch.urdf", {}, ValueError, "branches at link 'link_3': joint 'camera_pan' moves off it"),
        ("irb2400_prismatic.urdf", {}, ValueError, "joint 'joint_3' is prismatic"),
        ("irb2400_five_joints.urdf", {}, ValueError, r"5 revolute joints .*needs exactly 6"),
        ("irb2400_seven_joints.urdf", {}, ValueError, r"7 revolute joints .*needs exactly 6"),
        ("irb2400_no_limits.urdf", {}, ValueError, "revolute joint 'joint_4' has no <limit"),
        ("abb_irb2400_ros_industrial.urdf", {"base_link": "plinth"}, ValueError, "base_link 'plinth' is not a link"),
        ("abb_irb2400_ros_industrial.urdf", {"tip_link": "gripper"}, ValueError, "tip_link 'gripper' is not a link"),
        ("abb_irb2400_ros_industrial.urdf", {"base_link": "base", "tip_link": "tool0"}, ValueError, "is not below"),
        ("abb_irb2400_ros_industrial.urdf", {"tip_link": "link_5"}, ValueError, "5 revolute joints"),
    ],
)
def test_broken_urdfs_raise_errors_naming_the_problem(file, kwargs, error, match):
    with pytest.raises(error, match=match):
        load_urdf(DATA / file, **kwargs)


def test_a_path_must_be_a_path():
    with pytest.raises(TypeError, match=r"path must be a str or os\.PathLike"):
        load_urdf(3)


def test_a_urdf_path_makes_an_env_and_a_simulated_robot(rng):
    path = DATA / "kuka_kr6r700sixx_ros_industrial.urdf"
    env = gym.make("ArmIK-v0", robot=str(path))
    assert env.unwrapped.robot.workspace.name == "full"  # no reference box in the file
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()
    robot = SimulatedRobot(load_urdf(path), workspace="full", cross_point_sensor=True)
    q = robot.workspace.sample(200, rng)
    observed, expected = robot.move(q), forward_kinematics(robot.geometry, q)
    assert np.max(np.linalg.norm(observed.position - expected.position, axis=1)) < 1e-6
    assert np.max(geodesic_angle(observed.rotation, expected.rotation)) < 1e-5
    robot.close()


@pytest.mark.parametrize("strategy", ["partially-overlapped", "fully-overlapped", "independent"])
def test_every_strategy_trains_on_every_arm_and_on_a_urdf_arm(strategy):
    from decomposition import DecomposedIK, evaluate, train

    arms = {name: (name, "small") for name in ROBOTS if name != "ur5"}
    box = ik_env.make_workspace("small", ROBOTS["abb-irb2400"])
    arms["irb2400 urdf"] = (str(DATA / "abb_irb2400_ros_industrial.urdf"), (box.low, box.high))
    for label, (robot, workspace) in arms.items():
        env = gym.make("ArmIK-v0", robot=robot, workspace=workspace)
        env.reset(seed=0)
        ik = train(DecomposedIK(), env, strategy=strategy, movements=300, random_state=0)
        result = evaluate(ik, env, n_queries=50, random_state=1)
        reach_mm = 1000 * env.unwrapped.robot.geometry.reach
        assert result.position_mean < 0.1 * reach_mm, label  # 1-NN from 300 movements: a few % of reach
        env.close()


def test_a_manufacturer_urdf_trains_as_well_as_its_catalogue_arm():
    from decomposition import evaluate, train
    from learners import exact_decomposition

    catalogue = ROBOTS["abb-irb2400"]
    box = ik_env.make_workspace("reference", catalogue)
    results = []
    for robot in (catalogue, str(DATA / "abb_irb2400_ros_industrial.urdf")):
        env = gym.make("ArmIK-v0", robot=robot, workspace=(box.low, box.high))
        env.reset(seed=0)
        limits = env.unwrapped.robot.geometry.joint_limits
        ik = train(exact_decomposition(limits), env, strategy="partially-overlapped", movements=100, random_state=0)
        results.append(evaluate(ik, env, n_queries=100, random_state=1))
        env.close()
    for result in results:
        assert result.position_mean < 0.01 and result.orientation_mean < 1e-4  # mm, rad: exact on both
    np.testing.assert_allclose(results[0].position_mm, results[1].position_mm, atol=1e-3)
