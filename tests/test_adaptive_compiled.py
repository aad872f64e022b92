"""The compiled answers of ``AdaptiveIK`` and ``CalibratedIK`` against their numpy path, to rounding."""

import copy
from dataclasses import replace

import numpy as np
import pytest

from decomposition import SelfCheckError, train
from decomposition.validation import ROTATION_TOLERANCE, check_rotations
from ik_env import PUMA560, ROBOTS, Perturbation, PumaIKEnv, forward_kinematics, opw_structure
from ik_env.kernels import opw_arrays
from learners import (
    AdaptiveIK,
    CalibratedIK,
    _adaptive_fast,
    _adaptive_kernels,
    _calibrated_fast,
    _calibrated_kernels,
    _packed_kernels,
)
from learners._calibrated_model import beyond_reach, closed_form_starts, reach_sphere

# numba is a dependency, but the package keeps a numpy path for platforms without it
# (learners._calibrated_fast); every test here compares the kernels against that path, so without
# numba there is nothing to compare and the numpy path's own tests (test_adaptive.py) still run.
pytestmark = pytest.mark.skipif(
    not _adaptive_kernels.AVAILABLE, reason="numba is not installed: no compiled kernels to compare with the numpy path"
)

CHANGE = Perturbation(
    joint_offset=[0.0, 0.01, -0.01, 0.0, 0.02, 0.0],
    joint_compliance=[1e-5, 1e-5, 1e-5, 5e-5, 5e-5, 5e-5],
    payload=5.0,
)


@pytest.fixture(scope="module")
def trained():
    env = PumaIKEnv("paper-psom", perturbations=[(0, CHANGE)])
    env.reset(seed=0)
    ik = train(AdaptiveIK(PUMA560), env, strategy="standard", movements=40, random_state=0)
    robot = env.unwrapped.robot
    q = robot.workspace.sample(25, np.random.default_rng(3))
    X = robot.true_pose(q).to_array()
    env.close()
    return ik, X, q


def _both(function):
    """``function()`` by the compiled path, then by the numpy path."""
    enabled = _calibrated_fast.ENABLED
    try:
        _calibrated_fast.ENABLED = True
        compiled = function()
        _calibrated_fast.ENABLED = False
        numpy = function()
    finally:
        _calibrated_fast.ENABLED = enabled
    return compiled, numpy


def _assert_same(compiled, numpy, tolerance=1e-9):
    for a, b in zip(compiled, numpy, strict=True):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=tolerance)


def test_adaptive_answers_agree_with_the_numpy_path_alone_batched_and_with_a_hint(trained):
    ik, X, q = trained
    payload = np.full(len(X), 5.0)
    _assert_same(*_both(lambda: ik.predict(X, payload=payload, return_residual=True)))
    _assert_same(*_both(lambda: ik.predict(X[3:4], payload=payload[3:4], return_residual=True)))
    hint = np.clip(q + 0.05, PUMA560.joint_limits[:, 0], PUMA560.joint_limits[:, 1])
    _assert_same(*_both(lambda: ik.predict(X, payload=payload, q_hint=hint, return_residual=True)))
    joints, residual = ik.predict(X, payload=payload, return_residual=True)
    assert residual.max() < 1e-9  # the compiled answers reach the corrected model's pose
    pose = ik.predict_pose(joints, payload)
    assert np.abs(pose.position - X[:, :3]).max() < 1e-9


def test_calibrated_answers_agree_with_the_numpy_path(trained):
    ik, X, _ = trained
    calibration = ik.calibration_
    _assert_same(*_both(lambda: calibration.predict(X, return_residual=True)))
    # Hints on another branch (the nominal closed form's wrist flipped, inside the limits).
    solutions, _ = opw_structure(PUMA560).solve(X[:, :3], X[:, 3:].reshape(-1, 3, 3))
    other = np.clip(solutions[:, 4], PUMA560.joint_limits[:, 0], PUMA560.joint_limits[:, 1])
    _assert_same(*_both(lambda: (calibration.predict(X, q_hint=other),)))


