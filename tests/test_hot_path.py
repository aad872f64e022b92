"""The env's one-row fast paths give the general paths' numbers, bit for bit, and refuse what they refuse.

Each fast path (one pose pair scored on floats, a (6,) action mapped without conversion, the
workspace's draw, the chain's frames, the reset's target pose, PyBullet read into one tuple) is
compared with the general computation it stands for, on the same inputs.
"""

import copy

import numpy as np
import pytest

from ik_env import ROBOTS, IKTask, Perturbation, PumaIKEnv, SimulatedRobot, geodesic_angle, rotation_from_rotvec
from ik_env._one_pose import one_true_pose
from ik_env._pose_errors import one_pose_errors, pose_errors


def _poses(rng, n, spread):
    """n pose arrays (n, 12): positions within a metre, rotations ``spread`` rad (rotation vector) from the identity."""
    rotations = rotation_from_rotvec(rng.normal(0.0, spread, (n, 3)))
    return np.hstack([rng.uniform(-1.0, 1.0, (n, 3)), rotations.reshape(n, 9)])


@pytest.mark.parametrize("spread", [1e-9, 1e-4, 0.3, 3.0])
def test_one_pair_scores_as_the_batch_bit_for_bit(spread):
    rng = np.random.default_rng(0)
    a, d = _poses(rng, 500, spread), _poses(rng, 500, spread)
    position, orientation = pose_errors(a, d)
    singles = np.array([one_pose_errors(x.tolist(), y.tolist()) for x, y in zip(a, d, strict=True)])
    np.testing.assert_array_equal(singles[:, 0], position)
    np.testing.assert_array_equal(singles[:, 1], orientation)
    # The written-out arithmetic is the geodesic angle and the norm, to rounding.
    np.testing.assert_allclose(position, np.linalg.norm(a[:, :3] - d[:, :3], axis=1), rtol=1e-15, atol=0)
    reference = geodesic_angle(a[:, 3:].reshape(-1, 3, 3), d[:, 3:].reshape(-1, 3, 3))
    np.testing.assert_allclose(orientation, reference, rtol=0, atol=1e-12)


def test_the_task_scores_one_float32_pair_as_its_batch():
    rng = np.random.default_rng(1)
    task = IKTask(robot := SimulatedRobot())
    a, d = _poses(rng, 200, 0.05).astype(np.float32), _poses(rng, 200, 0.05).astype(np.float32)
    rewards, successes = task.score(a, d)
    position, orientation = task.errors(a, d)
    for i in range(len(a)):
        reward, success = task.score(a[i], d[i])
        assert reward == rewards[i] and success == successes[i]
        assert task.errors(a[i], d[i]) == (position[i], orientation[i])
        # float32 arrays, float64 arrays and lists all give the same numbers.
        assert task.errors(a[i].astype(np.float64), d[i].tolist()) == (position[i], orientation[i])
    robot.close()


def test_the_workspace_draws_numpys_uniform_numbers():
    robot = SimulatedRobot(workspace="paper-psom")
    box = robot.workspace
    for n in (0, 1, 7, np.int64(3), 2.0):
        ours, numpys = np.random.default_rng(5), np.random.default_rng(5)
        np.testing.assert_array_equal(box.sample(n, ours), numpys.uniform(box.low, box.high, size=(int(n), 6)))
        assert ours.random() == numpys.random()  # the generators end in the same state
    for bad in (-1, 1.5, True, np.nan, np.inf, "2"):
        with pytest.raises(ValueError, match="n must be a non-negative integer"):
            box.sample(bad, np.random.default_rng(0))
    with pytest.raises(TypeError, match=r"rng must be a numpy\.random\.Generator"):
        box.sample(1, 0)
    robot.close()


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_a_float_row_maps_as_a_list_does(dtype):
    robot = SimulatedRobot(workspace="paper-psom")
    box = robot.workspace
    rows = np.random.default_rng(2).uniform(-1.2, 1.2, (50, 6)).astype(dtype)
    for row in rows:
        np.testing.assert_array_equal(box.to_joints(row), box.to_joints(row.tolist()))
        np.testing.assert_array_equal(box.to_action(row), box.to_action(row.tolist()))
    # A non-finite row is refused by the checked path, with its message.
    for bad in (np.array([np.nan, 0, 0, 0, 0, 0], dtype=dtype), np.array([np.inf, -np.inf, 0, 0, 0, 0], dtype=dtype)):
        with pytest.raises(ValueError, match="action must be finite normalised joint actions"):
            box.to_joints(bad)
        with pytest.raises(ValueError, match="joints must be finite joint angles"):
            box.to_action(bad)
    # Finite rows whose sum overflows take the checked path and map the same.
    huge = np.full(6, 5e307)  # each row times a half width below 2.5 rad stays finite
    np.testing.assert_array_equal(box.to_joints(huge), box.to_joints(huge.tolist()))
    robot.close()


