"""Non-geometric errors of the simulated robot: compliance under gravity and payload, periodic
joint errors, thermal growth; their bad input, composition, and the untouched zero case."""

import numpy as np
import pytest

from ik_env import PUMA560, Perturbation, PumaIKEnv, SimulatedRobot, forward_kinematics, make_workspace
from ik_env.errors import GRAVITY, PUMA560_MASSES, LinkMasses, default_masses, periodic_error, thermal_scale
from ik_env.geometry import MAX_JOINT_COMPLIANCE, MAX_PAYLOAD
from ik_env.kinematics import frames

CENTRE = make_workspace("paper-psom", PUMA560).center
COMPLIANCE = np.array([1e-5, 1e-5, 2e-5, 5e-5, 5e-5, 5e-5])  # rad/(N m): 1e5 N m/rad on the big joints


def _hand_torques(q, payload=0.0, masses=PUMA560_MASSES):
    """Motor torques holding the PUMA still at ``q`` (6,): sum over the links beyond each joint of
    z_j . ((c_i - o_j) x m_i g up), from the analytic frames, in numpy."""
    world = frames(PUMA560, q)[0]  # (7, 4, 4): frame 0 .. 6
    centres = [world[i + 1, :3, :3] @ masses.center_of_mass[i] + world[i + 1, :3, 3] for i in range(6)]
    weights = [masses.mass[i] * GRAVITY for i in range(6)]
    centres.append(world[6, :3, 3])  # the payload at the flange (no tool)
    weights.append(payload * GRAVITY)
    torques = np.zeros(6)
    for j in range(6):
        axis, origin = world[j, :3, 2], world[j, :3, 3]
        for i in range(j, 7):
            torques[j] += axis @ np.cross(centres[i] - origin, [0.0, 0.0, weights[i]])
    return torques


@pytest.fixture
def compliant():
    robot = SimulatedRobot(workspace="paper-psom", perturbations=[(0, Perturbation(joint_compliance=COMPLIANCE))])
    yield robot
    robot.close()


@pytest.mark.parametrize("payload", [0.0, 2.0, 5.0])
def test_gravity_torques_agree_with_a_hand_computation(payload):
    robot = SimulatedRobot(workspace="paper-psom", perturbations=[(0, Perturbation(payload=payload))])
    q = CENTRE + np.radians([10.0, 20.0, -15.0, 30.0, 40.0, 0.0])  # every link off its symmetric pose
    pybullet_torques = robot._arm.gravity_torques(q[None])[0]
    np.testing.assert_allclose(pybullet_torques, _hand_torques(q, payload), atol=1e-4)  # float32 geometry
    assert abs(pybullet_torques[1]) > 10.0  # the shoulder carries tens of N m: the test is not vacuous
    robot.close()


def test_deflection_is_compliance_times_torque(compliant):
    q = CENTRE
    deflection = compliant.true_joints(q)[0] - q
    # One fixed-point step beyond the first torque: the torques change by ~1e-3 of themselves.
    np.testing.assert_allclose(deflection, -COMPLIANCE * _hand_torques(q), rtol=5e-3, atol=1e-9)
    # Against the converged fixed point (20 steps), the robot's two torque evaluations are within 1e-8 rad.
    converged = q.copy()
    for _ in range(20):
        converged = q - COMPLIANCE * compliant._arm.gravity_torques(converged[None])[0]
    np.testing.assert_allclose(deflection, converged - q, atol=1e-8)
    # The observed pose is the deflected arm's.
    observed = compliant.move(q)
    np.testing.assert_allclose(observed.position, forward_kinematics(PUMA560, q + deflection).position, atol=1e-6)
    assert np.linalg.norm(observed.position - forward_kinematics(PUMA560, q).position) > 1e-4