def test_the_compiled_correction_is_layers_delta(trained):
    """Every term of layers 2 and 3 on, with random coefficients: the kernel's delta is the numpy one."""
    ik, _, _ = trained
    rng = np.random.default_rng(0)
    layers = replace(
        ik._layers,
        update=rng.normal(0.0, 1e-3, 48),
        structured=rng.normal(0.0, 1e-5, 90 + 12 * ik._layers.harmonics),
        correction=rng.normal(0.0, 1e-4, (3**6, 6)),
    )
    model = AdaptiveIK(PUMA560)
    vars(model).update(vars(ik), _layers=layers, _kernel_arrays=None)
    arrays = _adaptive_fast.model_arrays(model)
    assert arrays[4].all()  # every part is on
    q = rng.uniform(-2.0, 2.0, (20, 6))
    mass = rng.uniform(0.0, 10.0, 20)
    expected = layers.delta(q, mass)
    out = np.empty(6)
    for i in range(len(q)):
        _adaptive_kernels.delta(*arrays, float(model.length_scale), q[i], mass[i], out)
        np.testing.assert_allclose(out, expected[i], rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("name", ["puma560", "abb-irb2400", "kuka-kr6-r700", "fanuc-r2000ib-210f"])
def test_the_compiled_closed_form_is_the_opw_structure_s(name):
    arm = ROBOTS[name]
    structure = opw_structure(arm)
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (50, 6))
    pose = forward_kinematics(arm, q)
    expected, reachable = structure.solve(pose.position, pose.rotation)
    arrays = opw_arrays(structure)
    solutions, found = np.empty((8, 6)), np.empty(8, dtype=bool)
    for i in range(len(q)):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = pose.rotation[i], pose.position[i]
        _calibrated_kernels.opw_solve(arrays, T, solutions, found)
        np.testing.assert_array_equal(found, reachable[i])
        apart = np.angle(np.exp(1j * (solutions - expected[i])))
        assert np.abs(apart).max() < 1e-12


def test_a_query_out_of_reach_is_answered_by_the_numpy_path_alike(trained):
    ik, X, _ = trained
    far = X[:3].copy()
    far[1, :3] = [2.5, 0.0, 0.5]  # beyond the PUMA's reach
    calibration = ik.calibration_
    assert list(beyond_reach(calibration.calibrated_geometry_, far[:, :3])) == [False, True, False]
    # The kernel answers it (one closed-form start and the nearest sample's, no refinement).
    _, rest, refine, _ = _calibrated_fast.compiled_answers(calibration, far, None)
    assert len(rest) == len(refine) == 0
    _assert_same(*_both(lambda: calibration.predict(far, return_residual=True)))
    payload = np.full(3, 5.0)
    nan = AdaptiveIK(PUMA560, on_failure="nan")
    vars(nan).update({k: v for k, v in vars(ik).items() if k.endswith("_") or k in ("_layers", "_training")})
    answers = _both(lambda: nan.predict(far, payload=payload, return_residual=True))
    _assert_same(*[(np.nan_to_num(j, nan=99.0), r) for j, r in answers])
    assert np.isnan(answers[0][0][1]).all() and not np.isnan(answers[0][0][[0, 2]]).any()
    assert answers[0][1][1] > 0.1  # its self-check says how far it is
    strict = AdaptiveIK(PUMA560, on_failure="raise")
    vars(strict).update({k: v for k, v in vars(nan).items() if k != "on_failure"})
    with pytest.raises(SelfCheckError):
        strict.predict(far, payload=payload)


def test_the_reach_sphere_holds_every_pose_of_the_model(trained):
    ik, _, _ = trained
    geometry = ik.calibration_.calibrated_geometry_
    q = np.random.default_rng(4).uniform(PUMA560.joint_limits[:, 0], PUMA560.joint_limits[:, 1], (2000, 6))
    position = forward_kinematics(geometry, q).position
    assert not beyond_reach(geometry, position).any()
    centre, radius = reach_sphere(geometry)
    # Not a loose bound on the PUMA: its stretched arm comes within 20% of the radius.
    assert np.linalg.norm(position - centre, axis=1).max() > 0.8 * radius


