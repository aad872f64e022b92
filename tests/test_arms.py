"""Every arm: the catalogue against independent kinematics, workspaces, perturbations, envs, the wrist check."""

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import ik_env
from decomposition import Records, nominal_offset
from decomposition.cross_point import fixed_arm_residual
from decomposition.wrist import WRIST_RESIDUAL_TOLERANCE, wrist_residual, wrist_warning
from ik_env import (
    PUMA560,
    ROBOTS,
    ArmIKEnv,
    ChainGeometry,
    ModifiedDHGeometry,
    OPWGeometry,
    Perturbation,
    PumaIKEnv,
    SimulatedRobot,
    cross_point,
    forward_kinematics,
    frames,
    geodesic_angle,
    make_workspace,
    resolve_robot,
)

sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")

OPW_ARMS = [name for name, arm in ROBOTS.items() if isinstance(arm, OPWGeometry)]
N_CHECK = 10_000  # configurations per arm in the agreement checks (about 0.1 s each)
POSITION_TOL, ORIENTATION_TOL = 1e-6, 1e-5  # 1e-3 mm and 1e-5 rad

DATA = Path(__file__).resolve().parent / "data"  # not the cwd: the tests run from anywhere


def _opw_closed_form(arm, q):
    """The published OPW forward kinematics (Brandstötter et al. 2014, as opw_kinematics writes it), vectorised."""
    t = q * arm.sign_corrections - arm.offsets
    psi3 = np.arctan2(arm.a2, arm.c3)
    k = np.hypot(arm.a2, arm.c3)
    cx1 = arm.c2 * np.sin(t[:, 1]) + k * np.sin(t[:, 1] + t[:, 2] + psi3) + arm.a1
    cz1 = arm.c2 * np.cos(t[:, 1]) + k * np.cos(t[:, 1] + t[:, 2] + psi3)
    s, c = np.sin(t), np.cos(t)
    centre = np.stack([cx1 * c[:, 0] - arm.b * s[:, 0], cx1 * s[:, 0] + arm.b * c[:, 0], cz1 + arm.c1], axis=1)
    s23, c23 = np.sin(t[:, 1] + t[:, 2]), np.cos(t[:, 1] + t[:, 2])
    zero = np.zeros(len(q))
    r_0c = np.stack(
        [
            np.stack([c[:, 0] * c23, -s[:, 0], c[:, 0] * s23], axis=1),
            np.stack([s[:, 0] * c23, c[:, 0], s[:, 0] * s23], axis=1),
            np.stack([-s23, zero, c23], axis=1),
        ],
        axis=1,
    )
    c4, s4, c5, s5, c6, s6 = c[:, 3], s[:, 3], c[:, 4], s[:, 4], c[:, 5], s[:, 5]
    r_ce = np.stack(
        [
            np.stack([c4 * c5 * c6 - s4 * s6, -c4 * c5 * s6 - s4 * c6, c4 * s5], axis=1),
            np.stack([s4 * c5 * c6 + c4 * s6, -s4 * c5 * s6 + c4 * c6, s4 * s5], axis=1),
            np.stack([-s5 * c6, s5 * s6, c5], axis=1),
        ],
        axis=1,
    )
    rotation = r_0c @ r_ce
    return centre + arm.c4 * rotation[:, :, 2], rotation, centre


def _full(arm, n, seed):
    return make_workspace("full", arm).sample(n, np.random.default_rng(seed))


# --- the catalogue against independent kinematics -------------------------------------------------
# The offset wrists: d5 for the Universal Robots (axes 4 and 6 miss each other by it), the URDF's
# lateral offset of joint 5 (CRX, HC10) or the height of joint 6 above joint 5 (GoFa).
OFFSET_WRISTS = {
    "ur5": 0.09465,
    "ur3e": 0.08535,
    "ur5e": 0.0997,
    "ur10e": 0.11985,
    "ur16e": 0.11985,
    "fanuc-crx10ia-l": 0.150,
    "abb-crb15000-5-95": 0.080,
    "yaskawa-hc10": 0.162,
}


def test_the_catalogue_holds_the_puma_three_spherical_industrial_arms_and_the_offset_wrists():
    assert ROBOTS["puma560"] is PUMA560
    assert set(ROBOTS) == {"puma560", "abb-irb2400", "kuka-kr6-r700", "fanuc-r2000ib-210f", *OFFSET_WRISTS}
    for name, arm in ROBOTS.items():
        assert arm.name == name and arm.reference is not None and arm.joint_limits.shape == (6, 2)
        assert arm.wrist_offset == pytest.approx(OFFSET_WRISTS.get(name, 0.0), abs=1e-12)
    with pytest.raises(TypeError):
        ROBOTS["mine"] = PUMA560  # read-only


