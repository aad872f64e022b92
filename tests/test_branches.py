"""tau's inconsistent answers searched again on the arm's other branches (decomposition.branches)."""

import numpy as np
import pytest

from decomposition import DecomposedIK, _compiled, branches, evaluate, train
from decomposition.branches import TOLERANCE, box_starts, search_branches
from ik_env import PUMA560, PumaIKEnv
from learners import exact_decomposition


@pytest.fixture(scope="module")
def exact():
    env = PumaIKEnv("paper-psom", position_noise=0.0, orientation_noise=0.0)
    env.reset(seed=2)
    ik = train(
        exact_decomposition(PUMA560.joint_limits), env, strategy="partially-overlapped", movements=400, random_state=2
    )
    yield ik, env
    env.close()


def _first_answers(fitted, cross, position, rotation, theta, nu, omega0, rows, starts):
    return theta, nu, fitted.check(theta, nu, position, rotation, omega0)[0]


def test_an_answer_on_a_branch_the_wrist_cannot_complete_is_searched_again(exact, monkeypatch):
    ik, env = exact
    after = evaluate(ik, env, n_queries=400, random_state=3)
    # The exact experiment's run at 400 movements, seed 2: one query 5.6 mm off before the second search.
    assert after.position_mm.max() < 1e-3 and after.orientation_rad.max() < 1e-5
    assert after.n_outside_limits == 0
    with monkeypatch.context() as patch:
        patch.setattr(branches, "search_branches", _first_answers)
        patch.setattr(_compiled, "ENABLED", False)  # the kernels' second search too (tests/test_handed_back.py)
        patch.setattr(ik, "on_failure", "nan")
        X = env.unwrapped.robot.true_pose(
            env.unwrapped.robot.workspace.sample(400, np.random.default_rng(3))
        ).to_array()
        first = ik.predict(X)
        patch.setattr(ik, "on_failure", "warn")
        with pytest.warns(UserWarning, match="miss their pose"):
            before = evaluate(ik, env, n_queries=400, random_state=3)
    # The first answers' self-check fails exactly where the robot says they are off.
    assert np.isnan(first).any(axis=1).sum() == (before.position_mm > 1.0).sum() >= 1
    assert before.position_mm.max() > 1.0  # the test can fail: without it that query is millimetres off


def test_the_answers_kept_are_the_consistent_ones(exact):
    ik, env = exact
    queries = env.unwrapped.robot.true_pose(env.unwrapped.robot.workspace.sample(400, np.random.default_rng(3)))
    answers, residual = ik.predict(queries.to_array(), return_residual=True)
    angle = ik.fitted_decomposition().consistency(answers[:, :3], answers[:, 3:], queries.rotation)
    assert angle.max() < TOLERANCE
    assert np.all(residual < 1e-6)  # exact components: the self-check sees the answers are right


def test_a_learner_that_does_not_search_answers_as_before():
    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    ik = train(DecomposedIK(), env, strategy="partially-overlapped", movements=200, random_state=0)
    X = env.unwrapped.robot.true_pose(env.unwrapped.robot.workspace.sample(50, np.random.default_rng(2))).to_array()
    first, residual = ik.predict(X, return_residual=True)
    fitted = ik.fitted_decomposition()
    rotation = X[:, 3:].reshape(-1, 3, 3)
    theta, nu, again = search_branches(
        fitted,
        X[:, :3] - rotation @ ik.tool_offset_,
        X[:, :3],
        rotation,
        first[:, :3],
        first[:, 3:],
        fitted.rotation_to_reference(first[:, :3]),
        np.ones(50, bool),
        box_starts(ik.joint_low_[:3], ik.joint_high_[:3]),
    )
    np.testing.assert_array_equal(np.hstack([theta, nu]), first)
    # 1-NN's tau has no forward model: no position self-check, so no residual at all.
    assert np.isnan(residual).all() and np.isnan(again).all()
    env.close()
