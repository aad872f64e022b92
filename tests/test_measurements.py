"""Learning from logged measurements: the log format and its checks, registration, calibration, export, the CLI.

Every log here is generated from a simulated arm (the catalogue's IRB 2400 with a perturbed
geometry) seen by a tracker at a known pose, with known points on the tool and Gaussian noise.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from comparison.cli import main as ik_compare
from ik_env import ROBOTS, Perturbation, forward_kinematics, frames, load_urdf
from learners.measurements import MeasurementLog, check_log, read_log, triad_frames, write_log
from learners.registration import ResidualGP, TrackerCalibration, export_calibration, held_out_errors

NOMINAL = ROBOTS["abb-irb2400"]
NOISE = 2e-5  # m per coordinate, a laser tracker's
TRACKER = np.eye(4)
TRACKER[:3, :3] = Rotation.from_rotvec([0.3, -1.2, 2.0]).as_matrix()
TRACKER[:3, 3] = [2.0, 0.5, -0.3]
BEYOND_Q5 = np.array([0, 0, 0, 0, 2.5, 0])  # rad: past the IRB 2400's joint 5 limit from its reference box
POINT_2_MOVED = np.array([[0, 0, 0], [0.01, 0, 0], [0, 0, 0]])  # m: a reflector off its nest
POINTS = np.array([[0.05, 0.0, 0.1], [-0.03, 0.04, 0.12], [0.0, -0.05, 0.08]])  # on the tool, flange frame (m)


def _true_arm(seed: int = 0):
    """The nominal arm with encoder offsets and link errors after joint 1 (the base is the tracker's)."""
    rng = np.random.default_rng(seed)
    translation, rotation = rng.normal(0, 5e-4, (6, 3)), rng.normal(0, 1e-3, (6, 3))
    translation[0] = rotation[0] = 0.0
    change = Perturbation(joint_offset=rng.normal(0, 1e-3, 6), origin_translation=translation, origin_rotation=rotation)
    return NOMINAL.perturbed(change)


def _log(n: int, *, k: int = 3, pose: bool = False, arm=None, noise: float = NOISE, seed: int = 1) -> MeasurementLog:
    """A log of ``n`` configurations of the reference box: ``k`` points, or the tool frame (``pose``)."""
    arm = _true_arm() if arm is None else arm
    rng = np.random.default_rng(seed)
    box = NOMINAL.reference
    q = rng.uniform(box[:, 0], box[:, 1], (n, 6))
    flange = TRACKER @ frames(arm, q)[:, 6]
    if pose:
        T = flange  # the tool frame is the flange
        rotations = Rotation.from_rotvec(rng.normal(0, noise / 0.1, (n, 3))).as_matrix() @ T[:, :3, :3]
        return MeasurementLog(q, positions=T[:, :3, 3] + rng.normal(0, noise, (n, 3)), rotations=rotations)
    points = np.einsum("nij,kj->nki", flange[:, :3, :3], POINTS[:k]) + flange[:, None, :3, 3]
    return MeasurementLog(q, points=points + rng.normal(0, noise, points.shape))


def _split(log: MeasurementLog, n_train: int) -> tuple[MeasurementLog, MeasurementLog]:
    return log.subset(np.arange(n_train)), log.subset(np.arange(n_train, len(log)))


# --- registration and calibration ----------------------------------------------------------------
def test_registration_recovers_the_tracker_and_the_flange_points_on_an_exact_arm():
    log = _log(120, arm=NOMINAL)
    fit = TrackerCalibration(NOMINAL, calibrate=False).fit(log)
    # 120 poses x 9 coordinates of 0.02 mm noise: the 15 unknowns to a few micrometres and microradians.
    assert np.abs(fit.tracker_from_base_[:3, 3] - TRACKER[:3, 3]).max() < 2e-5
    angle = Rotation.from_matrix(fit.tracker_from_base_[:3, :3] @ TRACKER[:3, :3].T).magnitude()
    assert angle < 2e-5
    assert np.abs(fit.flange_points_ - POINTS).max() < 2e-5


def test_calibration_from_points_reduces_the_held_out_error_to_the_noise():
    training, test = _split(_log(200), 150)
    nominal = held_out_errors(TrackerCalibration(NOMINAL, calibrate=False).fit(training), test, "points")
    calibrated = TrackerCalibration(NOMINAL).fit(training)
    errors = held_out_errors(calibrated, test, "points")
    # The noise of one point is 0.035 mm on average (sqrt(3) sigma ... its mean norm); the arm's changes ~1 mm.
    assert nominal["position"].mean() > 0.3e-3
    assert errors["position"].mean() < 1.5 * np.sqrt(3) * NOISE
    assert calibrated.rank_ == 24 and calibrated.n_parameters_ == 24 + 9
    # The registration is the tracker's up to a turn about and a slide along axis 1 (joint 1's offset and
    # the first link take those), and the points are the true ones to a few hundredths of a mm.
    difference = np.linalg.inv(TRACKER) @ calibrated.tracker_from_base_
    axis = NOMINAL.chain.base[:3, 2]
    assert np.linalg.norm(np.cross(Rotation.from_matrix(difference[:3, :3]).as_rotvec(), axis)) < 1e-4
    assert np.linalg.norm(np.cross(difference[:3, 3], axis)) < 2e-4
    assert np.abs(calibrated.flange_points_ - POINTS).max() < 3e-4


def test_a_single_point_per_pose_is_enough():
    training, test = _split(_log(160, k=1), 120)
    fit = TrackerCalibration(NOMINAL).fit(training)
    assert held_out_errors(fit, test, "points")["position"].mean() < 2.5 * np.sqrt(3) * NOISE
    with pytest.raises(ValueError, match="three points"):
        fit.predict_pose(test.joints)


def test_calibration_from_full_poses_and_from_a_triad_frame():
    training, test = _split(_log(120, pose=True), 90)
    fit = TrackerCalibration(NOMINAL, target="pose").fit(training)
    errors = held_out_errors(fit, test, "pose")
    assert errors["position"].mean() < 5e-5 and errors["orientation"].mean() < 1e-3
    assert np.abs(fit.tool_[:3, 3]).max() < 5e-4  # the tool frame is the flange
    triad = TrackerCalibration(NOMINAL, target="pose").fit(_log(90))
    assert np.isclose(np.linalg.det(triad.tool_[:3, :3]), 1.0)
    with pytest.raises(ValueError, match="needs a log of points"):
        TrackerCalibration(NOMINAL).fit(training)


def test_the_residual_gp_keeps_the_calibration_error_where_nothing_is_left():
    training, test = _split(_log(70), 50)
    calibrated = held_out_errors(TrackerCalibration(NOMINAL).fit(training), test, "points")["position"].mean()
    gp = ResidualGP(TrackerCalibration(NOMINAL), n_restarts=0, random_state=0).fit(training)
    assert held_out_errors(gp, test, "points")["position"].mean() < 1.2 * calibrated


def test_the_exported_urdf_loads_and_moves_as_the_calibrated_model(tmp_path):
    log = _log(100, pose=True)
    fit = TrackerCalibration(NOMINAL, target="pose").fit(log)
    paths = export_calibration(fit, tmp_path)
    arm = load_urdf(paths["urdf"])
    q = log.joints[:20]
    expected = np.linalg.inv(fit.tracker_from_base_) @ fit.predict_pose(q)
    pose = forward_kinematics(arm, q)
    assert np.abs(pose.position - expected[:, :3, 3]).max() < 1e-9
    assert np.abs(pose.rotation - expected[:, :3, :3]).max() < 1e-9
    from joblib import load

    assert np.allclose(load(paths["model"]).predict_pose(q), fit.predict_pose(q))


# --- the format ----------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("pose", [False, True])
def test_a_log_reads_back_as_written(tmp_path, suffix, pose):
    log = _log(12, pose=pose)
    back = read_log(write_log(tmp_path / f"log{suffix}", log, unit="mm", angles="deg"), NOMINAL)
    assert np.allclose(back.joints, log.joints, rtol=0, atol=1e-14)
    assert np.allclose(back.measurements(), log.measurements(), rtol=0, atol=1e-14)
    assert back.kind == log.kind


def test_triad_frames_are_right_handed_and_centred():
    T = triad_frames(_log(5).points)
    assert np.allclose(np.linalg.det(T[:, :3, :3]), 1.0)
    assert np.allclose(T[:, :3, :3] @ np.swapaxes(T[:, :3, :3], 1, 2), np.eye(3))


# --- bad input -----------------------------------------------------------------------------------
def _csv(tmp_path, log: MeasurementLog, **units) -> str:
    return str(write_log(tmp_path / "log.csv", log, **units))


def _edited(log: MeasurementLog, rows: list[int], joints=None, points=None) -> MeasurementLog:
    q, p = log.joints.copy(), log.points.copy()
    for row in rows:
        if joints is not None:
            q[row] = joints if not callable(joints) else joints(q[row])
        if points is not None:
            p[row] = points if not callable(points) else points(p[row])
    return MeasurementLog(q, points=p)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"points": np.nan}, r"dropped 2 row\(s\) with a missing value \(NaN\) \(rows 4, 9\)"),
        ({"points": 0.0}, r"dropped 2 row\(s\) with a measurement of all zeros .*rows 4, 9"),
        ({"joints": lambda q: q + BEYOND_Q5}, r"joints outside abb-irb2400's limits \(q5\) \(rows 4, 9\)"),
        ({"points": lambda p: p + POINT_2_MOVED}, r"marker triad is not rigid .*rows 4, 9"),
    ],
)
def test_bad_rows_are_dropped_with_a_warning_naming_them(edit, message):
    log = _edited(_log(30), [3, 8], **edit)
    with pytest.warns(UserWarning, match=message):
        checked = check_log(log, NOMINAL)
    assert len(checked) == 28 and 4 not in checked.rows and 9 not in checked.rows


