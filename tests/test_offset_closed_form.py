"""The parallel-axes closed form (UR family): all eight solutions against the forward kinematics, and who has one."""

import numpy as np
import pytest

from ik_env import (
    ROBOTS,
    ChainGeometry,
    OPWStructure,
    ParallelAxesStructure,
    Perturbation,
    forward_kinematics,
    geodesic_angle,
    load_urdf,
    nominal_closed_form,
    parallel_axes_structure,
)
from ik_env.chain import rotation_from_rpy, transform

UR_ARMS = ["ur5", "ur3e", "ur5e", "ur10e", "ur16e"]
# Encoder offsets, a tool, and a change of every DH length keep the structure; the closed form follows them.
CHANGED = Perturbation(
    joint_offset=[0.02, -0.03, 0.01, 0.04, -0.02, 0.05],
    tool_translation=[0.01, -0.02, 0.05],
    tool_rotation=[0.05, 0.1, -0.1],
    a=[0.0, 0.004, -0.003, 0.0, 0.0, 0.0],
    d=[0.002, 0.0, 0.0, 0.005, -0.004, 0.003],
)


def _errors(arm, solutions, pose):
    n = len(pose.position)
    reached = forward_kinematics(arm, solutions.reshape(-1, 6))
    position = np.linalg.norm(reached.position.reshape(n, 8, 3) - pose.position[:, None], axis=-1)
    angle = geodesic_angle(reached.rotation, np.repeat(pose.rotation, 8, axis=0)).reshape(n, 8)
    return position, angle


@pytest.mark.parametrize("name", UR_ARMS)
@pytest.mark.parametrize("changed", [False, True])
def test_every_reachable_solution_reaches_the_pose_and_one_is_the_joints_mod_2pi(name, changed, rng):
    arm = ROBOTS[name].perturbed(CHANGED) if changed else ROBOTS[name]
    structure = parallel_axes_structure(arm)
    assert isinstance(structure, ParallelAxesStructure)
    q = rng.uniform(-np.pi, np.pi, size=(2000, 6))
    pose = forward_kinematics(arm, q)
    solutions, reachable = structure.solve(pose.position, pose.rotation)
    assert solutions.shape == (2000, 8, 6) and reachable.shape == (2000, 8)
    position, angle = _errors(arm, solutions, pose)
    assert position[reachable].max() < 1e-9 and angle[reachable].max() < 1e-9  # 1e-6 mm
    # The joints that made the pose are among the eight, modulo whole turns.
    difference = np.abs(np.angle(np.exp(1j * (solutions - q[:, None]))))
    assert difference.max(axis=2).min(axis=1).max() < 1e-8
    # Generic poses of a reachable arm have eight distinct solutions more often than not.
    assert reachable.all(axis=1).mean() > 0.5


def test_eight_distinct_solutions_of_one_pose_in_the_documented_column_order():
    arm = ROBOTS["ur5e"]
    q = np.array([[0.3, -1.2, 1.4, -1.0, 1.1, 0.4]])
    pose = forward_kinematics(arm, q)
    solutions, reachable = parallel_axes_structure(arm).solve(pose.position, pose.rotation)
    assert reachable.all()
    rounded = {tuple(np.round(s, 6)) for s in solutions[0]}
    assert len(rounded) == 8
    # Column 4 j + 2 i + k: i picks theta_1, then j one of its two theta_5, k the elbow.
    t1, t5 = solutions[0, :, 0], solutions[0, :, 4]
    for pair in ((0, 1), (2, 3), (4, 5), (6, 7)):
        np.testing.assert_allclose(t5[list(pair)], t5[pair[0]], atol=1e-12)
    np.testing.assert_allclose(t1[[0, 1, 4, 5]], t1[0], atol=1e-12)
    np.testing.assert_allclose(t1[[2, 3, 6, 7]], t1[2], atol=1e-12)
    assert abs(t1[0] - t1[2]) > 0.1 and abs(t5[0] - t5[4]) > 0.1


def test_at_the_wrist_singularity_joint6_is_the_hint_and_the_pose_is_kept():
    arm = ROBOTS["ur10e"]
    q = np.array([[0.2, -1.0, 1.2, -0.5, 0.0, 0.7]])  # theta_5 = 0: axis 6 parallel to axes 2 to 4
    pose = forward_kinematics(arm, q)
    solutions, reachable = parallel_axes_structure(arm).solve(pose.position, pose.rotation, joint6=0.7)
    position, angle = _errors(arm, solutions, pose)
    singular = np.abs(np.sin(solutions[0, :, 4])) < 1e-6
    assert singular.any()
    np.testing.assert_allclose(solutions[0, singular, 5], 0.7, atol=1e-12)
    assert position[reachable].max() < 1e-9 and angle[reachable].max() < 1e-9


def test_an_unreachable_pose_is_flagged():
    arm = ROBOTS["ur5e"]
    _, reachable = parallel_axes_structure(arm).solve(np.array([[3.0, 0.0, 0.5]]), np.eye(3)[None])
    assert not reachable.any()


