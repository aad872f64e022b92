"""The exact decomposition's rows that the compiled operation hands back (``decomposition._branch_search``).

About one workspace pose in two thousand on ``paper-psom`` leaves the compiled operation: tau's
search needs scipy's trust region and the answer its second search over the arm's branches. The
kernels' searches answer those rows now; the answers must be the numpy path's to rounding (the
tolerances of ``tests/test_compiled.py``), without the numpy path being asked.
"""

import numpy as np
import pytest

from decomposition import _branch_search, _compiled, train
from ik_env import PUMA560, PumaIKEnv, forward_kinematics
from learners import exact_decomposition

pytest.importorskip("numba")
_kernels = _compiled.kernels()


@pytest.fixture(scope="module")
def handed_back():
    """The exact set-up of ``tests/test_compiled.py`` and the workspace poses its operation hands back."""
    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    ik = train(
        exact_decomposition(PUMA560.joint_limits), env, strategy="partially-overlapped", movements=64, random_state=0
    )
    poses = forward_kinematics(PUMA560, env.robot.workspace.sample(6000, np.random.default_rng(3))).to_array()
    env.close()
    _, arguments = _compiled._models(ik, ik._component_kernels())
    n = len(poses)
    status = np.empty(n, dtype=np.int8)
    _kernels.operation(poses, False, np.zeros((n, 6)), *arguments, np.empty((n, 6)), np.empty(n), status)
    back = np.flatnonzero(status == _kernels.FALL_BACK)
    assert len(back) >= 2  # rare, but these samples have some (3 of 6000 when written)
    return ik, poses[back]


def _numpy_path(ik, poses):
    compiled, _compiled.ENABLED = _compiled.ENABLED, False
    try:
        return ik.predict(poses, return_residual=True)
    finally:
        _compiled.ENABLED = compiled


def test_handed_back_rows_are_answered_by_the_kernels_as_by_the_numpy_path(handed_back, monkeypatch):
    ik, poses = handed_back
    slow, slow_residual = _numpy_path(ik, poses)
    searched = []
    least_squares = _branch_search.least_squares
    monkeypatch.setattr(_branch_search, "least_squares", lambda *a, **k: searched.append(1) or least_squares(*a, **k))

    def refuse(*args, **kwargs):
        raise AssertionError("the numpy path was asked")

    monkeypatch.setattr(_compiled, "numpy_answer", refuse)
    fast, fast_residual = ik.predict(poses, return_residual=True)
    single = np.vstack([ik.predict(poses[i : i + 1]) for i in range(len(poses))])
    assert searched  # the trust region's last resort ran, as on the numpy path
    np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast_residual, slow_residual, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(single, fast)
    assert np.all(fast_residual < 1e-6)  # the second search found the branch that reaches each pose


def test_a_hinted_query_and_one_outside_the_training_data_still_go_to_the_numpy_path(handed_back, monkeypatch):
    ik, poses = handed_back
    asked = []
    numpy_answer = _compiled.numpy_answer
    monkeypatch.setattr(_compiled, "numpy_answer", lambda *a: asked.append(len(a[1])) or numpy_answer(*a))
    far = poses[:1].copy()
    far[:, :3] += [3.0, 0.0, 0.0]
    with pytest.warns(UserWarning):  # far beyond the arm's reach: it fails its self-check
        ik.predict(far)
    hint = np.clip(np.zeros((1, 6)), *PUMA560.joint_limits.T)
    ik.predict(poses[:1], q_hint=hint)
    assert asked == [1, 1]
