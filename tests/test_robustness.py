"""Guarantees against misuse: independent copies, transactional rebuilds, bounded geometry, typed input."""

import copy
import gc
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import ik_env.simulation
from ik_env import PUMA560, DHGeometry, Perturbation, PumaIKEnv, SimulatedRobot, forward_kinematics, make_workspace
from ik_env.geometry import MAX_LENGTH

LINKS = Perturbation(a=[0.0, 0.05, 0.0, 0.0, 0.0, 0.0], d=[0.0, 0.0, 0.0, 0.03, 0.0, 0.0])
ENCODER = Perturbation(joint_offset=[0.02, -0.05, 0.03, 0.04, -0.02, 0.06])


def _joints(n, seed=0):
    return make_workspace("paper-nn", PUMA560).sample(n, np.random.default_rng(seed))


def _roundtrip(obj, how):
    return copy.deepcopy(obj) if how == "deepcopy" else pickle.loads(pickle.dumps(obj))


def _assert_same_pose(a, b):
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.rotation, b.rotation)
    if a.cross_point is None:
        assert b.cross_point is None
    else:
        np.testing.assert_array_equal(a.cross_point, b.cross_point)


# --- 1. copies are independent robots ---------------------------------------------------------------
def _used_env():
    """An env part-way through its life: seeded, perturbed, noisy, with a schedule still ahead."""
    env = PumaIKEnv(
        perturbations=[(2, LINKS), (6, ENCODER)],
        position_noise=1e-3,
        orientation_noise=1e-3,
        cross_point_sensor=True,
    )
    env.reset(seed=3)
    env.robot.move(_joints(3, seed=1))  # past the first scheduled perturbation, before the second
    return env


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copied_env_continues_exactly_where_the_original_was(how):
    env = _used_env()
    twin = _roundtrip(env, how)
    assert twin.robot._arm._client != env.robot._arm._client
    assert twin.np_random is twin.robot.np_random  # one noise stream in the copy too
    assert (twin.robot.movements, twin.robot.perturbation, twin.robot.geometry) == (
        env.robot.movements,
        env.robot.perturbation,
        env.robot.geometry,
    )
    q = _joints(5, seed=2)  # crosses the second scheduled perturbation
    _assert_same_pose(env.robot.move(q), twin.robot.move(q))
    assert twin.robot.movements == env.robot.movements == 8
    assert twin.robot.perturbation == env.robot.perturbation == LINKS + ENCODER
    for step in range(2):
        action = np.full(6, 0.1 * step, dtype=np.float32)
        env.reset()
        twin.reset()
        observed, copied = env.step(action), twin.step(action)
        for key in ("observation", "achieved_goal", "desired_goal"):
            np.testing.assert_array_equal(observed[0][key], copied[0][key])
        assert observed[1] == copied[1]
    env.close()
    twin.close()


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_perturbing_or_deleting_a_copy_leaves_the_original_alone(how):
    robot = SimulatedRobot(workspace="paper-psom", cross_point_sensor=True)
    q = _joints(4)
    before = robot.move(q)
    twin = _roundtrip(robot, how)
    twin.perturb(LINKS)
    assert robot.geometry == PUMA560 and twin.geometry == PUMA560.perturbed(LINKS)
    _assert_same_pose(robot.move(q), before)
    expected = forward_kinematics(twin.geometry, q).position
    np.testing.assert_allclose(twin.move(q).position, expected, atol=1e-6)
    del twin
    gc.collect()
    _assert_same_pose(robot.move(q), before)
    assert robot.movements == 12
    robot.close()


def test_copies_keep_the_geometry_immutable_and_closed_robots_closed():
    robot = SimulatedRobot()
    robot.perturb(LINKS)
    twin = copy.deepcopy(robot)
    for value in (
        twin.geometry.a,
        twin.perturbation.a,
        twin.nominal_geometry.d,
        twin.workspace.low,
    ):
        assert not value.flags.writeable
    robot.close()
    closed = pickle.loads(pickle.dumps(robot))
    with pytest.raises(RuntimeError, match="closed"):
        closed.move(robot.workspace.center)
    twin.move(twin.workspace.center)  # closing the original left the copy's client alone
    twin.close()