@pytest.mark.parametrize("name", OPW_ARMS)
def test_opw_entries_match_the_published_closed_form(name):
    arm = ROBOTS[name]
    q = _full(arm, N_CHECK, 0)
    pose = forward_kinematics(arm, q)
    position, rotation, centre = _opw_closed_form(arm, q)
    assert np.max(np.linalg.norm(pose.position - position, axis=1)) < 1e-12
    assert np.max(geodesic_angle(pose.rotation, rotation)) < 1e-12
    assert np.max(np.linalg.norm(pose.cross_point - centre, axis=1)) < 1e-12


@pytest.mark.parametrize("name", list(ROBOTS))
def test_every_entry_matches_pybullet_on_10000_configurations(name):
    """For DH entries PyBullet of the generated URDF is the independent check; OPW ones get both."""
    arm = ROBOTS[name]
    robot = SimulatedRobot(arm, workspace="full", cross_point_sensor=True)
    q = robot.workspace.sample(N_CHECK, np.random.default_rng(1))
    observed, expected = robot.move(q), forward_kinematics(arm, q)
    assert np.max(np.linalg.norm(observed.position - expected.position, axis=1)) < POSITION_TOL
    assert np.max(geodesic_angle(observed.rotation, expected.rotation)) < ORIENTATION_TOL
    assert np.max(np.linalg.norm(observed.cross_point - expected.cross_point, axis=1)) < POSITION_TOL
    robot.close()


def test_a_modified_dh_table_of_the_puma_is_the_puma(rng):
    """Craig's table from the standard one: alpha_{i-1}, a_{i-1} shift by a row; a_6 = alpha_6 = 0 here."""
    craig = ModifiedDHGeometry(
        alpha=np.r_[0.0, PUMA560.alpha[:5]],
        a=np.r_[0.0, PUMA560.a[:5]],
        d=PUMA560.d,
        joint_limits=PUMA560.joint_limits,
    )
    q = rng.uniform(-3, 3, size=(200, 6))
    a, b = forward_kinematics(craig, q), forward_kinematics(PUMA560, q)
    np.testing.assert_allclose(a.position, b.position, atol=1e-12)
    np.testing.assert_allclose(a.rotation, b.rotation, atol=1e-12)
    np.testing.assert_allclose(a.cross_point, b.cross_point, atol=1e-12)
    assert craig.wrist_offset == 0.0 and craig.perturbed(Perturbation(a=[0, 0, 0, 0, 0.01, 0])).wrist_offset > 9e-3


def test_a_chain_reproduces_the_frames_it_comes_from(rng):
    arm = ROBOTS["ur5"]
    chain = ChainGeometry(
        origins=np.stack([np.eye(4), *arm.chain.links[:5]]),
        axes=np.tile([0.0, 0.0, 1.0], (6, 1)),
        flange=arm.chain.links[5],
        joint_limits=arm.joint_limits,
    )
    q = rng.uniform(-3, 3, size=(100, 6))
    np.testing.assert_allclose(frames(chain, q), frames(arm, q), atol=1e-14)
    assert chain.wrist_offset == pytest.approx(arm.wrist_offset)


def test_the_wrist_centre_is_where_the_last_axes_cross_and_t_is_constant(rng):
    for arm in ROBOTS.values():
        q = _full(arm, 300, 2)
        T = frames(arm, q)
        centre = cross_point(arm, q)
        pose = forward_kinematics(arm, q)
        # On axis 6 always; on axes 4 and 5 too where the wrist is spherical.
        for axis in (5, 4, 3) if arm.has_cross_point else (5,):
            r = centre - T[:, axis, :3, 3]
            off_axis = r - np.einsum("ij,ij->i", r, T[:, axis, :3, 2])[:, None] * T[:, axis, :3, 2]
            assert np.max(np.linalg.norm(off_axis, axis=1)) < 1e-9
        t = nominal_offset(arm)
        np.testing.assert_allclose(pose.position - pose.rotation @ t, centre, atol=1e-12)


