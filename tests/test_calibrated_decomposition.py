"""Learning the decomposition from a prior arm (decomposition.residual_prior) and from the calibrated model
(learners.CalibratedDecomposition)."""

import pickle
from argparse import ArgumentTypeError, Namespace

import numpy as np
import pytest
from oracles import NumpyPuma
from sklearn.base import clone

from comparison.experiments import calibration
from comparison.perturbations import PERTURBATIONS
from decomposition import DecomposedIK, Records, evaluate, train
from decomposition.residual_prior import CONVERGED, PriorComponent, check_prior
from ik_env import (
    PUMA560,
    ROBOTS,
    Perturbation,
    cross_point,
    forward_kinematics,
    make_workspace,
    opw_structure,
    orientation_five,
)
from learners import CalibratedDecomposition, CalibratedIK, residual_decomposition

WORKSPACE = make_workspace("paper-psom", PUMA560)
THETA0 = WORKSPACE.center[:3]
# Near the PUMA but no OPW arm: axes 2 and 3 not parallel (1 mrad), the wrist axes 10 um apart, and
# a geometric change on top, as a calibrated model under sensor noise.
SKEWED = PUMA560.perturbed(
    Perturbation(
        alpha=[0.0, 1e-3, 0.0, 0.0, 0.0, 0.0],
        a=[0.0, 0.03, 0.0, 1e-5, 0.0, 0.0],
        joint_offset=[0.04, 0.05, -0.04, 0.03, 0.0, 0.0],
        tool_translation=[0.02, 0.0, 0.03],
        tool_rotation=[0.0, 0.12, 0.0],
    )
)


def _wrapped(angles):
    return np.angle(np.exp(1j * angles))


def _nearest(candidates, truth):
    """The candidate (n, 3) nearest each true row (n, 3), and its distance (n,) rad."""
    distance = np.linalg.norm(_wrapped(candidates - truth[:, None]), axis=2)
    return candidates[np.arange(len(truth)), distance.argmin(axis=1)], distance.min(axis=1)


@pytest.fixture(scope="module")
def joints():
    return WORKSPACE.sample(300, np.random.default_rng(11))


def test_the_skewed_prior_has_no_closed_form_of_its_own():
    # What the prior's components are for: without the Newton steps there would be no inverse.
    assert opw_structure(SKEWED) is None
    assert SKEWED.wrist_offset > 5e-6


def test_the_prior_inverse_components_invert_its_forward_ones_to_1e10(joints):
    theta, nu = joints[:, :3], joints[:, 3:]
    tau_forward = PriorComponent(SKEWED, "tau_forward", THETA0, nominal=PUMA560)
    centres = tau_forward(theta)[:, 0]
    candidates = PriorComponent(SKEWED, "tau", THETA0, nominal=PUMA560)(centres)
    assert candidates.shape == (300, 4, 3)
    found, distance = _nearest(candidates, theta)
    assert distance.max() < 1e-9
    assert np.abs(tau_forward(found)[:, 0] - centres).max() <= CONVERGED
    for orientation in ("five", "matrix"):
        phi0_forward = PriorComponent(SKEWED, "phi0_forward", THETA0, orientation, nominal=PUMA560)
        features = phi0_forward(nu)[:, 0]
        candidates = PriorComponent(SKEWED, "phi0", THETA0, orientation, nominal=PUMA560)(features)
        assert candidates.shape == (300, 2, 3)
        found, distance = _nearest(candidates, nu)
        assert distance.max() < 1e-9, orientation
        assert np.abs(phi0_forward(found)[:, 0] - features).max() <= CONVERGED


