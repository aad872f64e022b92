"""The compiled kernels of the exact decomposition (``decomposition._kernels``) against its numpy path.

Both paths must give the same answers to rounding, and refuse the same inputs with the same
errors. The searches stop on steps of 1e-12 rad; near the wrist's singularity (joint 5 near 0) the
minimum is flat along joints 4 + 6, so the last bit of a sum in another order moves the answer
along it: 1.5e-10 rad at most measured over these queries, at the same residual (1e-12 m). Hence
the tolerance of 1e-9 rad on the joints, and 1e-12 m on the self-checks. Timings are the
benchmark's (``benchmarks/bench_latency.py``), never asserted here.
"""

import numpy as np
import pytest

from decomposition import DecomposedIK, _compiled, train
from decomposition._compiled_solutions import compiled_solutions
from ik_env import PUMA560, PumaIKEnv, forward_kinematics, geodesic_angle, project_to_so3, trig_basis
from learners import exact_decomposition, residual_decomposition

pytest.importorskip("numba")
_JOINTS = 1e-9  # rad (the module's docstring)
_kernels = _compiled.kernels()
from decomposition._nearest_kernels import _nearest, nearest_operation  # noqa: E402 (numba is there: importorskip)


@pytest.fixture(scope="module")
def exact():
    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    ik = train(
        exact_decomposition(PUMA560.joint_limits), env, strategy="partially-overlapped", movements=64, random_state=0
    )
    joints = env.robot.workspace.sample(80, np.random.default_rng(1))
    env.close()
    return ik, joints, forward_kinematics(PUMA560, joints).to_array()


@pytest.fixture(scope="module")
def nearest():
    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    ik = train(DecomposedIK(), env, strategy="partially-overlapped", movements=400, random_state=0)
    poses = forward_kinematics(PUMA560, env.robot.workspace.sample(80, np.random.default_rng(1))).to_array()
    env.close()
    return ik, poses


def _numpy_path(ik, *args, method="predict", **kwargs):
    compiled, _compiled.ENABLED = _compiled.ENABLED, False
    try:
        return getattr(ik, method)(*args, **kwargs)
    finally:
        _compiled.ENABLED = compiled


def _statuses(ik, poses, hint=None):
    kind, (frame, tau, omega0, phi0, phi0_inverse) = _compiled._models(ik, ik._component_kernels())
    assert kind == "exact"
    n = len(poses)
    status = np.empty(n, dtype=np.int8)
    hints = np.zeros((n, 6)) if hint is None else hint
    _kernels.operation(
        poses, hint is not None, hints, frame, tau, omega0, phi0, phi0_inverse, np.empty((n, 6)), np.empty(n), status
    )
    return status


def test_the_compiled_path_answers_as_the_numpy_path(exact):
    ik, _, poses = exact
    status = _statuses(ik, poses)
    assert (status == _kernels.ANSWERED).mean() > 0.9  # the kernels, not the fallback, answered them
    fast, fast_residual = ik.predict(poses, return_residual=True)
    slow, slow_residual = _numpy_path(ik, poses, return_residual=True)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=_JOINTS)
    np.testing.assert_allclose(fast_residual, slow_residual, rtol=0, atol=1e-12)
    assert np.all(fast_residual < 1e-6)  # the exact set-up's answers, 1e-4 mm class
    single = np.vstack([ik.predict(poses[i : i + 1]) for i in range(10)])
    np.testing.assert_array_equal(single, fast[:10])  # one row alone is computed as in the batch


def test_with_a_hint_too(exact):
    ik, joints, poses = exact
    hint = joints + np.random.default_rng(2).uniform(-0.05, 0.05, joints.shape)
    limits = ik.nominal_geometry_.joint_limits
    hint = np.clip(hint, limits[:, 0], limits[:, 1])  # a hint must lie inside the joint limits
    assert (_statuses(ik, poses, hint) == _kernels.ANSWERED).mean() > 0.9
    fast, fast_residual = ik.predict(poses, q_hint=hint, return_residual=True)
    slow, slow_residual = _numpy_path(ik, poses, q_hint=hint, return_residual=True)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=_JOINTS)
    np.testing.assert_allclose(fast_residual, slow_residual, rtol=0, atol=1e-12)