def test_a_pickled_env_moves_alike_in_a_fresh_process(tmp_path):
    env = _used_env()
    q = _joints(5, seed=2)
    with open(tmp_path / "env.pkl", "wb") as file:
        pickle.dump((env, q), file)
    script = (
        "import pickle, sys\nimport numpy as np\n"
        "env, q = pickle.load(open(sys.argv[1], 'rb'))\n"
        "pose = env.robot.move(q)\n"
        "np.savez(sys.argv[2], position=pose.position, rotation=pose.rotation, cross=pose.cross_point,"
        " movements=env.robot.movements)\n"
    )
    subprocess.run([sys.executable, "-c", script, tmp_path / "env.pkl", tmp_path / "out.npz"], check=True)
    pose = env.robot.move(q)
    out = np.load(tmp_path / "out.npz")
    np.testing.assert_array_equal(out["position"], pose.position)
    np.testing.assert_array_equal(out["rotation"], pose.rotation)
    np.testing.assert_array_equal(out["cross"], pose.cross_point)
    assert int(out["movements"]) == env.robot.movements
    env.close()


def test_async_vector_env_over_gym_make():
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("PumaIK-v0")] * 2)
    try:
        observation, _ = envs.reset(seed=0)
        assert observation["desired_goal"].shape == (2, 12)
        for _ in range(3):  # a query episode is one step; the next step autoresets
            _, reward, _, _, _ = envs.step(envs.action_space.sample())
            assert reward.shape == (2,) and np.all(np.isfinite(reward))
        assert tuple(robot.movements for robot in envs.get_attr("robot")) == (2, 2)
    finally:
        envs.close()


# --- 2. a failed rebuild changes nothing ----------------------------------------------------------
def _fail_once(monkeypatch, owner, name, error):
    original = getattr(owner, name)
    calls = []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise error
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, failing)
    return calls


@pytest.mark.parametrize(
    ("owner", "name", "error"),
    [
        (ik_env.simulation.pybullet, "loadURDF", RuntimeError("cannot load the URDF")),
        (ik_env.simulation.tempfile, "mkstemp", PermissionError("temporary directory not writable")),
        (ik_env.simulation, "urdf_text", ValueError("bad geometry text")),
    ],
)
def test_a_failed_rebuild_leaves_the_robot_as_it_was(monkeypatch, owner, name, error):
    robot = SimulatedRobot(workspace="paper-psom", cross_point_sensor=True)
    robot.perturb(ENCODER)
    q = _joints(4)
    before = robot.move(q)
    joints, geometry, movements = robot.joints.copy(), robot.geometry, robot.movements
    calls = _fail_once(monkeypatch, owner, name, error)
    with pytest.raises(type(error), match=str(error)):
        robot.perturb(LINKS)
    assert calls  # the failure was hit, not skipped
    assert robot.geometry == geometry and robot.perturbation == ENCODER and robot.movements == movements
    np.testing.assert_array_equal(robot.joints, joints)
    _assert_same_pose(robot.move(q), before)
    robot.perturb(LINKS)  # and the next try works
    assert robot.geometry == PUMA560.perturbed(ENCODER + LINKS)
    robot.close()


def test_a_failed_restore_closes_the_client_rather_than_lie(monkeypatch):
    robot = SimulatedRobot()
    monkeypatch.setattr(ik_env.simulation.pybullet, "loadURDF", lambda *a, **k: (_ for _ in ()).throw(OSError("gone")))
    with pytest.raises(OSError, match="gone"):
        robot.perturb(LINKS)
    assert robot.geometry == PUMA560
    with pytest.raises(RuntimeError, match="closed"):
        robot.move(robot.workspace.center)