def test_repeated_rows_are_dropped_once_kept_once():
    log = _log(20)
    index = np.r_[np.arange(20), 5]
    twice = MeasurementLog(log.joints[index], points=log.points[index])
    with pytest.warns(UserWarning, match=r"1 row\(s\) repeating an earlier row exactly \(rows 21\)"):
        assert len(check_log(twice, NOMINAL)) == 20


@pytest.mark.parametrize(
    ("units", "scale", "message"),
    [
        ({"unit": "m"}, 1e3, "the lengths look like mm declared as m"),
        ({"unit": "mm"}, 1e-3, "the lengths look like m declared as mm"),
        ({"angles": "rad"}, 180 / np.pi, "the joints look like degrees"),
        ({"angles": "deg"}, np.pi / 180, "the joints look like radians declared as degrees"),
    ],
)
def test_unit_mistakes_are_one_error_saying_so(tmp_path, units, scale, message):
    log = _log(20)
    if "unit" in units:  # a file whose numbers are in the other unit than declared
        wrong = MeasurementLog(log.joints, points=log.points * scale)
    else:
        wrong = MeasurementLog(log.joints * scale, points=log.points)
    with pytest.raises(ValueError, match=message):
        read_log(_csv(tmp_path, wrong, **units), NOMINAL)


