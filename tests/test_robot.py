"""The simulated robot: PyBullet against the analytic FK, perturbations, counting, noise, bad input."""

import numpy as np
import pytest

from conftest import ADMISSIBLE_PERTURBATIONS, BREAKING_PERTURBATIONS
from ik_env import (
    PUMA560,
    WORKSPACE_NAMES,
    Perturbation,
    SimulatedRobot,
    forward_kinematics,
    geodesic_angle,
    make_workspace,
)
from ik_env.kinematics import frames

# PyBullet stores the geometry in float32: differences up to ~4e-8 m are its rounding.
POSITION_TOL, ORIENTATION_TOL = 1e-6, 1e-5


@pytest.fixture(scope="module")
def robot():
    robot = SimulatedRobot(workspace="full", cross_point_sensor=True)
    yield robot
    robot.close()


def _assert_matches_fk(robot, q):
    observed = robot.move(q)
    expected = forward_kinematics(robot.geometry, q)
    assert np.max(np.linalg.norm(observed.position - expected.position, axis=1)) < POSITION_TOL
    assert np.max(geodesic_angle(observed.rotation, expected.rotation)) < ORIENTATION_TOL
    assert np.max(np.linalg.norm(observed.cross_point - expected.cross_point, axis=1)) < POSITION_TOL


@pytest.mark.parametrize("workspace", WORKSPACE_NAMES)
def test_pybullet_matches_analytic_fk_on_every_workspace(robot, workspace, rng):
    robot.restart()
    _assert_matches_fk(robot, make_workspace(workspace, PUMA560).sample(300, rng))


@pytest.mark.parametrize("kind", list(ADMISSIBLE_PERTURBATIONS) + list(BREAKING_PERTURBATIONS))
def test_pybullet_matches_analytic_fk_under_each_perturbation(robot, kind, rng):
    perturbation = {**ADMISSIBLE_PERTURBATIONS, **BREAKING_PERTURBATIONS}[kind]
    robot.restart()
    robot.perturb(perturbation)
    assert robot.geometry == PUMA560.perturbed(perturbation)
    _assert_matches_fk(robot, make_workspace("paper-psom", PUMA560).sample(200, rng))
    robot.restart()


def _wrist_axes_miss_distance(geometry, q):
    """Largest distance between pairs of the axes of joints 4, 5, 6 (m)."""
    T = frames(geometry, q)
    axes = [(T[:, i, :3, 3], T[:, i, :3, 2]) for i in (3, 4, 5)]  # joint i+1 turns about z_i
    worst = 0.0
    for j in range(3):
        for k in range(j + 1, 3):
            (p1, u1), (p2, u2) = axes[j], axes[k]
            normal = np.cross(u1, u2)
            norm = np.linalg.norm(normal, axis=1)
            parallel = norm < 1e-9
            gap = np.abs(np.einsum("ij,ij->i", p2 - p1, normal)) / np.where(parallel, 1.0, norm)
            gap[parallel] = np.linalg.norm(np.cross(p2 - p1, u1), axis=1)[parallel]
            worst = max(worst, float(gap.max()))
    return worst


@pytest.mark.parametrize("kind", ADMISSIBLE_PERTURBATIONS)
def test_cross_point_condition_holds_under_admissible_perturbations(kind, rng):
    q = make_workspace("paper-psom", PUMA560).sample(100, rng)
    q[:, 4] = np.where(np.abs(q[:, 4]) < 0.1, 0.5, q[:, 4])  # keep clear of the wrist singularity
    assert _wrist_axes_miss_distance(PUMA560.perturbed(ADMISSIBLE_PERTURBATIONS[kind]), q) < 1e-12


@pytest.mark.parametrize("kind", BREAKING_PERTURBATIONS)
def test_cross_point_condition_fails_under_a4_and_d5(kind, rng):
    q = make_workspace("paper-psom", PUMA560).sample(100, rng)
    q[:, 4] = np.where(np.abs(q[:, 4]) < 0.1, 0.5, q[:, 4])
    assert _wrist_axes_miss_distance(PUMA560.perturbed(BREAKING_PERTURBATIONS[kind]), q) > 1e-3


def test_reload_with_new_links_is_not_the_cached_robot(robot, rng):
    """Regression: PyBullet caches URDFs by file name and would return the old body."""
    robot.restart()
    q = make_workspace("paper-nn", PUMA560).sample(5, rng)
    before = robot.move(q).position
    for _step in range(1, 4):
        robot.perturb(Perturbation(a=[0, 0.01, 0, 0, 0, 0]))
        after = robot.move(q).position
        assert np.min(np.linalg.norm(after - before, axis=1)) > 1e-3
        np.testing.assert_allclose(after, forward_kinematics(robot.geometry, q).position, atol=POSITION_TOL)
        before = after
    assert robot.geometry.a[1] == pytest.approx(PUMA560.a[1] + 0.03)
    robot.restart()