def test_only_arms_of_the_structure_have_it_and_nominal_closed_form_picks_the_right_one():
    for name, arm in ROBOTS.items():
        form = nominal_closed_form(arm)
        if name in UR_ARMS:
            assert isinstance(form, ParallelAxesStructure)
        elif arm.has_cross_point:
            assert isinstance(form, OPWStructure) and parallel_axes_structure(arm) is None
        else:  # the CRX, the GoFa and the HC10: axes 2 and 3 parallel, axis 4 normal to them
            assert form is None
    # A tilt of axis 3 breaks the parallels: no closed form rather than a wrong one.
    tilted = ROBOTS["ur5e"].perturbed(Perturbation(alpha=[0.0, 0.01, 0.0, 0.0, 0.0, 0.0]))
    assert parallel_axes_structure(tilted) is None


@pytest.mark.parametrize("name", ["fanuc_crx10ia_l", "abb_crb15000_5_95", "yaskawa_hc10"])
def test_the_urdf_catalogue_entries_equal_their_ros_industrial_urdf(name, rng):
    """The fixtures are the support packages' xacro macros expanded; yourdfpy reads them in load_urdf."""
    urdf = load_urdf(f"tests/data/{name}_ros_industrial.urdf")
    arm = ROBOTS[name.replace("_", "-")]
    q = rng.uniform(-np.pi, np.pi, size=(500, 6))
    a, b = forward_kinematics(urdf, q), forward_kinematics(arm, q)
    np.testing.assert_allclose(a.position, b.position, atol=1e-12)
    np.testing.assert_allclose(a.rotation, b.rotation, atol=1e-12)
    np.testing.assert_array_equal(urdf.joint_limits, arm.joint_limits)


@pytest.mark.parametrize("name", ["fanuc_crx10ia_l", "abb_crb15000_5_95", "yaskawa_hc10"])
def test_the_urdf_entries_agree_with_yourdfpys_scene_graph(name, rng):
    yourdfpy = pytest.importorskip("yourdfpy")
    model = yourdfpy.URDF.load(f"tests/data/{name}_ros_industrial.urdf", build_scene_graph=True, load_meshes=False)
    arm = ROBOTS[name.replace("_", "-")]
    q = rng.uniform(-np.pi, np.pi, size=(50, 6))
    pose = forward_kinematics(arm, q)
    for k in range(len(q)):
        model.update_cfg(dict(zip(model.actuated_joint_names, q[k], strict=True)))
        T = model.get_transform("tool0", model.base_link)
        np.testing.assert_allclose(T[:3, 3], pose.position[k], atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], pose.rotation[k], atol=1e-12)


def test_a_bad_joint6_hint_is_refused():
    structure = parallel_axes_structure(ROBOTS["ur5e"])
    with pytest.raises(ValueError, match="joint6 must be a finite angle"):
        structure.solve(np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1)), joint6=[np.nan, 0.0])


# ROS-Industrial's universal_robot/ur_description/config/<arm>/default_kinematics.yaml (commit a7a2c54):
# each joint's URDF origin (x, y, z, roll, pitch, yaw), the joint then turning about its z axis.
UR_URDF_JOINTS = {
    "ur5e": [
        (0, 0, 0.1625, 0, 0, 0),
        (0, 0, 0, 1.570796327, 0, 0),
        (-0.425, 0, 0, 0, 0, 0),
        (-0.3922, 0, 0.1333, 0, 0, 0),
        (0, -0.0997, -2.044881182297852e-11, 1.570796327, 0, 0),
        (0, 0.09959999999999999, -2.042830148012698e-11, 1.570796326589793, np.pi, np.pi),
    ],
    "ur10e": [
        (0, 0, 0.1807, 0, 0, 0),
        (0, 0, 0, 1.570796327, 0, 0),
        (-0.6127, 0, 0, 0, 0, 0),
        (-0.57155, 0, 0.17415, 0, 0, 0),
        (0, -0.11985, -2.458164590756244e-11, 1.570796327, 0, 0),
        (0, 0.11655, -2.390480459346185e-11, 1.570796326589793, np.pi, np.pi),
    ],
}


@pytest.mark.parametrize("name", list(UR_URDF_JOINTS))
def test_the_ur_dh_entries_are_the_ros_industrial_urdf_chain_up_to_a_fixed_flange_turn(name, rng):
    """An independent FK: the URDF joint chain of ur_description, not the DH product."""
    joints = UR_URDF_JOINTS[name]
    urdf = ChainGeometry(
        origins=np.stack([transform(rotation_from_rpy(j[3:]), j[:3]) for j in joints]),
        axes=np.tile([0.0, 0.0, 1.0], (6, 1)),
        flange=np.eye(4),
        joint_limits=ROBOTS[name].joint_limits,
    )
    q = rng.uniform(-np.pi, np.pi, size=(500, 6))
    a, b = forward_kinematics(urdf, q), forward_kinematics(ROBOTS[name], q)
    # The yaml's right angles are rounded to 1e-9 rad and its offsets carry 2e-11 m: 1e-8 m over the arm.
    np.testing.assert_allclose(a.position, b.position, atol=1e-8)
    turn = np.swapaxes(b.rotation, 1, 2) @ a.rotation  # the wrist_3 link frame in the DH flange frame
    np.testing.assert_allclose(turn, np.broadcast_to(turn[0], turn.shape), atol=1e-8)