def test_every_prior_candidate_reaches_its_point_where_the_prior_reaches_it(joints):
    # Not only the true configuration's: the other branches are refined on the prior too, and a
    # point the nominal arm cannot reach (the prior's link 2 is 30 mm longer) is still inverted.
    tau_forward = PriorComponent(SKEWED, "tau_forward", THETA0, nominal=PUMA560)
    centres = tau_forward(joints[:, :3])[:, 0]
    candidates = PriorComponent(SKEWED, "tau", THETA0, nominal=PUMA560)(centres)
    reached = np.linalg.norm(tau_forward(candidates.reshape(-1, 3))[:, 0] - np.repeat(centres, 4, axis=0), axis=1)
    assert np.median(reached) <= CONVERGED
    assert (reached.reshape(300, 4) <= CONVERGED).all(axis=1).mean() > 0.9


def test_the_prior_forward_components_are_its_own_kinematics(joints):
    theta, nu = joints[:, :3], joints[:, 3:]
    n = len(joints)
    at_theta0 = np.hstack([np.broadcast_to(THETA0, (n, 3)), nu])
    reference = forward_kinematics(SKEWED, at_theta0).rotation
    omega0 = PriorComponent(SKEWED, "omega0", THETA0, nominal=PUMA560)(theta)[:, 0].reshape(n, 3, 3)
    np.testing.assert_allclose(omega0 @ forward_kinematics(SKEWED, joints).rotation, reference, atol=1e-12)
    inverse = PriorComponent(SKEWED, "phi0_inverse", THETA0, nominal=PUMA560)(nu)[:, 0]
    np.testing.assert_allclose(inverse, reference.reshape(n, 9), atol=1e-12)
    features = PriorComponent(SKEWED, "phi0_forward", THETA0, nominal=PUMA560)(nu)[:, 0]
    np.testing.assert_allclose(features, orientation_five(reference), atol=1e-12)
    # tau's output: the prior's wrist centre with the wrist at zero, a function of theta alone.
    centre = PriorComponent(SKEWED, "tau_forward", THETA0, nominal=PUMA560)(theta)[:, 0]
    np.testing.assert_allclose(centre, cross_point(SKEWED, np.hstack([theta, np.zeros((n, 3))])), atol=1e-12)


def test_a_spherical_priors_cross_point_is_its_wrist_centre_at_every_wrist_angle(joints):
    prior = PUMA560.perturbed(PERTURBATIONS["link length"])
    centre = PriorComponent(prior, "tau_forward", THETA0, nominal=PUMA560)(joints[:, :3])[:, 0]
    np.testing.assert_allclose(centre, cross_point(prior, joints), atol=1e-12)


@pytest.mark.parametrize("kind", sorted(PERTURBATIONS))
@pytest.mark.parametrize("movements", [6, 12])
def test_on_the_arm_that_is_the_prior_the_decomposition_needs_no_correction(kind, movements):
    robot = NumpyPuma(PERTURBATIONS[kind], workspace="paper-psom")
    ik = DecomposedIK(residual=True, residual_prior=robot.geometry)
    train(ik, robot, strategy="partially-overlapped", movements=movements, random_state=0)
    # Every correction the 1-NN components answer is rounding: the prior is the robot.
    q = WORKSPACE.sample(300, np.random.default_rng(1))
    reference = forward_kinematics(robot.geometry, np.hstack([np.broadcast_to(ik.theta0_, (300, 3)), q[:, 3:]]))
    inputs = {
        "tau": cross_point(robot.geometry, q),
        "omega0": q[:, :3],
        "phi0": orientation_five(reference.rotation),
        "phi0_inverse": q[:, 3:],
    }
    for name, X in inputs.items():
        assert np.abs(getattr(ik, f"{name}_").estimator_.predict(X)).max() < 1e-12, name
    result = evaluate(ik, robot, n_queries=200, random_state=5)
    assert result.position_mean < 1e-6  # mm
    assert result.orientation_mean < 1e-9  # rad


