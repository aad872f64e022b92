"""Change-following forgetting of memory-based on-line learners, and Omega_0's automatic suspension."""

import numpy as np
import pytest

from decomposition import DecomposedIK, DirectIK, train
from decomposition.records import Memory
from ik_env import Perturbation, PumaIKEnv


def _plane(where):
    """A smooth answer of a 3-D place: what an unchanged robot would report there."""
    return np.column_stack([np.sin(where[:, 0]) + where[:, 1], np.cos(where[:, 1]) * where[:, 2]])


def _memory(n=400, seed=0):
    where = np.random.default_rng(seed).uniform(-0.5, 0.5, (n, 3))
    columns = {"where": where, "answer": _plane(where), "learn": np.ones(n, dtype=bool)}
    return Memory(columns, locate="where", roles={"learn": slice(0, 3)})


def _add(memory, where, answer, contradiction=4.0):
    new = {"where": where, "answer": answer, "learn": np.ones(len(where), dtype=bool)}
    memory.add(
        new,
        memory=None,
        forget_radius=0.0,
        answers={"learn": (memory["answer"], answer)},
        contradiction=contradiction,
    )


def test_memory_retires_a_contradicted_record_and_keeps_a_consistent_one():
    memory = _memory()
    stale = memory["where"][7].copy()
    memory.columns["answer"][7] += 0.05  # one record the robot no longer agrees with
    consistent = memory["where"][11].copy()
    probes = np.vstack([stale, consistent]) + 1e-3
    _add(memory, probes, _plane(probes))
    kept = memory["where"][:-2]
    assert not np.any(np.all(np.isclose(kept, stale), axis=1))
    assert np.any(np.all(np.isclose(kept, consistent), axis=1))
    assert len(memory) == 400 - 1 + 2
    assert 0 < memory.noise["learn"] < 0.02  # estimated from the neighbours' misfit, well below the 0.05


def test_memory_without_contradiction_keeps_everything_off_the_radius():
    memory = _memory()
    memory.columns["answer"][7] += 0.05
    probe = memory["where"][7:8] + 1e-3
    _add(memory, probe, _plane(probe), contradiction=None)
    assert len(memory) == 401


def test_memory_keeps_consistent_records_under_sensor_noise():
    rng = np.random.default_rng(1)
    memory = _memory(seed=2)
    memory.columns["answer"] = memory["answer"] + rng.normal(0, 1e-3, memory["answer"].shape)
    where = rng.uniform(-0.5, 0.5, (300, 3))
    _add(memory, where, _plane(where) + rng.normal(0, 1e-3, (300, 2)))
    assert len(memory) >= 400 + 300 - 4  # a consistent record is retired only by chance


def _static_and_changed(estimator, strategy, change, role):
    """How many more records teach ``role`` after 200 movements, on the robot as it is, then changed."""
    env = PumaIKEnv("paper-nn")
    env.reset(seed=0)
    ik = train(estimator, env, strategy=strategy, movements=800, random_state=0)
    kept = ik.memory_[role].sum()
    train(ik, env, strategy=strategy, movements=200, random_state=1)
    static = ik.memory_[role].sum() - kept
    env.robot.perturb(change)
    before = ik.memory_[role].sum()
    train(ik, env, strategy=strategy, movements=200, random_state=2)
    env.close()
    return static, ik.memory_[role].sum() - before


@pytest.mark.parametrize(
    ("make", "strategy", "offset", "role"),
    [
        (DecomposedIK, "fully-overlapped", [0.04, 0.05, -0.04, 0.03, 0.0, 0.0], "tau"),
        # In 6-D the stored neighbours lie far apart, so the curvature between them hides changes of
        # a few centimetres: only a larger one is seen.
        (DirectIK, "standard", [0.3, 0.0, 0.0, 0.0, 0.0, 0.0], "learn"),
    ],
)
def test_a_change_retires_what_it_contradicts_and_a_static_robot_keeps_its_records(make, strategy, offset, role):
    shift = Perturbation(joint_offset=offset)
    with_forgetting = _static_and_changed(make(forget_radius=0.0), strategy, shift, role)
    without = _static_and_changed(make(forget_radius=0.0, contradiction=None), strategy, shift, role)
    assert without == (200, 200)  # only the radius forgets, and it is off
    static, changed = with_forgetting
    assert static >= 190  # nearly nothing retired while the robot stays as it was
    assert changed < 100  # the shifted robot contradicts many stored records


def test_auto_suspends_omega0_once_converged_and_resumes_after_a_change_of_omega0():
    env = PumaIKEnv("paper-nn")
    env.reset(seed=0)
    ik = DecomposedIK(learn_omega0="auto", memory=400)  # capped, 1-NN's residual stops falling
    train(ik, env, strategy="fully-overlapped", movements=1500, random_state=0)
    states = [event["state"] for event in ik.omega0_events_]
    assert states and states[-1] == "suspended"
    suspended = ik.omega0_
    train(ik, env, strategy="fully-overlapped", movements=100, random_state=1)
    assert ik.omega0_ is suspended  # suspended: Omega_0 kept as it was
    changed_at = ik.movements_
    env.robot.perturb(Perturbation(joint_offset=[0.0, 0.15, 0.0, 0.0, 0.0, 0.0]))  # joint 2 moves Omega_0
    train(ik, env, strategy="fully-overlapped", movements=300, random_state=2)
    resumed = [e for e in ik.omega0_events_ if e["state"] == "resumed" and e["movement"] >= changed_at]
    assert resumed and resumed[0]["movement"] <= changed_at + 200
    assert resumed[0]["residual_rad"] > ik.omega0_tolerance * ik.omega0_events_[-2]["residual_rad"]
    env.close()


@pytest.mark.parametrize(
    ("make", "name", "value", "expected"),
    [
        (DecomposedIK, "contradiction", 0.5, r"range \[1(\.0)?, inf\)"),
        (DecomposedIK, "contradiction", "often", "float"),
        (DirectIK, "contradiction", -1.0, r"range \[1(\.0)?, inf\)"),
        (DecomposedIK, "omega0_tolerance", 1.0, r"range \(1(\.0)?, inf\)"),
        (DecomposedIK, "omega0_tolerance", None, "float"),
        (DecomposedIK, "learn_omega0", "sometimes", "auto"),
    ],
)
def test_bad_forgetting_and_suspension_parameters_name_themselves(make, name, value, expected):
    X = np.zeros((40, 12))
    X[:, 3::4] = 1.0  # identity rotations
    with pytest.raises(ValueError, match=rf"'{name}' parameter .*{expected}.*Got {value!r}"):
        make(**{name: value}).fit(X, np.zeros((40, 6)))