def test_every_solution_agrees_with_the_numpy_path(trained):
    ik, X, _ = trained
    payload = np.full(len(X), 5.0)
    for compiled, numpy in (
        _both(lambda: ik.predict_all(X, payload=payload)),
        _both(lambda: ik.calibration_.predict_all(X)),
    ):
        np.testing.assert_array_equal(compiled.count, numpy.count)
        assert compiled.count.min() == 8  # every branch of the PUMA's paper-psom poses
        np.testing.assert_array_equal(compiled.inside_limits, numpy.inside_limits)
        np.testing.assert_allclose(compiled.joints, numpy.joints, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(compiled.residual, numpy.residual, rtol=0.0, atol=1e-12)


def test_a_refit_is_answered_by_its_own_model(trained):
    _, X, q = trained
    ik = CalibratedIK(PUMA560).fit(X[:12], q[:12])
    first = ik.predict(X[12:])
    moved = forward_kinematics(PUMA560, q)  # the nominal arm: other encoder offsets
    ik.fit(moved.to_array()[:12], q[:12])
    compiled, numpy = _both(lambda: ik.predict(moved.to_array()[12:]))
    np.testing.assert_allclose(compiled, numpy, rtol=0.0, atol=1e-9)
    assert np.abs(compiled - first).max() > 1e-3


def test_bad_input_is_refused_alike(trained):
    ik, X, q = trained
    hint = q.copy()
    hint[2, 1] = np.nan
    enabled = _calibrated_fast.ENABLED
    messages = []
    for path in (True, False):
        _calibrated_fast.ENABLED = path
        try:
            with pytest.raises(ValueError, match="q_hint") as hint_error:
                ik.predict(X, payload=np.full(len(X), 5.0), q_hint=hint)
            with pytest.raises(ValueError, match="X") as shape_error:
                ik.calibration_.predict(X[:, :11])
        finally:
            _calibrated_fast.ENABLED = enabled
        messages.append((str(hint_error.value), str(shape_error.value)))
    assert messages[0] == messages[1]


def _bad_inputs(X, q):
    tilted = X[:2].copy()
    tilted[1, 3] += 1e-3  # no rotation matrix
    nan = X[:2].copy()
    nan[0, 5] = np.nan
    beyond = q[:2].copy()
    beyond[1, 2] = 10.0  # outside joint 3's limits
    return [
        (nan, None, None),
        (tilted, None, None),
        (X[:2, :11], None, None),
        (X[:2].astype(str), None, None),
        (X[:2], np.zeros((2, 5)), None),
        (X[:2], np.full((2, 6), np.nan), None),
        (X[:2], beyond, None),
        (X[:2], "joints", None),
        (X[:2], None, [-1.0, 0.0]),
        (X[:2], None, np.zeros(3)),
        (tilted, np.zeros((3, 6)), None),  # X is refused first, on both paths
        (X[:2], np.zeros((3, 6)), [-1.0, 0.0]),  # then the hint
    ]


@pytest.mark.parametrize("case", range(12))
def test_both_paths_refuse_the_same_inputs_with_the_same_error(trained, case):
    ik, X, q = trained
    X, hint, payload = _bad_inputs(X, q)[case]
    enabled = _calibrated_fast.ENABLED
    errors = []
    for path in (True, False):
        _calibrated_fast.ENABLED = path
        try:
            with pytest.raises((TypeError, ValueError)) as error:
                ik.predict(X, payload=payload, q_hint=hint)
        finally:
            _calibrated_fast.ENABLED = enabled
        errors.append((type(error.value), str(error.value)))
    assert errors[0] == errors[1]


def test_a_valid_query_takes_one_compiled_call_and_answers_as_the_numpy_path(trained):
    ik, X, q = trained
    payload = np.full(1, 5.0)
    hint = np.clip(q[4:5] + 0.05, PUMA560.joint_limits[:, 0], PUMA560.joint_limits[:, 1])
    for given in (None, hint):
        fast = _adaptive_fast.fast_answers(ik, X[4:5], payload, given)
        assert fast is not None
        numpy = _both(lambda given=given: ik.predict(X[4:5], payload=payload, q_hint=given, return_residual=True))[1]
        _assert_same(fast, numpy)
    # A list, or a hint the numpy checks refuse, is left to those checks.
    assert _adaptive_fast.fast_answers(ik, X[4:5].tolist(), payload, None) is None
    assert _adaptive_fast.fast_answers(ik, X[4:5], payload, np.full((1, 6), np.nan)) is None


def test_a_rotation_block_near_the_tolerance_is_judged_by_the_numpy_check(trained):
    ik, X, _ = trained
    payload = np.full(1, 5.0)
    # R diag(1 + s, 1 - s, 1): |R^T R - I| = 2 s + s^2 just inside the tolerance, det 1 - s^2.
    s = np.sqrt(1.0 + (1.0 - 5e-7) * ROTATION_TOLERANCE) - 1.0
    near = X[6:7].copy()
    near[0, 3:] = (near[0, 3:].reshape(3, 3) * [1.0 + s, 1.0 - s, 1.0]).reshape(9)
    check_rotations(near)  # the numpy check accepts it
    assert not _packed_kernels.proper_rotations(near, ROTATION_TOLERANCE)
    assert _adaptive_fast.fast_answers(ik, near, payload, None) is None
    # Both paths answer it (no start reaches a block that is no rotation: which answer each keeps
    # then is not compared here).
    for joints in _both(lambda: ik.predict(near, payload=payload)):
        assert np.isfinite(joints).all()
    # The kernel's check never accepts what the numpy one refuses (errors around the tolerance).
    rng = np.random.default_rng(5)
    blocks = np.repeat(X[:1], 2000, axis=0)
    blocks[:, 3:] += rng.normal(0.0, 1.0, (2000, 9)) * ROTATION_TOLERANCE * rng.uniform(0.0, 2.0, (2000, 1))
    for row in blocks:
        if _packed_kernels.proper_rotations(row[None], ROTATION_TOLERANCE):
            check_rotations(row[None])  # raises if the numpy check refuses it


def test_the_compiled_starts_are_the_numpy_path_s(trained):
    """The closed form's starts in the same order (on the nominal solutions), each corrected alike."""
    ik, X, _ = trained
    calibration = ik.calibration_
    model, settings = _calibrated_fast.search_arrays(calibration)
    low, high, inset, corrections = settings[1], settings[2], settings[3], settings[7]
    geometry = (calibration.closed_form_, calibration.nominal, calibration.calibrated_geometry_)
    expected, usable = closed_form_starts(
        *geometry, calibration.training_range_, calibration._joint_tree, X, low, high, inset
    )
    starts = np.empty((16, 6))
    for i in range(len(X)):
        T = np.eye(4)
        T[:3, 3], T[:3, :3] = X[i, :3], X[i, 3:].reshape(3, 3)
        found = _calibrated_kernels.closed_form_starts(*model[:5], T, low, high, inset, corrections, starts)
        np.testing.assert_array_equal(found, usable[i])
        np.testing.assert_allclose(starts[usable[i]], expected[i][usable[i]], rtol=0.0, atol=1e-12)


def test_a_refitted_adaptive_ik_is_answered_by_its_new_model(trained):
    ik, X, q = trained
    ik = copy.deepcopy(ik)
    payload = np.full(len(X), 5.0)
    first = ik.predict(X, payload=payload)
    packed = _adaptive_fast.packed_model(ik)
    ik.fit(forward_kinematics(PUMA560, q).to_array(), q)  # the nominal arm, unloaded: another model
    assert _adaptive_fast.packed_model(ik) is not packed
    compiled, numpy = _both(lambda: ik.predict(X, payload=payload))
    np.testing.assert_allclose(compiled, numpy, rtol=0.0, atol=1e-9)
    assert np.abs(compiled - first).max() > 1e-3