def test_the_nominal_prior_answers_as_the_nominal_arm():
    # The PUMA as its own prior: the same answers as residual learning from it.
    robot = NumpyPuma(PERTURBATIONS["encoder shift"], workspace="paper-psom")
    queries = forward_kinematics(robot.geometry, WORKSPACE.sample(50, np.random.default_rng(2))).to_array()
    answers = []
    for prior in (None, PUMA560):
        ik = train(
            DecomposedIK(residual=True, residual_prior=prior),
            NumpyPuma(PERTURBATIONS["encoder shift"], workspace="paper-psom"),
            strategy="partially-overlapped",
            movements=40,
            random_state=3,
        )
        answers.append(ik.predict(queries))
    np.testing.assert_allclose(answers[0], answers[1], atol=1e-9)


def test_a_prior_far_from_the_nominal_arm_is_refused_naming_it():
    with pytest.raises(ValueError, match="residual_prior 'kuka-kr6-r700' is not near the nominal arm 'puma560'"):
        check_prior(ROBOTS["kuka-kr6-r700"], PUMA560, THETA0)
    robot = NumpyPuma(workspace="paper-psom")
    ik = DecomposedIK(residual=True, residual_prior=ROBOTS["fanuc-r2000ib-210f"])
    with pytest.raises(ValueError, match="residual_prior 'fanuc-r2000ib-210f' is not near"):
        train(ik, robot, strategy="partially-overlapped", movements=12, random_state=0)
    assert not hasattr(ik, "tau_")


def test_bad_prior_settings_are_clear_errors():
    robot = NumpyPuma(workspace="paper-psom")
    with pytest.raises(ValueError, match="residual_prior='puma560' needs residual=True"):
        train(DecomposedIK(residual_prior=PUMA560), robot, strategy="partially-overlapped", movements=12)
    with pytest.raises(ValueError, match="residual_prior"):
        train(
            DecomposedIK(residual=True, residual_prior="puma560"), robot, strategy="partially-overlapped", movements=12
        )
    with pytest.raises(TypeError, match=r"residual_prior must be an ik_env\.ArmGeometry, got str"):
        check_prior("puma560", PUMA560, THETA0)
    with pytest.raises(ValueError, match="residual_prior needs a nominal arm with a closed-form IK"):
        check_prior(ROBOTS["ur5"], ROBOTS["ur5"], THETA0)
    with pytest.raises(ValueError, match="kind must be one of"):
        PriorComponent(SKEWED, "omega", THETA0, nominal=PUMA560)


# --- learners.CalibratedDecomposition ---------------------------------------------------------------


def _trained(kind="bent gripper", movements=12, seed=0, **params):
    robot = NumpyPuma(PERTURBATIONS[kind], workspace="paper-psom")
    ik = train(
        CalibratedDecomposition(PUMA560, **params),
        robot,
        strategy="partially-overlapped",
        movements=movements,
        random_state=seed,
    )
    return ik, robot


@pytest.fixture(scope="module")
def calibrated_1nn():
    return _trained(decomposition=DecomposedIK(residual=True))


def test_the_calibrated_decomposition_is_exact_on_a_geometric_change_from_12_movements(calibrated_1nn):
    ik, robot = calibrated_1nn
    assert ik.movements_ == 12
    assert isinstance(ik.calibration_, CalibratedIK)
    assert ik.decomposition_.residual_prior is ik.calibrated_geometry_
    assert ik.decomposition_.nominal_geometry is PUMA560
    result = evaluate(ik, robot, n_queries=200, random_state=5)
    assert result.position_mean < 1e-6  # mm: the calibrated arm is the robot, to the fit's rounding
    assert result.orientation_mean < 1e-9


@pytest.fixture(scope="module")
def calibrated_exact():
    return _trained(movements=64, seed=1)


def test_its_pose_and_self_check_are_the_calibrated_arms(calibrated_exact):
    # The exact basis's forward models (a 1-NN tau has none: its pose and self-check are NaN).
    ik, robot = calibrated_exact
    q = WORKSPACE.sample(40, np.random.default_rng(4))
    truth = forward_kinematics(robot.geometry, q)
    pose = ik.predict_pose(q)
    assert np.abs(pose.position - truth.position).max() < 1e-9  # m
    answers, residual = ik.predict(truth.to_array(), return_residual=True)
    assert answers.shape == (40, 6)
    assert np.nanmax(residual) < 1e-9  # m
    assert np.abs(forward_kinematics(robot.geometry, answers).position - truth.position).max() < 1e-9