def test_rows_the_kernels_hand_back_are_answered_by_the_numpy_path(exact):
    ik, _, poses = exact
    far = poses[:3].copy()
    far[:, :3] += [3.0, 0.0, 0.0]  # outside the training data: the numpy path clips them
    mixed = np.vstack([far, poses[:5]])
    status = _statuses(ik, mixed)
    assert np.all(status[:3] == _kernels.FALL_BACK) and np.all(status[3:] == _kernels.ANSWERED)
    with pytest.warns(UserWarning):  # the far poses fail their self-check, on both paths
        fast = ik.predict(mixed)
    with pytest.warns(UserWarning):
        slow = _numpy_path(ik, mixed)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=_JOINTS)


def _bad_inputs(poses):
    tilted = poses[:2].copy()
    tilted[1, 3] += 1e-3  # no rotation matrix
    nan = poses[:2].copy()
    nan[0, 5] = np.nan
    infinite = poses[:2].copy()
    infinite[1, 0] = np.inf  # a position: the kernels read it, validate_data refuses it
    return [
        (nan, None),
        (infinite, None),
        (tilted, None),
        (poses[:2, :11], None),
        (poses[:2].astype(str), None),
        (poses[:2], np.zeros((2, 5))),
        (poses[:2], np.full((2, 6), np.nan)),
        (poses[:2], "joints"),
        (tilted, np.zeros((3, 6))),  # X is refused first, on both paths
    ]


@pytest.mark.parametrize("method", ["predict", "predict_all"])
@pytest.mark.parametrize("case", range(9))
def test_both_paths_refuse_the_same_inputs_with_the_same_error(exact, case, method):
    ik, _, poses = exact
    X, hint = _bad_inputs(poses)[case]
    with pytest.raises((TypeError, ValueError)) as fast:
        getattr(ik, method)(X, q_hint=hint)
    with pytest.raises((TypeError, ValueError)) as slow:
        _numpy_path(ik, X, q_hint=hint, method=method)
    assert type(fast.value) is type(slow.value)
    assert str(fast.value) == str(slow.value)


def test_a_component_refitted_in_place_is_seen(exact):
    ik, _, poses = exact
    before = ik.predict(poses[:4])
    linear = ik.omega0_.steps[-1][1]
    original = linear.coef_
    try:
        # A replaced array (not a uniform scale, which the projection onto SO(3) would undo): rebuilt.
        linear.coef_ = original + 1e-3 * np.random.default_rng(4).normal(size=original.shape)
        np.testing.assert_allclose(ik.predict(poses[:4]), _numpy_path(ik, poses[:4]), rtol=0, atol=_JOINTS)
        assert np.abs(ik.predict(poses[:4]) - before).max() > 1e-6
    finally:
        linear.coef_ = original


def test_the_arguments_are_kept_while_their_sources_stand(exact, nearest):
    for ik in (exact[0], nearest[0]):
        cache = ik._component_kernels()
        first = _compiled._models(ik, cache)
        assert _compiled._models(ik, cache) is first  # every source read again, none changed: not rebuilt
        ik.tool_offset_ = ik.tool_offset_.copy()  # an equal array, another object: rebuilt
        assert _compiled._models(ik, cache) is not first


def test_the_kernels_compute_what_their_numpy_originals_do():
    rng = np.random.default_rng(3)
    coef, intercept = rng.normal(size=(5, 125)), rng.normal(size=5)
    q = rng.uniform(-3, 3, 3)
    f, J = np.empty(5), np.empty((5, 3))
    _kernels.basis_model(q, 2, coef, intercept, f, J, *_kernels.workspace(5, 2)[2])
    np.testing.assert_allclose(f, coef @ trig_basis(q[None], 2)[0] + intercept, rtol=1e-12, atol=1e-12)
    step = 1e-6
    for j in range(3):
        shifted = q.copy()
        shifted[j] += step
        ahead = coef @ trig_basis(shifted[None], 2)[0] + intercept
        np.testing.assert_allclose(J[:, j], (ahead - f) / step, rtol=1e-4, atol=1e-4)
    R = np.empty((3, 3))
    for M in [project_to_so3(rng.normal(size=(3, 3)))[0] + 1e-7 * rng.normal(size=(3, 3)), rng.normal(size=(3, 3))]:
        M = M if np.linalg.det(M) > 0 else -M
        assert _kernels.project_to_so3(M, R)
        np.testing.assert_allclose(R, project_to_so3(M)[0], rtol=0, atol=1e-13)
    reflection = np.diag([1.0, 1.0, -1.0]) @ project_to_so3(rng.normal(size=(3, 3)))[0]
    assert not _kernels.project_to_so3(reflection, R)  # det < 0: left to the numpy path's SVD
    A, B = project_to_so3(rng.normal(size=(2, 3, 3)))
    assert _kernels.geodesic_angle(A, B) == pytest.approx(geodesic_angle(A, B)[0], abs=1e-14)