def test_geometry_change_keeps_joint_state(robot):
    robot.restart()
    q = make_workspace("paper-nn", PUMA560).center + 0.1
    robot.move(q)
    robot.perturb(Perturbation(d=[0, 0, 0, 0.02, 0, 0]))
    np.testing.assert_array_equal(robot.joints, q)
    np.testing.assert_allclose(robot._arm.joints, q)
    robot.restart()


def test_movements_are_counted_per_row_and_true_pose_is_free(robot, rng):
    robot.restart()
    robot.move(np.zeros(6))
    robot.move(make_workspace("paper-nn", PUMA560).sample(7, rng))
    robot.true_pose(make_workspace("paper-nn", PUMA560).sample(50, rng))
    assert robot.movements == 8
    robot.restart()
    assert robot.movements == 0


def test_scheduled_perturbation_lands_at_its_movement_inside_a_batch(rng):
    shift = Perturbation(joint_offset=[0, 0.05, 0, 0, 0, 0])
    robot = SimulatedRobot(perturbations=[(5, shift)])
    q = robot.workspace.sample(10, rng)
    observed = robot.move(q)
    nominal, shifted = forward_kinematics(PUMA560, q), forward_kinematics(PUMA560.perturbed(shift), q)
    np.testing.assert_allclose(observed.position[:5], nominal.position[:5], atol=POSITION_TOL)
    np.testing.assert_allclose(observed.position[5:], shifted.position[5:], atol=POSITION_TOL)
    assert robot.perturbation == shift
    robot.close()


def test_sensor_noise_has_the_requested_size(rng):
    robot = SimulatedRobot(position_noise=1e-3, orientation_noise=1e-2, rng=3)
    q = robot.workspace.sample(2000, rng)
    observed, true = robot.move(q), robot.true_pose(q)
    assert np.std(observed.position - true.position) == pytest.approx(1e-3, rel=0.05)
    # A rotation vector with three N(0, s^2) components has RMS angle s * sqrt(3).
    angle = geodesic_angle(observed.rotation, true.rotation)
    assert np.sqrt(np.mean(angle**2)) == pytest.approx(1e-2 * np.sqrt(3), rel=0.05)
    robot.close()


def test_defaults_resolve_the_workspace_and_start_at_its_centre():
    robot = SimulatedRobot()
    assert robot.nominal_geometry is PUMA560 and robot.geometry == PUMA560
    assert robot.workspace.name == "paper-nn"
    np.testing.assert_array_equal(robot.joints, robot.workspace.center)
    assert robot.movements == 0 and robot.perturbation.is_zero and not robot.cross_point_sensor
    assert isinstance(robot.np_random, np.random.Generator)
    np.testing.assert_allclose(robot.last_pose.position, forward_kinematics(PUMA560, robot.joints).position, atol=1e-6)
    robot.close()


def test_workspace_and_home_can_be_given():
    box = make_workspace("paper-psom", PUMA560)
    home = box.low + 0.1
    robot = SimulatedRobot(workspace=box, home=home)
    assert robot.workspace is box
    np.testing.assert_array_equal(robot.joints, home)
    robot.move(box.center)
    robot.restart()
    np.testing.assert_array_equal(robot.joints, home)
    robot.close()
    robot = SimulatedRobot(workspace=(box.low, box.high))
    np.testing.assert_array_equal(robot.workspace.low, box.low)
    robot.close()


def test_move_without_rng_draws_from_np_random_and_a_seed_replays_it(rng):
    q = make_workspace("paper-nn", PUMA560).sample(20, rng)
    noise = {"position_noise": 1e-3, "orientation_noise": 1e-3, "cross_point_sensor": True}
    first, again, other = (SimulatedRobot(**noise, rng=seed) for seed in (5, 5, 6))
    a, b, c = first.move(q), again.move(q), other.move(q)
    for field in ("position", "rotation", "cross_point"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert not np.array_equal(a.position, c.position)
    # The generator is used, not copied: moving draws from the very object given.
    given = np.random.default_rng(9)
    first.np_random = given
    explicit = other.move(q, np.random.default_rng(9))
    np.testing.assert_array_equal(first.move(q).position, explicit.position)
    assert first.np_random is given
    for robot in (first, again, other):
        robot.close()


def test_noise_free_robot_ignores_the_generator():
    robot = SimulatedRobot(rng=0)
    state = robot.np_random.bit_generator.state
    robot.move(robot.workspace.center)
    assert robot.np_random.bit_generator.state == state
    robot.close()


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"nominal_geometry": "puma"}, TypeError, r"nominal_geometry must be an ik_env\.DHGeometry"),
        ({"workspace": "paper"}, ValueError, "workspace must be one of"),
        ({"workspace": 3}, TypeError, "workspace must be one of"),
        ({"home": np.full(6, 4.0)}, ValueError, r"home\[0, 0\].*outside the joint limits"),
        ({"home": np.zeros((2, 6))}, ValueError, "home must be one joint vector"),
        ({"home": np.zeros(5)}, ValueError, r"home must have shape \(6,\)"),
        ({"position_noise": -1.0}, ValueError, "position_noise"),
        ({"orientation_noise": True}, ValueError, "orientation_noise"),
        ({"rng": "seed"}, TypeError, r"rng must be a numpy\.random\.Generator, an int seed or None"),
        ({"rng": -1}, ValueError, "rng as a seed must be >= 0"),
        ({"perturbations": 5}, TypeError, "sequence of"),
    ],
)
def test_bad_constructor_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        SimulatedRobot(**kwargs)