def test_with_the_exact_basis_it_is_the_nominal_residual_decomposition_once_the_basis_is_determined(
    calibrated_exact,
):
    # 64 movements determine the kinematic basis: either prior is then in its span, and the fit the same.
    ik, robot = calibrated_exact
    nominal = train(
        residual_decomposition(PUMA560.joint_limits),
        NumpyPuma(PERTURBATIONS["bent gripper"], workspace="paper-psom"),
        strategy="partially-overlapped",
        movements=64,
        random_state=1,
    )
    q = WORKSPACE.sample(30, np.random.default_rng(6))
    mine, theirs = ik.predict_pose(q), nominal.predict_pose(q)
    np.testing.assert_allclose(mine.position, theirs.position, atol=1e-9)
    np.testing.assert_allclose(mine.rotation, theirs.rotation, atol=1e-9)
    # Both reach every query; from the calibration's starts a few answers take the other wrist flip.
    queries = forward_kinematics(robot.geometry, q)
    for answers in (ik.predict(queries.to_array()), nominal.predict(queries.to_array())):
        assert np.abs(forward_kinematics(robot.geometry, answers).position - queries.position).max() < 1e-9


def test_same_seed_same_result_and_it_clones_and_pickles(calibrated_1nn):
    first, robot = calibrated_1nn
    again, _ = _trained(decomposition=DecomposedIK(residual=True))
    queries = forward_kinematics(robot.geometry, WORKSPACE.sample(20, np.random.default_rng(8))).to_array()
    np.testing.assert_array_equal(first.predict(queries), again.predict(queries))
    np.testing.assert_array_equal(first.calibration_.parameters_, again.calibration_.parameters_)
    restored = pickle.loads(pickle.dumps(first))
    np.testing.assert_array_equal(restored.predict(queries), first.predict(queries))
    assert clone(first).get_params()["nominal"] == PUMA560


def test_new_records_recalibrate_and_refit_on_all():
    ik, robot = _trained(movements=12, decomposition=DecomposedIK(residual=True))
    before, first = ik.calibrated_geometry_, ik._records
    q = WORKSPACE.sample(8, np.random.default_rng(9))
    new = Records.observed(q, robot.move(q))
    ik.partial_fit_records(new)
    assert ik.movements_ == 20
    assert ik.calibration_.movements_ == 20
    assert ik.calibrated_geometry_ is not before
    assert ik.decomposition_.residual_prior is ik.calibrated_geometry_
    # As a fit on all the records at once (the calibration continued from its estimate instead of the nominal).
    again = CalibratedDecomposition(PUMA560, decomposition=DecomposedIK(residual=True))
    again.fit_records(
        Records.concatenate([first, new]), reference=np.hstack(ik.decomposition_.references(WORKSPACE.center))
    )
    queries = forward_kinematics(robot.geometry, WORKSPACE.sample(30, np.random.default_rng(6))).to_array()
    np.testing.assert_allclose(ik.predict(queries), again.predict(queries), atol=1e-8)