def _frames_link_by_link(chain, joints):
    """The chain's frames as they were computed before, one link at a time: the reference."""
    n = joints.shape[0]
    c, s = np.cos(joints), np.sin(joints)
    T = np.empty((n, 7, 4, 4))
    T[:, 0] = chain.base
    A = np.empty((n, 4, 4))
    for i in range(6):
        L = chain.links[i]
        ci, si = c[:, i, None], s[:, i, None]
        A[:, 0] = ci * L[0] - si * L[1]
        A[:, 1] = si * L[0] + ci * L[1]
        A[:, 2] = L[2]
        A[:, 3] = L[3]
        T[:, i + 1] = T[:, i] @ A
    return T


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_the_chains_frames_are_the_link_by_link_products(name):
    chain = ROBOTS[name].chain
    rng = np.random.default_rng(3)
    for n in (1,) * 50 + (2, 9):  # one row has a path of its own (2-D products)
        joints = rng.uniform(-3.0, 3.0, (n, 6))
        np.testing.assert_array_equal(chain.frames(joints), _frames_link_by_link(chain, joints))


_TOOLED = Perturbation(
    tool_translation=[0.01, -0.02, 0.1],
    tool_rotation=[0.1, -0.2, 0.3],
    joint_offset=[0.01, -0.02, 0.0, 0.03, 0.0, -0.01],
    origin_translation=np.full((6, 3), 1e-3),
)


@pytest.mark.parametrize("name", sorted(ROBOTS))
@pytest.mark.parametrize("tooled", [False, True])
def test_the_resets_target_pose_is_true_pose_bit_for_bit(name, tooled):
    robot = SimulatedRobot(ROBOTS[name], workspace="full", perturbations=[(0, _TOOLED)] if tooled else None)
    for q in robot.workspace.sample(40, np.random.default_rng(4)):
        np.testing.assert_array_equal(one_true_pose(robot, q[None]), robot.true_pose(q).to_array()[0])
    robot.close()


def test_the_resets_target_pose_leaves_non_geometric_robots_to_true_pose():
    robot = SimulatedRobot(perturbations=[(0, Perturbation(periodic_amplitude=np.full((6, 2), 1e-3)))])
    q = robot.workspace.sample(1, np.random.default_rng(0))
    assert one_true_pose(robot, q) is None
    task = IKTask(robot)
    np.testing.assert_array_equal(task.reset(np.random.default_rng(0)), robot.true_pose(q).to_array()[0])
    robot.close()


def test_the_tool_rotation_matrix_is_cached_and_read_only():
    geometry = ROBOTS["puma560"].perturbed(_TOOLED)
    matrix = geometry.tool_rotation_matrix
    np.testing.assert_array_equal(matrix, rotation_from_rotvec(geometry.tool_rotation)[0])
    assert geometry.tool_rotation_matrix is matrix
    assert not matrix.flags.writeable
    np.testing.assert_array_equal(copy.deepcopy(geometry).tool_rotation_matrix, matrix)


def test_one_row_read_is_the_batched_read_of_that_row():
    robot = SimulatedRobot()
    arm = robot._arm
    rows = robot.workspace.sample(5, np.random.default_rng(6))
    for row in rows:
        values = np.array(arm.read_one(row.tolist()))
        position, rotation, cross = arm.read(row[None])
        np.testing.assert_array_equal(values, np.concatenate([position[0], rotation[0].reshape(9), cross[0]]))
        joints = arm.joints
        assert isinstance(joints, np.ndarray) and joints.dtype == np.float64
        np.testing.assert_array_equal(joints, row)
    arm.read_one(rows[0].tolist())
    twin = copy.deepcopy(robot)  # a copy rebuilds its body at the joints a one-row read left
    np.testing.assert_array_equal(twin._arm.joints, rows[0])
    twin.close()
    robot.close()


@pytest.mark.parametrize("sensor", [False, True])
def test_a_float_action_steps_as_a_list_action(sensor):
    fast, checked = (PumaIKEnv("paper-psom", mode="reach", cross_point_sensor=sensor) for _ in range(2))
    fast.reset(seed=8)
    checked.reset(seed=8)
    for action in np.random.default_rng(9).uniform(-1.0, 1.0, (20, 6)).astype(np.float32):
        one, two = fast.step(action), checked.step(action.tolist())
        for key in one[0]:
            np.testing.assert_array_equal(one[0][key], two[0][key])
        assert one[1:4] == two[1:4]
        assert one[4].keys() == two[4].keys()
        for key, value in one[4].items():
            np.testing.assert_array_equal(value, two[4][key])
        observation, info = fast.reset()
        again, info_again = checked.reset()
        np.testing.assert_array_equal(observation["desired_goal"], again["desired_goal"])
        # The reset's info is the last observation's, as robot.last_pose reports it.
        np.testing.assert_array_equal(info["pose"], fast.robot.last_pose.to_array()[0])
        np.testing.assert_array_equal(info["pose"], info_again["pose"])
    for bad in (np.array([np.nan, 0, 0, 0, 0, 0], dtype=np.float32), [np.nan, 0.0, 0.0, 0.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match=r"action must be a finite array of shape \(6,\)"):
            fast.step(bad)
    fast.close()
    checked.close()
