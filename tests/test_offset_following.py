"""On-line, the offset t of DeltaX follows a changed tool (decomposition.cross_point.changed_offset)."""

import numpy as np
from oracles import NumpyPuma

from comparison.perturbations import PERTURBATIONS
from decomposition import DecomposedIK, train
from decomposition.cross_point import changed_offset, nominal_offset
from ik_env import PUMA560, forward_kinematics, make_workspace

WORKSPACE = make_workspace("paper-nn", PUMA560)


def _samples(geometry, n=300, seed=0):
    q = WORKSPACE.sample(n, np.random.default_rng(seed))
    pose = forward_kinematics(geometry, q)
    return q, pose.position, pose.rotation


def test_an_unchanged_tool_keeps_its_offset_and_a_bent_one_gets_its_new_one():
    t = nominal_offset(PUMA560)
    assert changed_offset(*_samples(PUMA560), t) is None
    bent = PUMA560.perturbed(PERTURBATIONS["bent gripper"])
    new = changed_offset(*_samples(bent), t)
    np.testing.assert_allclose(new, nominal_offset(bent), atol=1e-9)
    # A change of the arm's links leaves t as it is: the cross-point moves, its offset from the tool does not.
    assert changed_offset(*_samples(PUMA560.perturbed(PERTURBATIONS["link length"])), t) is None


def test_too_few_samples_or_a_held_wrist_change_nothing():
    q, position, rotation = _samples(PUMA560.perturbed(PERTURBATIONS["bent gripper"]), n=20)
    assert changed_offset(q, position, rotation, nominal_offset(PUMA560)) is None


def test_the_on_line_learner_follows_the_bent_gripper_without_being_told():
    robot = NumpyPuma()
    ik = train(DecomposedIK(), robot, strategy="fully-overlapped", movements=1000, random_state=0)
    np.testing.assert_allclose(ik.tool_offset_, nominal_offset(PUMA560), atol=1e-9)
    robot.perturb(PERTURBATIONS["bent gripper"])
    train(ik, robot, strategy="fully-overlapped", movements=1000, random_state=1)
    np.testing.assert_allclose(ik.tool_offset_, nominal_offset(robot.geometry), atol=1e-6)