def test_the_nearest_neighbour_decomposition_answers_as_its_numpy_path(nearest):
    ik, poses = nearest
    kind, arguments = _compiled._models(ik, ik._component_kernels())
    assert kind == "nearest"
    n = len(poses)
    status = np.empty(n, dtype=np.int8)
    nearest_operation(poses, *arguments, np.empty((n, 6)), np.empty(n), status)
    assert (status == _kernels.ANSWERED).mean() > 0.9
    # One pose at a time: the kernels answer up to _NEAREST_ROWS rows, a larger batch goes to cKDTree.
    answers = [ik.predict(pose[None], return_residual=True) for pose in poses]
    fast, fast_residual = np.vstack([a[0] for a in answers]), np.concatenate([a[1] for a in answers])
    slow, slow_residual = _numpy_path(ik, poses, return_residual=True)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-12)  # the same stored samples
    assert np.isnan(fast_residual).all() and np.isnan(slow_residual).all()  # no forward model: no self-check
    with pytest.raises(ValueError) as fast_error:
        ik.predict(poses[:1], q_hint=np.zeros(5))
    with pytest.raises(ValueError) as slow_error:
        _numpy_path(ik, poses[:1], q_hint=np.zeros(5))
    assert str(fast_error.value) == str(slow_error.value)


def test_the_residual_decomposition_answers_as_its_numpy_path(exact):
    poses = exact[2]
    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    ik = train(
        residual_decomposition(PUMA560.joint_limits), env, strategy="partially-overlapped", movements=64, random_state=0
    )
    env.close()
    assert (_statuses(ik, poses) == _kernels.ANSWERED).mean() > 0.9  # its folded linear models, compiled
    fast, fast_residual = ik.predict(poses, return_residual=True)
    slow, slow_residual = _numpy_path(ik, poses, return_residual=True)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=_JOINTS)
    np.testing.assert_allclose(fast_residual, slow_residual, rtol=0, atol=1e-12)


def test_the_nearest_search_finds_the_first_nearest_row_as_brute_force_does():
    rng = np.random.default_rng(3)
    inputs = np.round(rng.normal(size=(500, 3)), 1)  # coarse: many equal column-0 values and tied distances
    inputs[250:300] = inputs[:50]  # duplicated rows: the first of them is the answer
    outputs = np.arange(500, dtype=np.float64)[:, None]
    order = np.argsort(inputs[:, 0], kind="stable")
    model = (inputs, outputs, np.zeros(3), np.ones(3), np.zeros(1), np.ones(1), inputs[order, 0].copy(), order)
    out = np.empty(1)
    for x in np.vstack([rng.normal(size=(300, 3)), inputs[:50], [[50.0, 0.0, 0.0], [-50.0, 0.0, 0.0]]]):
        _nearest(model, x, out)
        distances = np.sum((inputs - x) ** 2, axis=1)
        assert out[0] == np.flatnonzero(distances == distances.min())[0]


@pytest.mark.parametrize("hinted", [False, True])
def test_every_solution_by_the_kernels_is_the_numpy_paths(exact, hinted):
    ik, joints, poses = exact
    assert _compiled.compiled_solvers(ik, ik._component_kernels()) is not None  # the numpy path's searches
    hint = joints[:20] if hinted else None
    assert compiled_solutions(ik, poses[:20], hint, ik._component_kernels()) is not None  # all in one kernel
    fast = ik.predict_all(poses[:20], q_hint=hint)
    slow = _numpy_path(ik, poses[:20], q_hint=hint, method="predict_all")
    np.testing.assert_array_equal(fast.count, slow.count)
    assert fast.count.min() == 8
    turned = np.angle(np.exp(1j * (fast.joints - slow.joints)))
    np.testing.assert_allclose(turned, 0.0, rtol=0, atol=_JOINTS)
    # Both searches end at the same roots, by different steps: answers apart by up to _JOINTS rad (the
    # flat wrist direction) reach the pose with residuals apart by up to that times the arm's 1 m reach.
    np.testing.assert_allclose(fast.residual, slow.residual, rtol=0, atol=_JOINTS * 1.0)
    np.testing.assert_array_equal(fast.inside_limits, slow.inside_limits)