# --- workspaces -----------------------------------------------------------------------------------
def _clearance(arm, q):
    """Sine of the wrist's axis 4-6 angle, shoulder distance / reach, normalised wrist-centre Jacobian det."""
    T = frames(arm, q)
    z, o, centre = T[:, :, :3, 2], T[:, :, :3, 3], cross_point(arm, q)
    wrist = np.abs(np.einsum("ij,ij->i", z[:, 3], np.cross(z[:, 4], z[:, 5])))
    r = centre - o[:, 0]
    shoulder = np.linalg.norm(r - np.einsum("ij,ij->i", r, z[:, 0])[:, None] * z[:, 0], axis=1) / arm.reach
    J = np.stack([np.cross(z[:, k], centre - o[:, k]) for k in range(3)], axis=2)
    conditioning = np.abs(np.linalg.det(J)) / np.prod(np.linalg.norm(J, axis=1), axis=1)
    return wrist, shoulder, conditioning


@pytest.mark.parametrize("name", [name for name in ROBOTS if name != "puma560"])
def test_reference_boxes_keep_clear_of_wrist_shoulder_and_elbow_singularities(name):
    arm = ROBOTS[name]
    q = make_workspace("reference", arm).sample(20_000, np.random.default_rng(3))
    wrist, shoulder, conditioning = _clearance(arm, q)
    assert wrist.min() > np.sin(np.radians(20.0))  # theta_5 at least 25 deg from 0
    assert shoulder.min() > 0.1
    assert conditioning.min() > 0.3


def test_the_pumas_reference_and_small_boxes_are_the_papers():
    for name, paper in (("reference", "paper-psom"), ("small", "paper-nn")):
        box, same = make_workspace(name, PUMA560), make_workspace(paper, PUMA560)
        assert box.name == name
        np.testing.assert_array_equal(box.low, same.low)
        np.testing.assert_array_equal(box.high, same.high)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_small_is_30_degrees_a_joint_around_the_reference_centre(name):
    arm = ROBOTS[name]
    small, reference = make_workspace("small", arm), make_workspace("reference", arm)
    np.testing.assert_allclose(small.half_width, np.radians(15.0), atol=1e-12)
    np.testing.assert_allclose(small.center, reference.center, atol=1e-12)


def test_an_arm_without_a_reference_box_says_what_to_do():
    arm = ik_env.load_urdf(DATA / "abb_irb2400_ros_industrial.urdf")
    with pytest.raises(ValueError, match=r"needs the arm's reference box, and 'abb_irb2400' has none"):
        make_workspace("small", arm)
    with pytest.raises(ValueError, match="reference must lie inside the joint limits"):
        OPWGeometry(**{**_opw_fields("abb-irb2400"), "reference": np.radians([[-200, 200]] * 6)})


def _opw_fields(name):
    arm = ROBOTS[name]
    return {f: getattr(arm, f) for f in ("a1", "a2", "b", "c1", "c2", "c3", "c4", "offsets", "sign_corrections")} | {
        "joint_limits": arm.joint_limits
    }


# --- perturbations on every kind --------------------------------------------------------------------
GENERIC = Perturbation(
    joint_offset=[0.02, -0.03, 0.01, 0.04, -0.02, 0.05],
    tool_translation=[0.01, 0.0, 0.05],
    tool_rotation=[0.05, 0.0, -0.1],
    origin_translation=[[0, 0, 0], [0.002, 0, -0.003], [0, 0.004, 0], [0.001, 0, 0], [0, 0, 0], [0, 0, 0]],
    origin_rotation=[[0, 0, 0.01], [0, 0.005, 0], [0.01, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]],
)
TABLE = {
    "opw": Perturbation(opw=[0.003, -0.002, 0.001, 0.002, -0.004, 0.005, 0.01]),
    "dh": Perturbation(a=[0.0, 0.01, -0.005, 0.0, 0.0, 0.0], d=[0.003, 0.0, 0.0, 0.01, 0.0, 0.02], alpha=[0.01] * 6),
}


