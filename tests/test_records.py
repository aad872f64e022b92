"""Records and the on-line memory policy (newest wins, cap, refit schedule), shared by both estimators."""

import numpy as np
import pytest

from decomposition import Memory, Records
from ik_env import PUMA560, Pose, forward_kinematics


def _memory(y, roles=None):
    roles = roles or {"learn": slice(0, 2)}
    columns = {"y": np.asarray(y, dtype=float), **{role: np.ones(len(y), dtype=bool) for role in roles}}
    return Memory(columns, locate="y", roles=roles)


def test_newest_wins_within_the_forget_radius_and_far_samples_stay():
    memory = _memory([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    memory.add({"y": np.array([[0.01, 0.0]]), "learn": np.array([True])}, memory=None, forget_radius=0.05)
    np.testing.assert_array_equal(memory["y"], [[1.0, 0.0], [0.0, 1.0], [0.01, 0.0]])  # the first was superseded
    memory.add({"y": np.array([[5.0, 5.0]]), "learn": np.array([True])}, memory=None, forget_radius=0.05)
    assert len(memory) == 4  # nothing near: nothing retired


def test_forgetting_is_per_role_and_a_record_teaching_nothing_is_dropped():
    roles = {"a": slice(0, 1), "b": slice(1, 2)}
    memory = _memory([[0.0, 0.0], [1.0, 1.0]], roles)
    # New record near the first in the first coordinate only: the first stops teaching "a", keeps "b".
    memory.add(
        {"y": np.array([[0.0, 9.0]]), "a": np.array([True]), "b": np.array([True])}, memory=None, forget_radius=0.1
    )
    assert len(memory) == 3
    np.testing.assert_array_equal(memory["a"], [False, True, True])
    np.testing.assert_array_equal(memory["b"], [True, True, True])
    # Now near it in the second coordinate as well: it teaches nothing and is dropped.
    memory.add(
        {"y": np.array([[7.0, 0.0]]), "a": np.array([True]), "b": np.array([True])}, memory=None, forget_radius=0.1
    )
    np.testing.assert_array_equal(memory["y"], [[1.0, 1.0], [0.0, 9.0], [7.0, 0.0]])


def test_memory_cap_keeps_the_newest_and_radius_zero_forgets_nothing():
    memory = _memory(np.zeros((5, 2)))
    memory.add({"y": np.ones((3, 2)), "learn": np.ones(3, dtype=bool)}, memory=4, forget_radius=0.0)
    assert len(memory) == 4
    np.testing.assert_array_equal(memory["y"], [[0, 0], [1, 1], [1, 1], [1, 1]])


def test_refit_schedule_counts_new_records_against_the_memory():
    memory = _memory(np.arange(20.0).reshape(10, 2))
    memory.add({"y": np.full((1, 2), 100.0), "learn": np.ones(1, dtype=bool)}, memory=None, forget_radius=0.0)
    assert not memory.refit_due(0.1)  # 1 new of 11
    memory.add({"y": np.full((1, 2), 200.0), "learn": np.ones(1, dtype=bool)}, memory=None, forget_radius=0.0)
    assert memory.refit_due(0.1)  # 2 new of 12 >= 1.2
    memory.fitted()
    assert not memory.refit_due(0.1)


def test_records_from_observations_and_concatenation():
    q = np.zeros((4, 6))
    pose = forward_kinematics(PUMA560, q)
    first = Records.observed(q[:3], pose[:3], teaches=("nu",), held="arm")
    second = Records.observed(q[3:], pose[3:], held="none")
    both = Records.concatenate([first, second])
    assert len(both) == 4
    np.testing.assert_array_equal(both.nu, [True] * 4)
    np.testing.assert_array_equal(both.tau, [False, False, False, True])
    np.testing.assert_array_equal(both.held, ["arm", "arm", "arm", "none"])
    np.testing.assert_array_equal(both.pose.position, pose.position)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"teaches": ("tau", "psi")}, ValueError, "teaches must name roles"),
        ({"held": "elbow"}, ValueError, "Records.held must hold one of"),
    ],
)
def test_bad_records(kwargs, error, match):
    q = np.zeros((2, 6))
    with pytest.raises(error, match=match):
        Records.observed(q, forward_kinematics(PUMA560, q), **kwargs)
    with pytest.raises(ValueError, match=r"pose must be an ik_env\.Pose of 2 observations"):
        Records.observed(q, Pose(np.zeros((3, 3)), np.zeros((3, 3, 3))))