def test_payload_changes_the_deflection_mid_run(compliant):
    schedule = [(0, Perturbation(joint_compliance=COMPLIANCE)), (2, Perturbation(payload=5.0))]
    robot = SimulatedRobot(workspace="paper-psom", perturbations=[*schedule, (4, Perturbation(payload=-5.0))])
    poses = robot.move(np.tile(CENTRE, (6, 1)))
    robot.close()
    sag = np.linalg.norm(poses.position - poses.position[0], axis=1)
    # Reloading the body rounds its geometry to float32 again: 1e-8 m, not a deflection.
    assert sag[1] == 0.0 and sag[4] < 1e-7 and sag[5] < 1e-7
    assert 1e-4 < sag[2] < 1e-2  # 5 kg at the flange moves it a fraction of a millimetre or more
    assert sag[3] == sag[2]
    with_payload = -COMPLIANCE * _hand_torques(CENTRE, 5.0)
    without = -COMPLIANCE * _hand_torques(CENTRE)
    np.testing.assert_allclose(compliant.true_joints(CENTRE)[0] - CENTRE, without, rtol=5e-3, atol=1e-9)
    compliant.perturb(Perturbation(payload=5.0))
    np.testing.assert_allclose(
        compliant.true_joints(CENTRE)[0] - CENTRE, with_payload, rtol=5e-3, atol=1e-8
    )  # 4e-9 rad: joint 5 sags, joint 4 then holds a little


def test_periodic_errors_reproduce_their_formula(rng):
    amplitude = rng.uniform(1e-5, 1e-4, (6, 2))
    phase = rng.uniform(-np.pi, np.pi, (6, 2))
    robot = SimulatedRobot(
        workspace="full", perturbations=[(0, Perturbation(periodic_amplitude=amplitude, periodic_phase=phase))]
    )
    q = make_workspace("full", PUMA560).sample(50, rng)
    expected = q + amplitude[:, 0] * np.sin(q + phase[:, 0]) + amplitude[:, 1] * np.sin(2 * q + phase[:, 1])
    np.testing.assert_allclose(robot.true_joints(q), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.move(q).position, forward_kinematics(PUMA560, expected).position, atol=1e-6)
    np.testing.assert_allclose(robot.true_pose(q).position, forward_kinematics(PUMA560, expected).position, atol=1e-12)
    robot.close()


def test_periodic_errors_add_as_phasors(rng):
    q = rng.uniform(-3, 3, (20, 6))
    p1 = Perturbation(periodic_amplitude=np.full((6, 2), 2e-5), periodic_phase=np.full((6, 2), 0.4))
    p2 = Perturbation(periodic_amplitude=np.full((6, 2), 3e-5), periodic_phase=np.full((6, 2), -1.1))
    total = p1 + p2
    summed = sum(periodic_error(q, p.periodic_amplitude, p.periodic_phase) for p in (p1, p2))
    np.testing.assert_allclose(periodic_error(q, total.periodic_amplitude, total.periodic_phase), summed, atol=1e-18)
    assert p1 + Perturbation() == p1


def test_thermal_growth_follows_its_curve_with_the_movement_count():
    growth, tau = 2e-4, 40.0
    robot = SimulatedRobot(
        workspace="paper-psom",
        perturbations=[(0, Perturbation(thermal_growth=growth, thermal_time_constant=tau))],
        cross_point_sensor=True,
    )
    nominal = forward_kinematics(PUMA560, CENTRE)
    poses = np.concatenate(
        [robot.move(np.tile(CENTRE, (50, 1))).position, robot.move(np.tile(CENTRE, (50, 1))).position]
    )
    ratio = np.linalg.norm(poses, axis=1) / np.linalg.norm(nominal.position)
    curve = 1 + growth * (1 - np.exp(-np.arange(100) / tau))
    np.testing.assert_allclose(ratio, curve, rtol=1e-7)  # PyBullet's float32 geometry
    np.testing.assert_allclose(thermal_scale(np.arange(100), growth, tau), curve, rtol=1e-15)
    saturated = robot.true_pose(CENTRE).position / nominal.position
    np.testing.assert_allclose(saturated, 1 + growth * (1 - np.exp(-100 / tau)), rtol=1e-12)
    robot.close()


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"joint_compliance": [1e-5] * 5}, ValueError, "joint_compliance must have shape"),
        ({"joint_compliance": [np.nan] * 6}, ValueError, "joint_compliance must be finite"),
        ({"joint_compliance": ["a"] * 6}, TypeError, "joint_compliance"),
        ({"payload": [1.0, 2.0]}, ValueError, "payload must have shape"),
        ({"payload": True}, TypeError, "payload"),
        ({"payload": np.inf}, ValueError, "payload must be finite"),
        ({"periodic_amplitude": np.full((6, 2), -1e-5)}, ValueError, "periodic_amplitude must be >= 0"),
        ({"periodic_amplitude": np.zeros(6)}, ValueError, "periodic_amplitude must have shape"),
        ({"periodic_phase": np.full((6, 2), 0.1)}, ValueError, "periodic_phase is set where"),
        ({"periodic_amplitude": np.full((6, 2), 1e3)}, ValueError, "periodic_amplitude"),
        ({"thermal_growth": "1e-4"}, TypeError, "thermal_growth"),
        ({"thermal_time_constant": -1.0}, ValueError, "thermal_time_constant must be >= 0"),
        # Once unbounded: a 1e6 kg payload deflected the PUMA's joints by 60-80 rad.
        ({"payload": 1e6}, ValueError, r"payload = 1e\+06 kg is beyond the 10000 kg bound"),
        ({"payload": -2e4}, ValueError, "payload.*kg"),
        ({"joint_compliance": [0, 0, 0, 0, 2e-3, 0]}, ValueError, r"joint_compliance\[4\] = 0.002 rad/\(N m\)"),
        ({"joint_compliance": [1e5] * 6}, ValueError, "inverse of a stiffness"),
    ],
)
def test_bad_nongeometric_input_names_the_argument(kwargs, error, match):
    with pytest.raises(error, match=match):
        Perturbation(**kwargs)