@pytest.mark.parametrize("name", [*ROBOTS, "urdf"])
def test_every_kind_takes_offsets_tool_and_origin_deviations_and_its_own_table(name, rng):
    arm = ik_env.load_urdf(DATA / "kuka_kr6r700sixx_ros_industrial.urdf") if name == "urdf" else ROBOTS[name]
    table = TABLE.get("opw" if isinstance(arm, OPWGeometry) else "dh", Perturbation())
    total = GENERIC + (Perturbation() if isinstance(arm, ChainGeometry) else table)
    robot = SimulatedRobot(arm, workspace="full", cross_point_sensor=True)
    q = robot.workspace.sample(300, rng)
    before = robot.move(q)
    robot.perturb(total)
    assert robot.geometry == arm.perturbed(total) and type(robot.geometry) is type(arm)
    observed, expected = robot.move(q), forward_kinematics(robot.geometry, q)
    assert np.max(np.linalg.norm(observed.position - expected.position, axis=1)) < POSITION_TOL
    assert np.max(geodesic_angle(observed.rotation, expected.rotation)) < ORIENTATION_TOL
    assert np.max(np.linalg.norm(observed.cross_point - expected.cross_point, axis=1)) < POSITION_TOL
    assert np.min(np.linalg.norm(observed.position - before.position, axis=1)) > 1e-3
    # Deviations of joints 1-4, the tool, OPW lengths and these DH changes keep a spherical wrist spherical.
    assert robot.geometry.has_cross_point == arm.has_cross_point
    robot.close()


def test_a_table_the_arm_has_not_is_refused_and_a_tilted_last_axis_breaks_the_wrist():
    with pytest.raises(ValueError, match=r"Perturbation\.a changes a table that a OPWGeometry does not have"):
        ROBOTS["abb-irb2400"].perturbed(Perturbation(a=[0.01, 0, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match=r"Perturbation\.opw changes a table that a DHGeometry does not have"):
        PUMA560.perturbed(Perturbation(opw=[0.01, 0, 0, 0, 0, 0, 0]))
    tilt = Perturbation(origin_rotation=np.r_[np.zeros((5, 3)), [[0.0, 0.02, 0.0]]])
    assert tilt.breaks_cross_point and tilt.changes_links
    # The URDF puts joint 6's origin 85 mm beyond the wrist centre, the OPW model at the centre.
    urdf = ik_env.load_urdf(DATA / "abb_irb2400_ros_industrial.urdf")
    assert urdf.perturbed(tilt).wrist_offset == pytest.approx(0.085 * np.sin(0.02), rel=1e-6)
    assert ROBOTS["abb-irb2400"].perturbed(tilt).wrist_offset == 0.0
    shift = Perturbation(origin_translation=np.r_[np.zeros((5, 3)), [[0.002, 0.0, 0.0]]])
    assert ROBOTS["abb-irb2400"].perturbed(shift).wrist_offset == pytest.approx(0.002, rel=1e-9)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"c4": "long"}, r"OPWGeometry\.c4 must be a finite real number"),
        ({"c2": 200.0}, r"OPWGeometry\.c2 = 200 m is beyond the 100 m bound"),
        ({"sign_corrections": [1, 1, 0, 1, 1, 1]}, "sign_corrections must all be -1 or 1"),
    ],
)
def test_bad_opw_parameters_are_rejected(change, match):
    with pytest.raises((TypeError, ValueError), match=match):
        OPWGeometry(**{**_opw_fields("abb-irb2400"), **change})


def test_bad_chains_are_rejected():
    fields = {"origins": np.tile(np.eye(4), (6, 1, 1)), "flange": np.eye(4), "joint_limits": PUMA560.joint_limits}
    with pytest.raises(ValueError, match="axes must be unit vectors"):
        ChainGeometry(axes=np.tile([0.0, 0.0, 2.0], (6, 1)), **fields)
    sheared = np.tile(np.eye(4), (6, 1, 1))
    sheared[2, 0, 1] = 0.5
    with pytest.raises(ValueError, match=r"origins\[2\] must be a rigid transform"):
        ChainGeometry(axes=np.tile([0.0, 0.0, 1.0], (6, 1)), **{**fields, "origins": sheared})


