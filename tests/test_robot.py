"""The simulated robot: PyBullet against the analytic FK, perturbations, counting, bad input."""

import numpy as np
import pytest
from conftest import ADMISSIBLE_PERTURBATIONS, BREAKING_PERTURBATIONS

from ik_env import PUMA560, WORKSPACE_NAMES, Perturbation, PumaIKEnv, forward_kinematics, geodesic_angle, make_workspace
from ik_env.kinematics import frames

# PyBullet stores the geometry in float32: differences up to ~4e-8 m are its rounding.
POSITION_TOL, ORIENTATION_TOL = 1e-6, 1e-5


@pytest.fixture(scope="module")
def env():
    env = PumaIKEnv("full", cross_point_sensor=True)
    yield env
    env.close()


def _assert_matches_fk(env, q):
    observed = env.move(q)
    expected = forward_kinematics(env.geometry, q)
    assert np.max(np.linalg.norm(observed.position - expected.position, axis=1)) < POSITION_TOL
    assert np.max(geodesic_angle(observed.rotation, expected.rotation)) < ORIENTATION_TOL
    assert np.max(np.linalg.norm(observed.cross_point - expected.cross_point, axis=1)) < POSITION_TOL


@pytest.mark.parametrize("workspace", WORKSPACE_NAMES)
def test_pybullet_matches_analytic_fk_on_every_workspace(env, workspace, rng):
    env.robot.restart()
    _assert_matches_fk(env, make_workspace(workspace, PUMA560).sample(300, rng))


@pytest.mark.parametrize("kind", list(ADMISSIBLE_PERTURBATIONS) + list(BREAKING_PERTURBATIONS))
def test_pybullet_matches_analytic_fk_under_each_perturbation(env, kind, rng):
    perturbation = {**ADMISSIBLE_PERTURBATIONS, **BREAKING_PERTURBATIONS}[kind]
    env.robot.restart()
    env.perturb(perturbation)
    assert env.geometry == PUMA560.perturbed(perturbation)
    _assert_matches_fk(env, make_workspace("paper-psom", PUMA560).sample(200, rng))
    env.robot.restart()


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


def test_reload_with_new_links_is_not_the_cached_robot(env, rng):
    """Regression: PyBullet caches URDFs by file name and would return the old body."""
    env.robot.restart()
    q = make_workspace("paper-nn", PUMA560).sample(5, rng)
    before = env.move(q).position
    for _step in range(1, 4):
        env.perturb(Perturbation(a=[0, 0.01, 0, 0, 0, 0]))
        after = env.move(q).position
        assert np.min(np.linalg.norm(after - before, axis=1)) > 1e-3
        np.testing.assert_allclose(after, forward_kinematics(env.geometry, q).position, atol=POSITION_TOL)
        before = after
    assert env.geometry.a[1] == pytest.approx(PUMA560.a[1] + 0.03)
    env.robot.restart()


def test_geometry_change_keeps_joint_state(env):
    env.robot.restart()
    q = make_workspace("paper-nn", PUMA560).center + 0.1
    env.move(q)
    env.perturb(Perturbation(d=[0, 0, 0, 0.02, 0, 0]))
    np.testing.assert_array_equal(env.robot.joints, q)
    np.testing.assert_allclose(env.robot._arm.joints, q)
    env.robot.restart()


def test_movements_are_counted_per_row_and_true_pose_is_free(env, rng):
    env.robot.restart()
    env.move(np.zeros(6))
    env.move(make_workspace("paper-nn", PUMA560).sample(7, rng))
    env.true_pose(make_workspace("paper-nn", PUMA560).sample(50, rng))
    assert env.movements == 8
    env.robot.restart()
    assert env.movements == 0


def test_scheduled_perturbation_lands_at_its_movement_inside_a_batch(rng):
    shift = Perturbation(joint_offset=[0, 0.05, 0, 0, 0, 0])
    env = PumaIKEnv("paper-nn", perturbations=[(5, shift)])
    q = env.workspace.sample(10, rng)
    observed = env.move(q)
    nominal, shifted = forward_kinematics(PUMA560, q), forward_kinematics(PUMA560.perturbed(shift), q)
    np.testing.assert_allclose(observed.position[:5], nominal.position[:5], atol=POSITION_TOL)
    np.testing.assert_allclose(observed.position[5:], shifted.position[5:], atol=POSITION_TOL)
    assert env.perturbation == shift
    env.close()


def test_sensor_noise_has_the_requested_size(rng):
    env = PumaIKEnv("paper-nn", position_noise=1e-3, orientation_noise=1e-2)
    env.reset(seed=3)
    q = env.workspace.sample(2000, rng)
    observed, true = env.move(q), env.true_pose(q)
    assert np.std(observed.position - true.position) == pytest.approx(1e-3, rel=0.05)
    # A rotation vector with three N(0, s^2) components has RMS angle s * sqrt(3).
    angle = geodesic_angle(observed.rotation, true.rotation)
    assert np.sqrt(np.mean(angle**2)) == pytest.approx(1e-2 * np.sqrt(3), rel=0.05)
    env.close()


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
def test_bad_joints_are_rejected_and_nothing_moves(env, q, error, match):
    env.robot.restart()
    before = env.movements, env.robot.joints.copy()
    with pytest.raises(error, match=match):
        env.move(q)
    assert (env.movements, env.robot.joints.tolist()) == (before[0], before[1].tolist())
    env.move(np.zeros(6))  # still usable
    assert env.movements == before[0] + 1


def test_joints_outside_the_workspace_but_inside_the_limits_are_executed():
    env = PumaIKEnv("paper-nn")
    q = env.workspace.high + 0.2
    assert not env.workspace.contains(q)[0]
    np.testing.assert_allclose(env.move(q).position, forward_kinematics(PUMA560, q).position, atol=POSITION_TOL)
    env.close()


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
        PumaIKEnv("paper-nn", perturbations=schedule)


def test_perturb_needs_a_perturbation(env):
    with pytest.raises(TypeError, match="Perturbation"):
        env.perturb([0.1] * 6)


def test_close_releases_the_client():
    env = PumaIKEnv("paper-nn")
    env.close()
    assert not env.robot._arm.connected
    with pytest.raises(RuntimeError, match="closed"):
        env.move(np.zeros(6))
    env.close()  # twice is fine


def _rss_mb():
    with open("/proc/self/statm") as file:
        return int(file.read().split()[1]) * 4096 / 2**20


@pytest.mark.slow
def test_repeated_link_perturbations_do_not_grow_memory():
    """Regression: removeBody + loadURDF leaks shapes (6.5 MB per 1000 reloads measured here)."""
    env = PumaIKEnv("paper-nn")
    up, down = Perturbation(a=[0, 1e-4, 0, 0, 0, 0]), Perturbation(a=[0, -1e-4, 0, 0, 0, 0])
    for i in range(100):
        env.perturb(up if i % 2 else down)
    start = _rss_mb()
    for i in range(1000):
        env.perturb(up if i % 2 else down)
        env.move(env.workspace.center)
    assert _rss_mb() - start < 2.0
    env.close()