def test_bad_input_is_refused_and_a_failed_fit_changes_nothing(calibrated_1nn):
    robot = NumpyPuma(workspace="paper-psom")
    with pytest.raises(ValueError, match="decomposition must be a residual decomposition"):
        train(
            CalibratedDecomposition(PUMA560, decomposition=DecomposedIK()),
            robot,
            strategy="partially-overlapped",
            movements=12,
        )
    with pytest.raises(ValueError, match=r"decomposition\.residual_prior must be None"):
        CalibratedDecomposition(PUMA560, decomposition=DecomposedIK(residual=True, residual_prior=PUMA560)).references(
            WORKSPACE.center
        )
    with pytest.raises(ValueError, match="nominal"):
        CalibratedDecomposition("puma560").references(WORKSPACE.center)
    with pytest.raises(TypeError, match=r"records must be decomposition\.Records, got ndarray"):
        CalibratedDecomposition(PUMA560).fit_records(np.zeros((12, 6)))
    fitted = clone(calibrated_1nn[0])
    vars(fitted).update(vars(calibrated_1nn[0]))
    kept = (fitted.calibration_, fitted.decomposition_, fitted.calibrated_geometry_)
    q = WORKSPACE.sample(12, np.random.default_rng(1))
    pose = forward_kinematics(PUMA560, q)
    position = pose.position.copy()
    position[3] = np.nan
    bad = Records.observed(q, type(pose)(position, pose.rotation, pose.cross_point))
    with pytest.raises(ValueError):
        fitted.fit_records(bad)
    assert (fitted.calibration_, fitted.decomposition_, fitted.calibrated_geometry_) == kept


def test_the_calibration_experiment_runs_the_calibrated_prior_learners_at_the_budgets_given():
    names = ("calibrated residual exact", "calibrated residual 1-NN")
    assert isinstance(calibration.make_learner(names[0]), CalibratedDecomposition)
    assert calibration.make_learner(names[1]).decomposition.get_params()["residual"] is True
    options = Namespace(
        quick=False, seeds=1, learners=[*names, "residual exact"], kinds=["bent gripper"], budgets=[6, 1000]
    )
    specs = calibration.specs(options)
    assert {(s["learner"], s["movements"]) for s in specs} == {
        (n, m) for n in (*names, "residual exact") for m in (6, 1000)
    }
    default = calibration.specs(Namespace(quick=False, seeds=1, learners=["residual exact"], kinds=["bent gripper"]))
    assert max(s["movements"] for s in default) == calibration.RESIDUAL_EXACT_UP_TO


def test_fit_on_arbitrary_samples_calibrates_then_fits_the_decomposition_on_them():
    robot = NumpyPuma(PERTURBATIONS["encoder shift"], workspace="paper-psom")
    q = WORKSPACE.sample(30, np.random.default_rng(12))
    ik = CalibratedDecomposition(PUMA560, decomposition=DecomposedIK(residual=True))
    ik.fit(forward_kinematics(robot.geometry, q).to_array(), q)
    assert ik.movements_ == 30
    assert ik.calibration_.position_rms_ < 1e-9  # m: the calibrated arm is the robot
    assert ik.decomposition_.residual_prior is ik.calibrated_geometry_
    with pytest.raises(ValueError, match="partial_fit_records continues a fit_records fit"):
        ik.partial_fit_records(Records.observed(q[:5], robot.move(q[:5])))


@pytest.mark.parametrize("text", ["0", "-6"])
def test_a_budget_that_is_no_positive_number_of_movements_is_refused(text):
    with pytest.raises(ArgumentTypeError, match=f"a budget is a positive number of movements, got '{text}'"):
        calibration._budget(text)


@pytest.mark.parametrize("movements", [6, 12])
def test_from_the_calibrations_starts_the_exact_basis_is_exact_from_few_movements(movements):
    # The exact basis's searches from its few training samples miss most queries; from the calibration's
    # answers its forward models (the calibrated arm, corrections of rounding) reach every one.
    ik, robot = _trained(movements=movements)
    result = evaluate(ik, robot, n_queries=200, random_state=5)
    assert result.position_mean < 1e-6  # mm
    assert result.success_rate == 1.0
    queries = forward_kinematics(robot.geometry, WORKSPACE.sample(20, np.random.default_rng(3))).to_array()
    _, residual = ik.predict(queries, return_residual=True)
    assert residual.max() < 1e-9  # m: the decomposition's own self-check
    hint = ik.calibration_.predict(queries)
    np.testing.assert_array_equal(ik.predict(queries), ik.decomposition_.predict(queries, q_hint=hint))