# --- envs ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(ROBOTS))
@pytest.mark.parametrize("env_id", ["ArmIK-v0", "ArmIKReach-v0"])
def test_checkers_pass_on_every_arm(env_id, name):
    env = gym.make(env_id, robot=name, workspace="reference", cross_point_sensor=True, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The checker would also make the env with render_mode="human", whose GUI needs a display.
        check_env(env.unwrapped, skip_render_check=True)
        env_render_passive_checker(env.unwrapped)  # the rgb_array frame the skip leaves out
        sb3_env_checker.check_env(env.unwrapped, warn=True)
    env.close()


def test_the_arm_env_takes_names_descriptions_and_scales_its_tolerance():
    kuka = gym.make("ArmIK-v0", robot="kuka-kr6-r700")
    assert (
        kuka.unwrapped.robot.workspace.name == "small"
        and kuka.unwrapped.robot.nominal_geometry is ROBOTS["kuka-kr6-r700"]
    )
    scale = ROBOTS["kuka-kr6-r700"].reach / PUMA560.reach
    assert kuka.unwrapped.task.position_tolerance == pytest.approx(0.01 * scale)
    assert kuka.unwrapped.task.position_weight == pytest.approx(10.0 / scale)
    kuka.close()
    puma = ArmIKEnv(robot=PUMA560)
    assert puma.task.position_tolerance == 0.01 and puma.task.position_weight == 10.0
    assert ik_env.ENV_IDS == ("PumaIK-v0", "PumaIKReach-v0", "ArmIK-v0", "ArmIKReach-v0")
    assert isinstance(gym.make("PumaIK-v0").unwrapped, PumaIKEnv)
    puma.close()


def test_arm_ik_on_the_puma_is_puma_ik():
    def trace(env):
        obs, _ = env.reset(seed=4)
        out = [obs["desired_goal"]]
        for action in np.random.default_rng(0).uniform(-1, 1, (3, 6)).astype(np.float32):
            obs, reward, *_ = env.step(action)
            out += [obs["observation"], np.array([reward])]
        env.close()
        return np.concatenate(out)

    arm = gym.make("ArmIKReach-v0", robot="puma560", workspace="paper-nn")
    np.testing.assert_array_equal(trace(arm), trace(gym.make("PumaIKReach-v0")))


@pytest.mark.parametrize(
    ("robot", "error", "match"),
    [
        ("kuka", ValueError, r"robot must be a catalogue name \['abb-crb15000-5-95', 'abb-irb2400'"),
        (3.0, TypeError, "robot must be a catalogue name"),
        ("nowhere.urdf", FileNotFoundError, "no URDF file"),
    ],
)
def test_a_bad_robot_argument_names_the_choices(robot, error, match):
    with pytest.raises(error, match=match):
        resolve_robot(robot)


# --- the wrist check --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(ROBOTS))
def test_the_wrist_residual_sees_a_non_spherical_wrist(name):
    arm = ROBOTS[name]
    rng = np.random.default_rng(5)
    box = make_workspace("reference", arm)
    q = box.sample(40, rng)
    q[:, :3] = box.center[:3]  # the arm held at theta_0, the wrist moving, as in phase 1
    records = Records.observed(q, forward_kinematics(arm, q), held="arm")
    residual = wrist_residual(records)
    if arm.has_cross_point:
        assert residual < 1e-12
    else:
        assert residual > 0.2 * arm.wrist_offset > WRIST_RESIDUAL_TOLERANCE
        assert f"{residual * 1e3:.3g} mm" in wrist_warning(residual)
        assert "becomes approximate" in wrist_warning(residual)
    assert wrist_residual(Records.observed(q[:2], forward_kinematics(arm, q[:2]), held="arm")) is None


def test_the_fixed_arm_residual_measures_sensor_noise_on_a_spherical_wrist(rng):
    arm = ROBOTS["kuka-kr6-r700"]
    q = np.tile(make_workspace("reference", arm).center, (400, 1))
    q[:, 3:] += rng.uniform(-0.5, 0.5, (400, 3))
    pose = forward_kinematics(arm, q)
    noisy = pose.position + rng.normal(0.0, 1e-4, pose.position.shape)
    # Three coordinates of N(0, s^2) each, six of 1200 degrees of freedom fitted away.
    assert fixed_arm_residual(noisy, pose.rotation) == pytest.approx(1e-4 * np.sqrt(3), rel=0.1)


def test_the_decomposition_warns_on_a_wrist_that_is_not_spherical():
    import warnings

    import gymnasium as gym

    from decomposition import DecomposedIK, WristOffsetWarning, train

    gym.register_envs(ik_env)
    ur5 = gym.make("ArmIK-v0", robot="ur5", workspace="small")
    ur5.reset(seed=0)
    with pytest.warns(WristOffsetWarning, match="do not cross at one point"):
        ik = train(DecomposedIK(), ur5, strategy="partially-overlapped", movements=100, random_state=0)
    assert ik.wrist_residual_ > 0.01  # m: tens of mm on the UR5
    kuka = gym.make("ArmIK-v0", robot="kuka-kr6-r700", workspace="small")
    kuka.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WristOffsetWarning)
        ik = train(DecomposedIK(), kuka, strategy="partially-overlapped", movements=100, random_state=0)
    assert ik.wrist_residual_ < 1e-6  # PyBullet carries float32 geometry: 1e-8 m here
    ur5.close()
    kuka.close()