def test_the_largest_legal_payload_and_compliance_are_values_and_their_sums_bounded():
    largest = Perturbation(payload=MAX_PAYLOAD, joint_compliance=np.full(6, MAX_JOINT_COMPLIANCE))
    with pytest.raises(ValueError, match="payload"):
        largest + Perturbation(payload=1.0)  # totals are sums: a schedule cannot pass the bound either
    with pytest.raises(ValueError, match=r"joint_compliance\[0\]"):
        largest + Perturbation(joint_compliance=[1e-5] * 6)


def test_a_sag_beyond_the_bound_is_refused_before_anything_moves():
    # Both at their bounds, the PUMA's joints would turn by tens of radians: refused, with the numbers.
    largest = Perturbation(payload=MAX_PAYLOAD, joint_compliance=np.full(6, MAX_JOINT_COMPLIANCE))
    with pytest.raises(ValueError, match=r"sag by up to \d+(\.\d+)? rad under gravity"):
        SimulatedRobot(perturbations=[(0, largest)])
    robot = SimulatedRobot(workspace="paper-psom")
    before = robot.move(CENTRE).position
    with pytest.raises(ValueError, match=r"expected at most 0\.1 rad"):
        robot.perturb(largest)
    np.testing.assert_array_equal(robot.move(CENTRE).position, before)
    # The calibration experiment's stiff arm with 5 kg is far inside (about 0.03 rad by the bound).
    robot.perturb(Perturbation(joint_compliance=[1e-5, 1e-5, 1e-5, 5e-5, 5e-5, 5e-5], payload=5.0))
    robot.close()


@pytest.mark.parametrize(
    ("perturbation", "match"),
    [
        (Perturbation(payload=-1.0), "negative total payload"),
        (Perturbation(joint_compliance=[-1e-5, 0, 0, 0, 0, 0]), "negative total joint_compliance"),
        (Perturbation(thermal_growth=0.5), "thermal_growth"),
    ],
)
def test_bad_totals_are_refused_and_change_nothing(perturbation, match):
    robot = SimulatedRobot(workspace="paper-psom")
    before = robot.move(CENTRE).position
    with pytest.raises(ValueError, match=match):
        robot.perturb(perturbation)
    assert robot.perturbation == Perturbation()
    np.testing.assert_array_equal(robot.move(CENTRE).position, before)
    with pytest.raises(ValueError, match=match):
        SimulatedRobot(perturbations=[(3, perturbation)])
    robot.close()