def test_a_failed_scheduled_rebuild_is_retried(monkeypatch):
    robot = SimulatedRobot(perturbations=[(2, LINKS)])
    _fail_once(monkeypatch, ik_env.simulation.pybullet, "loadURDF", RuntimeError("cannot load"))
    with pytest.raises(RuntimeError, match="cannot load"):
        robot.move(_joints(2))  # the two rows ran; the perturbation due after them failed
    assert robot.perturbation.is_zero and robot.movements == 2
    q = _joints(1)
    np.testing.assert_allclose(
        robot.move(q).position, forward_kinematics(PUMA560.perturbed(LINKS), q).position, atol=1e-6
    )
    assert robot.perturbation == LINKS and robot.movements == 3
    robot.close()


# --- 3. lengths are bounded ------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("perturbation", "match"),
    [
        (Perturbation(a=[0.0, 1e39, 0.0, 0.0, 0.0, 0.0]), r"DHGeometry\.a\[1\] = 1e\+39 m"),
        (Perturbation(a=[0.0, 1e6, 0.0, 0.0, 0.0, 0.0]), r"DHGeometry\.a\[1\] = 1e\+06 m"),
        (Perturbation(d=[0.0, 0.0, 0.0, -200.0, 0.0, 0.0]), r"DHGeometry\.d\[3\] = -199\.567 m"),
        (Perturbation(tool_translation=[0.0, 0.0, 101.0]), r"DHGeometry\.tool_translation\[2\] = 101"),
    ],
)
def test_huge_lengths_are_rejected_at_perturb_time_and_nothing_changes(perturbation, match):
    robot = SimulatedRobot()
    q = _joints(3)
    before = robot.move(q)
    with pytest.raises(ValueError, match=f"perturbation would make an invalid geometry: {match}.*100 m"):
        robot.perturb(perturbation)
    assert robot.geometry == PUMA560 and robot.perturbation.is_zero
    _assert_same_pose(robot.move(q), before)
    robot.close()


def test_huge_lengths_are_rejected_in_a_nominal_geometry_and_a_schedule():
    fields = {"alpha": PUMA560.alpha, "a": PUMA560.a, "d": PUMA560.d, "joint_limits": PUMA560.joint_limits}
    with pytest.raises(ValueError, match=r"DHGeometry\.a\[1\] = 1e\+39 m .*<= 100"):
        DHGeometry(**{**fields, "a": [0.0, 1e39, 0.0, 0.0, 0.0, 0.0]})
    edge = DHGeometry(**{**fields, "d": [MAX_LENGTH, 0.0, 0.0, 0.0, 0.0, -MAX_LENGTH]})  # the bound itself is fine
    assert edge.d[0] == MAX_LENGTH
    schedule = [(3, Perturbation(a=[0.0, 60.0, 0.0, 0.0, 0.0, 0.0]))] * 2  # each fine, together 120.4 m
    with pytest.raises(ValueError, match=r"perturbations \(sorted\) entry 1 at movement 3 .*a\[1\] = 120"):
        SimulatedRobot(perturbations=schedule)


# --- 4. typed input -------------------------------------------------------------------------------
ROTATION = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize(
    "rotation",
    [np.full((3, 3), 2.0), np.zeros((3, 3)), np.diag([1.0, 1.0, -1.0]), ROTATION + 1e-4],
    ids=["twos", "zeros", "reflection", "not-orthonormal"],
)
def test_target_poses_must_hold_proper_rotations(rotation):
    env = PumaIKEnv()
    with pytest.raises(ValueError, match=r"target_pose\[3:\] must be a rotation matrix.*det \+1"):
        env.reset(seed=0, options={"target_pose": np.r_[0.3, 0.2, 0.5, rotation.ravel()]})
    goal = np.r_[0.3, 0.2, 0.5, (ROTATION + 1e-9).ravel()]  # rounding is fine
    observation, _ = env.reset(seed=0, options={"target_pose": goal})
    np.testing.assert_allclose(observation["desired_goal"], goal, atol=1e-7)
    env.close()