def test_a_log_mostly_wrong_is_an_error_not_a_warning():
    log = _edited(_log(20), list(range(12)), joints=lambda q: q + BEYOND_Q5)
    with pytest.raises(ValueError, match=r"12 of 20 rows with joints outside .*that is the log, not a few bad rows"):
        check_log(log, NOMINAL)


def test_too_few_poses_is_an_error_before_anything_is_fitted():
    fit = TrackerCalibration(NOMINAL)
    with pytest.raises(ValueError, match=r"too few poses: 6 poses give 54 measured coordinates for \d+ parameters"):
        fit.fit(_log(6))
    assert not hasattr(fit, "tracker_from_base_")
    with pytest.raises(ValueError, match=r"too few poses: 3 poses give 9 measured coordinates for 9 parameters"):
        TrackerCalibration(NOMINAL, calibrate=False).fit(_log(3, k=1))


def test_format_errors_name_the_file_and_the_column(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6,p1_x_mm,p1_y_mm,p1_z_mm\n1,2,3,4,5,6,7,8,9\n")
    with pytest.raises(ValueError, match=r"log\.csv: needs one column q6_rad or q6_deg"):
        read_log(path)
    path.write_text("q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,p1_x_mm,p1_y_mm\n1,2,3,4,5,6,7,8\n")
    with pytest.raises(ValueError, match=r"point 1 needs the three columns"):
        read_log(path)
    path.write_text("q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,p1_x_mm,p1_y_mm,p1_z_mm\n1,2,3,4,5,6,7,8,x\n")
    with pytest.raises(ValueError, match=r"line 2, column 'p1_z_mm': 'x' is not a number"):
        read_log(path)


# --- the CLI -------------------------------------------------------------------------------------
def test_ik_compare_measurements_writes_the_cross_validated_report(tmp_path, capsys):
    csv = _csv(tmp_path, _log(45, k=1))
    ik_compare(["measurements", csv, "--robot", "abb-irb2400", "--folds", "3", "--out", str(tmp_path), "--no-progress"])
    out = tmp_path / "measurements"
    report = (out / "results.md").read_text()
    assert "3-fold cross-validation" in report and "calibrated + GP" in report
    rows = json.loads((out / "results.json").read_text())["rows"]
    assert len(rows) == 3
    assert all(r["calibrated: position_mean_mm"] < r["nominal: position_mean_mm"] / 3 for r in rows)
    capsys.readouterr()