def test_different_time_constants_do_not_add_and_masses_are_checked():
    with pytest.raises(ValueError, match="thermal_time_constant"):
        Perturbation(thermal_growth=1e-4, thermal_time_constant=10) + Perturbation(thermal_time_constant=20)
    with pytest.raises(TypeError, match="masses"):
        SimulatedRobot(masses=[1.0] * 6)
    with pytest.raises(ValueError, match=r"LinkMasses.mass must be >= 0"):
        LinkMasses(mass=[-1.0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="density"):
        default_masses(PUMA560, density=0.0)


def test_nongeometric_errors_compose_with_a_geometric_perturbation_and_each_other(rng):
    geometric = Perturbation(joint_offset=[0.01, -0.02, 0.0, 0.0, 0.01, 0.0], a=[0.0, 0.002, 0.0, 0.0, 0.0, 0.0])
    amplitude = np.full((6, 2), 3e-5)
    periodic = Perturbation(periodic_amplitude=amplitude, periodic_phase=np.full((6, 2), 0.2))
    heavy = Perturbation(joint_compliance=COMPLIANCE, payload=2.0)
    robot = SimulatedRobot(workspace="paper-psom", perturbations=[(0, geometric), (1, periodic), (2, heavy)])
    q = make_workspace("paper-psom", PUMA560).sample(3, rng)
    poses = robot.move(q)
    perturbed = PUMA560.perturbed(geometric)
    first = forward_kinematics(perturbed, q[0]).position
    np.testing.assert_allclose(poses.position[0], first[0], atol=1e-6)
    error = periodic_error(q[1:2], amplitude, periodic.periodic_phase)
    np.testing.assert_allclose(poses.position[1], forward_kinematics(perturbed, q[1:2] + error).position[0], atol=1e-6)
    # The last row: offsets, periodic error and deflection under 2 kg, all on the perturbed body.
    true = robot.true_joints(q[2])
    np.testing.assert_allclose(
        poses.position[2], forward_kinematics(perturbed, true - perturbed.theta_offset).position[0], atol=1e-6
    )
    np.testing.assert_allclose(robot.true_pose(q[2]).position, poses.position[2:], atol=1e-6)
    assert robot.perturbation == geometric + periodic + heavy
    robot.close()


def test_zero_settings_leave_poses_bit_identical(rng):
    q = make_workspace("full", PUMA560).sample(200, rng)
    plain = SimulatedRobot(workspace="full", cross_point_sensor=True)
    zero = Perturbation(joint_compliance=np.zeros(6), payload=0.0, thermal_growth=0.0, thermal_time_constant=0.0)
    zeroed = SimulatedRobot(workspace="full", cross_point_sensor=True, perturbations=[(0, zero)])
    # A payload put on and taken off again reloads the body without it.
    unloaded = SimulatedRobot(workspace="full", cross_point_sensor=True)
    unloaded.perturb(Perturbation(payload=3.0, joint_compliance=COMPLIANCE))
    unloaded.perturb(Perturbation(payload=-3.0, joint_compliance=-COMPLIANCE))
    expected = plain.move(q)
    for robot in (zeroed, unloaded):
        pose = robot.move(q)
        np.testing.assert_array_equal(pose.position, expected.position)
        np.testing.assert_array_equal(pose.rotation, expected.rotation)
        np.testing.assert_array_equal(pose.cross_point, expected.cross_point)
        np.testing.assert_array_equal(robot.true_pose(q).position, plain.true_pose(q).position)
        robot.close()
    plain.close()


def test_info_and_copies_carry_the_nongeometric_errors():
    import copy

    heavy = Perturbation(joint_compliance=COMPLIANCE, payload=2.0, thermal_growth=1e-4, thermal_time_constant=100)
    env = PumaIKEnv(workspace="paper-psom", perturbations=[(0, heavy)])
    _, info = env.reset(seed=0)
    assert info["perturbation"] == heavy
    twin = copy.deepcopy(env.robot)
    np.testing.assert_array_equal(twin.move(CENTRE).position, env.robot.move(CENTRE).position)
    twin.close()
    env.close()


def test_default_masses_for_other_arms_are_rods():
    masses = default_masses(PUMA560, density=30.0)
    lengths = np.linalg.norm(PUMA560.chain.links[:, :3, 3], axis=1)
    np.testing.assert_allclose(masses.mass, np.maximum(30.0 * lengths, 0.1))
    # The rod's middle, in frame i, is half way back to joint i's origin.
    world = frames(PUMA560, CENTRE)[0]
    middle = world[2, :3, :3] @ masses.center_of_mass[1] + world[2, :3, 3]
    np.testing.assert_allclose(middle, (world[1, :3, 3] + world[2, :3, 3]) / 2, atol=1e-12)
