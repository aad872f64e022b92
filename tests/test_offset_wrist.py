"""OffsetWristIK: exact on offset-wrist arms from few movements, no wrist warning, on-line relearning, bad input."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.neighbors import KNeighborsRegressor

import ik_env
from decomposition import DecomposedIK, DirectIK, OffsetWristIK, Records, WristOffsetWarning, train
from decomposition._offset_search import _newest_distinct
from decomposition._product_model import ProductModel, pose_rows
from ik_env import PUMA560, ROBOTS, Perturbation, forward_kinematics, geodesic_angle

gym.register_envs(ik_env)


def _change(seed):
    rng = np.random.default_rng(seed)
    return Perturbation(
        joint_offset=rng.normal(0.0, 0.01, 6),
        origin_translation=rng.normal(0.0, 0.002, (6, 3)),
        origin_rotation=rng.normal(0.0, 0.003, (6, 3)),
        tool_translation=[0.01, 0.0, 0.05],
    )


def _env(name, seed=0):
    env = gym.make("ArmIK-v0", robot=name, workspace="reference")
    env.reset(seed=seed)
    env.unwrapped.robot.perturb(_change(seed))
    return env


def _errors(ik, env, n=200, seed=5):
    robot = env.unwrapped.robot
    queries = robot.true_pose(robot.workspace.sample(n, np.random.default_rng(seed)))
    answers, residual = ik.predict(queries.to_array(), return_residual=True)
    reached = robot.true_pose(answers)
    position = np.linalg.norm(reached.position - queries.position, axis=1)
    return position, geodesic_angle(reached.rotation, queries.rotation), residual


def test_the_product_of_the_two_halves_is_every_arms_forward_kinematics(rng):
    """Exact for spherical and offset wrists, tools and origin deviations alike: 27 terms a half suffice."""
    for arm in (PUMA560, ROBOTS["ur10e"], ROBOTS["abb-crb15000-5-95"].perturbed(_change(3))):
        model = ProductModel.of_geometry(arm)
        q = rng.uniform(-np.pi, np.pi, size=(300, 6))
        pose = forward_kinematics(arm, q)
        np.testing.assert_allclose(model.pose(q), pose_rows(pose.to_array()), atol=1e-12)


@pytest.mark.parametrize("name", ["ur5e", "ur10e", "fanuc-crx10ia-l"])
@pytest.mark.parametrize("strategy", ["partially-overlapped", "fully-overlapped"])
def test_exact_from_100_movements_with_honest_self_checks_and_no_wrist_warning(name, strategy):
    env = _env(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WristOffsetWarning)  # none where this learner applies
        ik = train(OffsetWristIK(), env, strategy=strategy, movements=100, random_state=1)
    position, angle, residual = _errors(ik, env)
    # Measured: 1e-5 mm and 1e-8 rad on the three arms (PyBullet's float32 poses set the floor).
    assert position.mean() < 1e-5 and angle.mean() < 1e-4  # 0.01 mm, 1e-4 rad: the targets
    assert position.max() < 1e-4 and residual.max() < 1e-3  # every self-check within 1 mm
    assert ik.movements_ == 100
    env.close()


def test_the_spherical_wrist_learner_still_warns_on_the_same_arm():
    env = _env("ur5e")
    with pytest.warns(WristOffsetWarning, match="do not cross at one point"):
        train(DecomposedIK(), env, strategy="partially-overlapped", movements=60, random_state=1)
    env.close()


def test_the_structure_found_decides_the_starts():
    ik = OffsetWristIK()
    found = {}
    for name in ("puma560", "ur5e", "fanuc-crx10ia-l"):
        arm = ROBOTS[name]
        q = np.random.default_rng(0).uniform(-1.0, 1.0, size=(80, 6))
        found[name] = clone(ik).set_params(nominal=arm).fit(forward_kinematics(arm, q).to_array(), q).structure_
    assert found == {
        "puma560": "spherical wrist (OPW closed form)",
        "ur5e": "parallel axes 2-4, axes 5 and 6 crossing (closed form)",
        "fanuc-crx10ia-l": "general 6R (starts from stored movements only)",
    }


def test_below_the_54_movements_that_determine_it_the_model_keeps_the_nominal_arms_free_directions():
    """From 10 movements the fit cannot be exact, but it must not be worse than the nominal arm it started from."""
    env = _env("ur5e")
    nominal = train(OffsetWristIK(), env, strategy="fully-overlapped", movements=2, random_state=1)
    few = train(OffsetWristIK(), env, strategy="fully-overlapped", movements=10, random_state=1)
    assert np.mean(_errors(few, env)[0]) < np.mean(_errors(nominal, env)[0])
    env.close()


def test_on_line_it_detects_an_unannounced_change_and_relearns_it():
    env = _env("ur10e")
    ik = train(OffsetWristIK(), env, strategy="fully-overlapped", movements=200, random_state=1)
    assert ik.changes_ == []
    env.unwrapped.robot.perturb(_change(11))
    assert np.mean(_errors(ik, env)[0]) > 0.01  # tens of mm off
    rng = np.random.default_rng(3)
    for _ in range(4):
        train(ik, env, strategy="fully-overlapped", movements=25, random_state=rng)
    position, angle, _ = _errors(ik, env)
    assert ik.changes_ and ik.changes_[0] >= 200  # detected after the change, not before
    # Measured: back at 1e-5 mm after 75 movements on the UR5e and UR10e (benchmarks/bench_offset_wrist.py).
    assert position.mean() < 1e-5 and angle.mean() < 1e-4
    env.close()


def test_one_nearest_neighbour_answers_with_pairs_of_its_movements_and_a_true_self_check():
    """The answer's pose is the product of two observed halves: its self-check is its true error."""
    env = _env("ur5e")
    ik = OffsetWristIK(KNeighborsRegressor(n_neighbors=1))
    train(ik, env, strategy="partially-overlapped", movements=400, random_state=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        position, angle, residual = _errors(ik, env)
        direct = train(
            DirectIK(KNeighborsRegressor(n_neighbors=1)), env, strategy="standard", movements=4000, random_state=1
        )
        direct_position, direct_angle, _ = _errors(direct, env)
    np.testing.assert_allclose(residual, np.maximum(position, 0.1 * angle), rtol=1e-4, atol=1e-7)
    # 200 + 200 movements hold 40,000 pairs: better in position and orientation than 4000 direct movements.
    assert position.mean() < direct_position.mean() and angle.mean() < direct_angle.mean()
    env.close()


def test_bad_input_names_what_is_needed():
    q = np.random.default_rng(0).uniform(-1.0, 1.0, size=(20, 6))
    X = forward_kinematics(ROBOTS["ur5e"], q).to_array()
    with pytest.raises(ValueError, match="needs the robot's nominal description"):
        OffsetWristIK().fit(X, q)
    with pytest.raises(ValueError, match="strategy='partially-overlapped'"):
        OffsetWristIK(KNeighborsRegressor()).fit(X, q)
    records = Records.observed(q, forward_kinematics(ROBOTS["ur5e"], q))
    with pytest.raises(ValueError, match="movements holding the wrist at nu' and movements holding the arm"):
        OffsetWristIK(KNeighborsRegressor()).fit_records(records, nominal_geometry=ROBOTS["ur5e"])
    with pytest.raises(ValueError, match="memory"):
        OffsetWristIK(memory=10, nominal=ROBOTS["ur5e"]).fit(X, q)
    with pytest.raises(ValueError, match="X must have 12 columns"):
        OffsetWristIK(nominal=ROBOTS["ur5e"]).fit(X[:, :9], q)


def test_a_failed_fit_leaves_the_fitted_learner_unchanged():
    q = np.random.default_rng(0).uniform(-1.0, 1.0, size=(80, 6))
    X = forward_kinematics(ROBOTS["ur5e"], q).to_array()
    ik = OffsetWristIK(nominal=ROBOTS["ur5e"]).fit(X, q)
    before = ik.predict(X[:5])
    bad = X.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError):
        ik.fit(bad, q)
    np.testing.assert_array_equal(ik.predict(X[:5]), before)