@pytest.mark.parametrize("value", ["no", 1, 0.0, None])
def test_a_cross_point_sensor_that_is_not_a_bool_is_refused(value):
    # bool(value) would switch the sensor on for "no": the robot refuses what the env refuses.
    with pytest.raises(TypeError, match=rf"cross_point_sensor must be a bool \(True or False\), got {value!r}"):
        SimulatedRobot(cross_point_sensor=value)


def test_a_numpy_bool_switches_the_cross_point_sensor():
    robot = SimulatedRobot(cross_point_sensor=np.True_)
    assert robot.cross_point_sensor is True and robot.move(robot.workspace.center).cross_point is not None
    robot.close()


def test_bad_generators_are_rejected(robot):
    with pytest.raises(TypeError, match=r"np_random must be a numpy\.random\.Generator"):
        robot.np_random = 3
    before = robot.movements
    with pytest.raises(TypeError, match=r"rng must be a numpy\.random\.Generator or None"):
        robot.move(np.zeros(6), rng=np.random.RandomState(0))
    assert robot.movements == before


@pytest.mark.parametrize(
    ("q", "error", "match"),
    [
        (np.full(6, np.nan), ValueError, "q must be finite"),
        ([0.0, 0.0, np.inf, 0, 0, 0], ValueError, "q must be finite"),
        (np.zeros((3, 5)), ValueError, r"shape \(6,\) or \(n, 6\)"),
        (np.zeros((2, 2, 6)), ValueError, r"shape \(6,\) or \(n, 6\)"),
        ("home", TypeError, "numeric"),
        ([0.0, 0.0, 0.0, 0.0, np.radians(120.0), 0.0], ValueError, r"q\[0, 4\].*outside the joint limits"),
    ],
)
def test_bad_joints_are_rejected_and_nothing_moves(robot, q, error, match):
    robot.restart()
    before = robot.movements, robot.joints.copy()
    with pytest.raises(error, match=match):
        robot.move(q)
    assert (robot.movements, robot.joints.tolist()) == (before[0], before[1].tolist())
    robot.move(np.zeros(6))  # still usable
    assert robot.movements == before[0] + 1


def test_joints_outside_the_workspace_but_inside_the_limits_are_executed():
    robot = SimulatedRobot(workspace="paper-nn")
    q = robot.workspace.high + 0.2
    assert not robot.workspace.contains(q)[0]
    np.testing.assert_allclose(robot.move(q).position, forward_kinematics(PUMA560, q).position, atol=POSITION_TOL)
    robot.close()


@pytest.mark.parametrize(
    ("schedule", "error", "match"),
    [
        ([(-1, Perturbation())], ValueError, "non-negative int"),
        ([(1.5, Perturbation())], ValueError, "non-negative int"),
        ([(3, {"a": 1})], TypeError, "Perturbation"),
        ([3], ValueError, r"\(movement_index, Perturbation\) pairs"),
        (5, TypeError, "sequence of"),
    ],
)
def test_malformed_schedules_are_rejected(schedule, error, match):
    with pytest.raises(error, match=match):
        SimulatedRobot(perturbations=schedule)


def test_perturb_needs_a_perturbation(robot):
    with pytest.raises(TypeError, match="Perturbation"):
        robot.perturb([0.1] * 6)


def test_close_releases_the_client():
    robot = SimulatedRobot()
    robot.close()
    assert not robot._arm.connected
    with pytest.raises(RuntimeError, match="closed"):
        robot.move(np.zeros(6))
    robot.close()  # twice is fine


def _rss_mb():
    with open("/proc/self/statm") as file:
        return int(file.read().split()[1]) * 4096 / 2**20


@pytest.mark.slow
def test_repeated_link_perturbations_do_not_grow_memory():
    """Regression: removeBody + loadURDF leaks shapes (6.5 MB per 1000 reloads measured here)."""
    robot = SimulatedRobot()
    up, down = Perturbation(a=[0, 1e-4, 0, 0, 0, 0]), Perturbation(a=[0, -1e-4, 0, 0, 0, 0])
    for i in range(100):
        robot.perturb(up if i % 2 else down)
    start = _rss_mb()
    for i in range(1000):
        robot.perturb(up if i % 2 else down)
        robot.move(robot.workspace.center)
    assert _rss_mb() - start < 2.0
    robot.close()
