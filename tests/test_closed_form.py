"""The OPW closed form: every solution flagged reachable reaches its pose, the wrist singularity
included, and the eight solutions come in the order the docstring gives."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ik_env import ROBOTS, forward_kinematics, geodesic_angle, opw_structure
from ik_env.closed_form import invert

ARMS = ["puma560", "abb-irb2400", "kuka-kr6-r700", "fanuc-r2000ib-210f"]
STRUCTURES = {name: opw_structure(ROBOTS[name]) for name in ARMS}
# The singular branch may turn the tool by 2e-10 rad; rounding elsewhere is 1e-12 (m and rad).
POSITION_TOL, ROTATION_TOL = 1e-9, 1e-9


def _misses(name, pose, solutions):
    """Position (m) and orientation (rad) misses (n, 8) of each solution."""
    n = len(pose.position)
    reached = forward_kinematics(ROBOTS[name], solutions.reshape(-1, 6))
    position = np.linalg.norm(reached.position.reshape(n, 8, 3) - pose.position[:, None], axis=2)
    rotation = geodesic_angle(reached.rotation, np.repeat(pose.rotation, 8, axis=0)).reshape(n, 8)
    return position, rotation


def _wrap(angle):
    return np.angle(np.exp(1j * angle))


def _model(structure, solutions):
    """The model angles t1 .. t6 of commanded solutions (..., 6)."""
    return _wrap(structure.signs * (solutions + structure.theta_offset) - structure.offsets)


def _singular_joint5(structure, folded):
    """Commanded joint 5 at which the model's t5 is 0 (or pi when ``folded``)."""
    return structure.signs[4] * (np.pi * folded + structure.offsets[4]) - structure.theta_offset[4]


def _own_column(solutions, q):
    """Per row, the column whose arm joints 1-3 are those of ``q``."""
    return np.abs(_wrap(solutions[:, :, :3] - q[:, None, :3])).max(axis=2).argmin(axis=1)


def test_the_puma_at_zero_joints_gets_no_reachable_solution_that_misses_the_orientation():
    """Joint 5 = 0 exactly: joints 4 and 6 came from atan2 of rounding noise, two solutions 180 deg off."""
    name = "puma560"
    pose = forward_kinematics(ROBOTS[name], np.zeros((1, 6)))
    solutions, reachable = STRUCTURES[name].solve(pose.position, pose.rotation)
    position, rotation = _misses(name, pose, solutions)
    assert reachable.all()
    assert np.all(position < POSITION_TOL) and np.all(rotation < ROTATION_TOL)
    own = _own_column(solutions, np.zeros((1, 6)))[0]
    np.testing.assert_allclose(solutions[0, own], np.zeros(6), atol=1e-12)  # joint 4 kept at 0, so joint 6 is 0


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(ARMS),
    joints=st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6),
    wrist=st.sampled_from(["free", "straight", "folded"]),
    hint=st.floats(-3.0, 3.0),
)
def test_every_solution_flagged_reachable_reproduces_its_pose(name, joints, wrist, hint):
    """Random poses and poses exactly at the wrist singularity (model t5 = 0 or pi)."""
    structure = STRUCTURES[name]
    q = np.array([joints])
    if wrist != "free":
        q[0, 4] = _singular_joint5(structure, wrist == "folded")
    pose = forward_kinematics(ROBOTS[name], q)
    solutions, reachable = structure.solve(pose.position, pose.rotation, joint4=hint)
    position, rotation = _misses(name, pose, solutions)
    assert np.all(position[reachable] < POSITION_TOL) and np.all(rotation[reachable] < ROTATION_TOL)
    own = _own_column(solutions, q)[0]
    assert reachable[0, own] and position[0, own] < POSITION_TOL  # the joints asked are among them
    if wrist != "free":
        # The split of joints 4 and 6 follows the rule: joint 4 at the hint, at the hint plus pi when flipped.
        flip = own + 4 if own < 4 else own - 4
        assert abs(_wrap(solutions[0, min(own, flip), 3] - hint)) < 1e-12
        assert abs(_wrap(solutions[0, max(own, flip), 3] - hint - np.pi)) < 1e-12


def test_singular_poses_take_their_own_joint4_hints():
    name = "abb-irb2400"
    structure = STRUCTURES[name]
    q = np.zeros((3, 6))
    q[:, 4] = _singular_joint5(structure, False)
    pose = forward_kinematics(ROBOTS[name], q)
    hints = np.array([-0.5, 0.0, 1.25])
    solutions, _ = structure.solve(pose.position, pose.rotation, joint4=hints)
    np.testing.assert_allclose(solutions[np.arange(3), _own_column(solutions, q), 3], hints, atol=1e-12)


@pytest.mark.parametrize("name", ARMS)
def test_the_columns_come_in_the_documented_order(name, rng):
    """Front/back of joint 1, the elbow's side, the wrist's flip: each column has its own three."""
    structure = STRUCTURES[name]
    q = rng.uniform(-np.pi, np.pi, size=(200, 6))
    pose = forward_kinematics(ROBOTS[name], q)
    solutions, reachable = structure.solve(pose.position, pose.rotation)
    model = _model(structure, solutions)
    centre = (invert(structure.base) @ np.column_stack([pose.cross_point, np.ones(200)])[..., None])[:, :3, 0]
    t1 = model[..., 0]
    ahead = np.cos(t1) * centre[:, None, 0] + np.sin(t1) * centre[:, None, 1]  # x in the frame turned by t1
    elbow = np.sin(model[..., 2] + np.arctan2(structure.a2, structure.c3))
    wrist = np.sin(model[..., 4])
    front, elbow_up, unflipped = (np.array(pattern * 2) for pattern in ([1, 1, 0, 0], [1, 0, 1, 0], [1, 1, 1, 1]))
    unflipped[4:] = 0
    for value, positive in ((ahead, front), (elbow, elbow_up), (wrist, unflipped)):
        expected = np.where(positive == 1, 1.0, -1.0)
        assert np.all(value * expected > -1e-12)
        # Not all at zero, where any order would pass (an arm out of reach is stretched: its elbow at 0).
        assert np.mean((value * expected)[reachable] > 1e-6) > 0.95
    np.testing.assert_allclose(_wrap(solutions[:, 4:, :3] - solutions[:, :4, :3]), 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("joint4", "match"),
    [(np.nan, "joint4 must be a finite angle"), ([0.0, 1.0], r"shape \(\) or \(1,\)"), ("zero", "joint4 must be")],
)
def test_a_bad_joint4_hint_is_refused(joint4, match):
    pose = forward_kinematics(ROBOTS["puma560"], np.zeros((1, 6)))
    with pytest.raises((ValueError, TypeError), match=match):
        STRUCTURES["puma560"].solve(pose.position, pose.rotation, joint4=joint4)