def test_a_failed_on_line_update_leaves_the_learner_unchanged(monkeypatch):
    """Movements after a change fire the detector; if the refit then fails, nothing of it is kept."""
    env = _env("ur5e")
    ik = train(OffsetWristIK(), env, strategy="fully-overlapped", movements=150, random_state=1)
    robot = env.unwrapped.robot
    robot.perturb(_change(21))
    q = robot.workspace.sample(30, np.random.default_rng(4))
    records = Records.observed(q, robot.move(q))
    state = (ik.movements_, list(ik.changes_), ik.detector_.taken, ik.model_.arm.copy(), len(ik._joints))

    def failing(*args, **kwargs):
        raise np.linalg.LinAlgError("refit failed")

    monkeypatch.setattr(ProductModel, "fitted", failing)
    with pytest.raises(np.linalg.LinAlgError):
        ik.partial_fit_records(records)
    assert (ik.movements_, ik.changes_, ik.detector_.taken) == state[:3]
    np.testing.assert_array_equal(ik.model_.arm, state[3])
    assert len(ik._joints) == state[4]
    monkeypatch.undo()
    ik.partial_fit_records(records)
    assert ik.changes_ == [150]  # the same movements, learned: the change is seen at the first of them
    env.close()


def test_a_noisy_fit_without_a_closed_form_answers_on_the_datas_branch():
    """Regression: on the CRX (no closed form) fitted on 800 noisy random movements, the best pairs'
    searches ended on far branches outside the box, where the fit is off by mm: 11 of 400 answers
    1-4.9 mm off with self-checks under 0.1 mm. The nearest stored movements start searches too."""
    env = gym.make(
        "ArmIK-v0", robot="fanuc-crx10ia-l", workspace="reference", position_noise=1e-4, orientation_noise=1e-3
    )
    env.reset(seed=1)
    robot = env.unwrapped.robot
    robot.perturb(_change(1))
    joints = robot.workspace.sample(800, np.random.default_rng(1))
    ik = OffsetWristIK(nominal=ROBOTS["fanuc-crx10ia-l"]).fit(robot.move(joints).to_array(), joints)
    position, angle, _ = _errors(ik, env, n=400, seed=50_001)
    # Measured: 0.046 mm mean, 0.43 mm worst (the noise's floor, as for CalibratedIK's 0.016 mm mean).
    assert position.max() < 1e-3 and angle.max() < 0.01
    env.close()


def test_a_fit_on_more_movements_than_its_memory_keeps_both_phases_of_the_strategy():
    """Regression: a fit kept the newest ``memory`` movements, at 4000 movements (memory 1000) only
    the second phase's (the arm held at theta_0): 4.7 mm off on the UR5e. It keeps them spread now."""
    env = _env("ur5e", seed=2)
    ik = train(OffsetWristIK(memory=100), env, strategy="partially-overlapped", movements=300, random_state=2)
    position, angle, residual = _errors(ik, env)
    assert position.mean() < 1e-5 and angle.mean() < 1e-4 and residual.max() < 1e-3
    env.close()


def test_stored_starts_are_the_newest_distinct_halves():
    # Stored oldest first; the search starts from the newest distinct halves, not the first ones in sort order.
    rows = np.array([[0.3, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.0, 0.0], [0.2, 0.0, 0.0], [0.5, 0.0, 0.0]])
    np.testing.assert_array_equal(_newest_distinct(rows, 3), rows[[4, 3, 2]])
    np.testing.assert_array_equal(_newest_distinct(rows, 10), rows[[4, 3, 2, 1]])
