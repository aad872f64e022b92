"""The change detector of the joint solve (decomposition.change) and its parameter.

Guards: it fires at the first movement after each scheduled change of the robot, and stays
silent on a robot that does not change, with sensor noise or without; its noise level is
estimated from the residuals; ``change_threshold`` is checked.
"""

import numpy as np
import pytest
from oracles import NumpyPuma

from comparison.perturbations import PERTURBATIONS
from decomposition.change import RESOLUTION, WARMUP, ChangeDetector
from ik_env import rotation_from_rotvec
from learners import exact_decomposition

NOISE = (1e-4, 1e-3)  # m, rad: sd of the sensor noise


class _Noisy(NumpyPuma):
    def __init__(self, noise, seed):
        super().__init__(workspace="paper-psom")
        self.noise, self.rng = noise, np.random.default_rng(seed)

    def observe(self, n):
        q = self.workspace.sample(n, self.rng)
        pose = self.move(q)
        rotation = rotation_from_rotvec(self.rng.normal(0.0, self.noise[1], (n, 3))) @ pose.rotation
        position = pose.position + self.rng.normal(0.0, self.noise[0], (n, 3))
        return np.hstack([position, rotation.reshape(n, 9)]), q


def _learn(ik, robot, movements, chunk=50):
    for _ in range(movements // chunk):
        ik.partial_fit(*robot.observe(chunk))
    return ik


@pytest.mark.parametrize("noise", [(0.0, 0.0), NOISE], ids=["noise-free", "noisy"])
@pytest.mark.parametrize("kind", list(PERTURBATIONS))
def test_the_detector_fires_at_the_first_movement_after_a_change(kind, noise):
    robot = _Noisy(noise, seed=0)
    ik = _learn(exact_decomposition().fit(*robot.observe(60)), robot, 100)
    assert ik.changes_ == [] and ik.solve_.detector.armed
    robot.perturb(PERTURBATIONS[kind])
    _learn(ik, robot, 100)
    assert ik.changes_ == [160]  # movements learned before the first one of the changed robot


def test_the_detector_stays_silent_on_a_noisy_robot_that_does_not_change():
    robot = _Noisy(NOISE, seed=1)
    ik = _learn(exact_decomposition().fit(*robot.observe(60)), robot, 1500, chunk=100)
    assert ik.changes_ == []
    # The noise level it estimated (mean square per component, divided by 1 + leverage) is the sensor's.
    position, orientation = np.sqrt(ik.solve_.detector.noise)
    assert 0.5e-4 < position < 2e-4 and 0.5e-3 < orientation < 2e-3


def test_a_threshold_of_none_never_fires():
    robot = _Noisy((0.0, 0.0), seed=2)
    ik = _learn(exact_decomposition().set_params(change_threshold=None).fit(*robot.observe(60)), robot, 100)
    robot.perturb(PERTURBATIONS["encoder shift"])
    assert _learn(ik, robot, 50).changes_ == []


def test_the_noise_level_is_estimated_and_the_detector_armed_after_the_warm_up():
    detector = ChangeDetector()
    rng = np.random.default_rng(3)
    for _ in range(WARMUP):
        assert not detector.observe(rng.chisquare(3, 2) / 3 * [1e-8, 1e-6], np.zeros(2), 8.0)
    assert detector.armed
    assert not detector.observe(np.array([4e-8, 4e-6]), np.zeros(2), 8.0)  # 2 sd
    assert detector.observe(np.array([1e-4, 1e-6]), np.zeros(2), 8.0)  # 100 sd in position


def test_high_leverage_quietens_a_residual_and_is_left_out_of_the_noise_level():
    detector = ChangeDetector(noise=np.array([1e-8, 1e-6]), taken=WARMUP)
    assert not detector.observe(np.array([1e-4, 1e-6]), np.array([1e5, 0.0]), 8.0)
    assert detector.taken == WARMUP  # the model's own uncertainty, not the noise's
    assert detector.observe(np.array([1e-4, 1e-6]), np.zeros(2), 8.0)


def test_a_noise_free_robot_is_judged_against_the_numerical_resolution():
    detector = ChangeDetector(noise=np.zeros(2), taken=WARMUP)
    assert not detector.observe(np.full(2, (5 * RESOLUTION) ** 2), np.zeros(2), 8.0)
    assert detector.observe(np.full(2, (10 * RESOLUTION) ** 2), np.zeros(2), 8.0)


@pytest.mark.parametrize("value", [0, -1.0, np.nan, "high"])
def test_bad_change_thresholds_raise_naming_the_parameter(value):
    robot = _Noisy((0.0, 0.0), seed=4)
    with pytest.raises(ValueError, match="change_threshold"):
        exact_decomposition().set_params(change_threshold=value).fit(*robot.observe(60))
