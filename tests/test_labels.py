"""The fully overlapped label solver, a pure function of the records."""

import itertools

import numpy as np
import pytest

from decomposition import relabel
from ik_env import PUMA560, forward_kinematics, geodesic_angle, make_workspace


@pytest.fixture(scope="module")
def exact_records():
    workspace = make_workspace("paper-nn", PUMA560)
    q = workspace.sample(1500, np.random.default_rng(0))
    pose = forward_kinematics(PUMA560, q)
    theta0 = workspace.center[:3]
    at_theta0 = forward_kinematics(PUMA560, np.hstack([np.broadcast_to(theta0, (len(q), 3)), q[:, 3:]]))
    truth = at_theta0.rotation @ np.swapaxes(pose.rotation, 1, 2)  # Omega_0(theta_i)
    return q, pose.rotation, theta0, truth


def _identity(n):
    return np.broadcast_to(np.eye(3), (n, 3, 3)).copy()


def test_labels_converge_towards_omega0_from_the_identity(exact_records):
    q, rotation, theta0, truth = exact_records
    n = len(q)
    every = np.ones(n, dtype=bool)
    labels, consistency = relabel(
        q, rotation, _identity(n), free=every, omega0=every, nu=every, anchored=False, theta0=theta0,
        neighbours=6, rounds=50,
    )  # fmt: skip
    start = geodesic_angle(_identity(n), truth).mean()
    assert start > 0.2  # Omega_0 = I is far from the truth here (0.24 rad)
    assert geodesic_angle(labels, truth).mean() < 0.03  # measured 0.024 rad, from 0.24
    assert all(later < earlier for earlier, later in itertools.pairwise(consistency[:-1]))
    assert 1 < len(consistency) < 50  # stopped when the disagreement stopped falling


def test_known_labels_stay_and_anchor_the_others(exact_records):
    q, rotation, theta0, truth = exact_records
    n = len(q)
    free = np.arange(n) % 2 == 0
    start = _identity(n)
    start[~free] = truth[~free]
    every = np.ones(n, dtype=bool)
    labels, _ = relabel(
        q, rotation, start, free=free, omega0=every, nu=every, anchored=True, theta0=theta0, neighbours=6, rounds=50
    )
    np.testing.assert_array_equal(labels[~free], truth[~free])
    assert geodesic_angle(labels[free], truth[free]).mean() < 0.02


def test_nothing_free_returns_the_labels_unchanged(exact_records):
    q, rotation, theta0, truth = exact_records
    n = len(q)
    none = np.zeros(n, dtype=bool)
    labels, consistency = relabel(
        q, rotation, truth, free=none, omega0=~none, nu=~none, anchored=True, theta0=theta0, neighbours=6, rounds=5
    )
    np.testing.assert_array_equal(labels, truth)
    assert labels is not truth and consistency == []
