"""``predict_pose``: the pose a learner's own model puts the tool at, for the learners that have one."""

import numpy as np
import pytest
from oracles import NumpyPuma
from sklearn.exceptions import NotFittedError

from decomposition import DecomposedIK, train
from ik_env import PUMA560, forward_kinematics
from learners import CalibratedIK, exact_decomposition


@pytest.fixture(scope="module")
def joints():
    return NumpyPuma(workspace="paper-psom").workspace.sample(30, np.random.default_rng(1))


def test_the_exact_decomposition_predicts_the_arm_s_pose(joints):
    ik = train(
        exact_decomposition(PUMA560.joint_limits),
        NumpyPuma(workspace="paper-psom"),
        strategy="partially-overlapped",
        movements=100,
        random_state=0,
    )
    predicted, true = ik.predict_pose(joints), forward_kinematics(PUMA560, joints)
    assert np.abs(predicted.position - true.position).max() < 1e-9
    assert np.abs(predicted.rotation - true.rotation).max() < 1e-9
    assert np.abs(predicted.cross_point - true.cross_point).max() < 1e-9


def test_the_calibrated_model_predicts_the_arm_s_pose(joints):
    ik = train(
        CalibratedIK(PUMA560), NumpyPuma(workspace="paper-psom"), strategy="standard", movements=12, random_state=0
    )
    assert np.abs(ik.predict_pose(joints).position - forward_kinematics(PUMA560, joints).position).max() < 1e-9


def test_a_decomposition_without_a_position_model_says_nan_and_an_unfitted_one_refuses(joints):
    ik = train(
        DecomposedIK(),
        NumpyPuma(workspace="paper-psom"),
        strategy="partially-overlapped",
        movements=200,
        random_state=0,
    )
    pose = ik.predict_pose(joints)
    assert np.isnan(pose.position).all() and np.isfinite(pose.rotation).all()  # 1-NN tau: no forward model
    with pytest.raises(NotFittedError):
        DecomposedIK().predict_pose(joints)
    with pytest.raises(ValueError, match="joints"):
        ik.predict_pose(joints[:, :5])