@pytest.mark.parametrize(
    ("target", "match"),
    [
        (np.full(6, 10.0), r"target_joints\[0\] = 10 rad is outside the joint limits"),
        (np.zeros((2, 6)), r"target_joints must be one joint vector of shape \(6,\)"),
        (np.zeros((1, 6)), r"target_joints must be one joint vector of shape \(6,\)"),
    ],
)
def test_target_joints_must_be_one_vector_inside_the_limits(target, match):
    env = PumaIKEnv()
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options={"target_joints": target})
    env.close()


ODD_VALUES = {
    "complex": np.full(6, 0.1 + 0.0j),
    "strings": ["0.1"] * 6,
    "bools": np.ones(6, dtype=bool),
    "a bool among floats": [True, 0.1, 0.1, 0.1, 0.1, 0.1],
    "timedelta": np.ones(6, dtype="timedelta64[s]"),
}


@pytest.mark.parametrize("value", ODD_VALUES.values(), ids=ODD_VALUES.keys())
def test_odd_dtypes_are_type_errors_naming_the_argument(value):
    robot = SimulatedRobot(workspace="full")
    with pytest.raises(TypeError, match=r"^q must be numeric joint angles"):
        robot.move(value)
    with pytest.raises(TypeError, match=r"^Perturbation\.joint_offset must be"):
        Perturbation(joint_offset=value)
    with pytest.raises(TypeError, match=r"^DHGeometry\.alpha must be"):
        DHGeometry(alpha=value, a=PUMA560.a, d=PUMA560.d, joint_limits=PUMA560.joint_limits)
    assert robot.movements == 0
    robot.close()
    env = PumaIKEnv()
    with pytest.raises(TypeError, match=r"^target_joints must be"):
        env.reset(seed=0, options={"target_joints": value})
    env.close()


def test_numpy_scalars_keep_working():
    robot = SimulatedRobot(position_noise=np.float32(0.001), orientation_noise=np.int64(0), rng=0)
    assert robot.position_noise == pytest.approx(0.001)
    q = [np.float32(-1.3), np.float64(-2.75), np.int64(0), np.float16(0.5), np.int32(0), np.float64(0.1)]
    assert len(robot.move(q)) == 1
    assert Perturbation(a=[np.float32(0.01), np.int8(0), 0, 0, 0, 0]).a[0] == pytest.approx(0.01)
    robot.close()
    env = PumaIKEnv(position_noise=np.float32(0.001), position_tolerance=np.float32(0.02), position_weight=np.int64(5))
    assert env.task.position_tolerance == pytest.approx(0.02) and env.task.position_weight == 5.0
    env.close()


@pytest.mark.parametrize("noise", [True, np.bool_(True)])
def test_bool_noise_is_rejected(noise):
    with pytest.raises(ValueError, match="position_noise must be a finite standard deviation"):
        SimulatedRobot(position_noise=noise)


@pytest.mark.parametrize("cross_point_sensor", [False, True])
def test_an_empty_batch_moves_and_counts_nothing(cross_point_sensor):
    robot = SimulatedRobot(cross_point_sensor=cross_point_sensor, perturbations=[(0, ENCODER)])
    last = robot.last_pose
    pose = robot.move(np.zeros((0, 6)))
    assert len(pose) == 0 and pose.position.shape == (0, 3) and pose.rotation.shape == (0, 3, 3)
    assert (pose.cross_point is not None) == cross_point_sensor
    assert robot.movements == 0
    _assert_same_pose(robot.last_pose, last)
    robot.close()


@pytest.mark.parametrize("n", [np.inf, np.nan, -1, 2.5, True, "3"])
def test_workspace_sample_size_must_be_a_count(n):
    with pytest.raises(ValueError, match=r"^n must be a non-negative integer"):
        make_workspace("paper-nn", PUMA560).sample(n, np.random.default_rng(0))
