"""Every robot of the maintained ROS-Industrial support packages: does ``load_urdf`` take it, how good are the learners.

Run (from the repository root, the project installed with ``pip install -e .`` or ``PYTHONPATH=.``,
since a script's own folder comes first on its path), after cloning these repositories into one folder ``DIR``
(``git clone https://github.com/ros-industrial/<name> DIR/<name>``; meshes are never read, so
a checkout without them does): ``abb``, ``abb_experimental``, ``fanuc``, ``fanuc_experimental``,
``kuka_experimental``, ``motoman``, ``staubli``, ``staubli_experimental``, ``universal_robot``
(https://github.com/ros-industrial/abb and so on), and ``pip install xacro``::

    nice -n 10 python benchmarks/bench_ros_arms.py DIR --cache CACHE --out docs/results/ros-arms

``--per-family N`` keeps the first N spherical-wrist arms of each repository for the learning
part; ``--skip-learning`` stops after loading; ``--resume`` keeps the files a stopped run of the
same settings wrote to ``--out`` and measures the rest.

1. Expansion: every top-level xacro (a file directly in a package's ``urdf/`` folder that
   instantiates something, not only defines macros and properties) is expanded in-process by
   PyPI ``xacro`` with its default arguments. That ``xacro`` resolves ``$(find pkg)`` through
   ``ament_index_python``; where that is not installed, a stand-in answers with the package
   folders (a ``package.xml``'s ``<name>``) found under ``DIR``. URDFs go to ``--cache``.
2. Loading: ``ik_env.load_urdf(urdf)`` with its default base (the root) and tip (the leaf with
   the most movable joints, ``tool0`` among ties), and ``gym.make("ArmIK-v0", robot=urdf)``.
   Outcomes: loaded 6R with a spherical wrist (``has_cross_point``) or an offset wrist, or
   refused, by category (the structure of the file explains the message). Each loaded chain's
   forward kinematics is checked against yourdfpy's scene graph of the same file (base to the
   same tip) at random joints inside the limits: the largest position (mm) and orientation
   (rad) difference.
3. Learning, spherical-wrist arms only: on ``"reference"`` (a box chosen by the rule of
   :func:`reference_box`, since a URDF has none) and on ``"full"`` (the joint limits):
   ``learners.exact_decomposition(joint_limits)`` trained by the partially overlapped strategy
   at 100 and 400 movements and by the fully overlapped one at 400, and
   ``learners.CalibratedIK(nominal)`` by the standard strategy at 100 and 400 movements; then
   ``decomposition.evaluate(ik, env, n_queries=200)`` (success: within 1 mm and 0.01 rad, and
   inside the limits). Where ``predict`` accepts ``return_residual``, its self-check is held
   against the robot: answers more than 1 mm or 0.01 rad off while their residual claims at most
   1e-3 m ("silent wrong answers", each one's query index kept), off and flagged (residual above
   it), right but flagged (false alarms). ``learn_one`` and ``learn_runs`` take anything
   ``gym.make("ArmIK-v0", robot=...)`` takes: ``bench_catalogue_trust.py`` runs the same on the
   catalogue.

Writes ``results.json`` (every file: expansion, loading, checks, learning, or the exception)
and ``table.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import inspect
import json
import sys
import time
import traceback
import types
import warnings
from collections import Counter
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from lxml import etree

import ik_env
from decomposition import evaluate, train
from ik_env import ChainGeometry, cross_point, forward_kinematics, frames, geodesic_angle, load_urdf
from learners import CalibratedIK, exact_decomposition

gym.register_envs(ik_env)

REPOSITORIES = (
    "abb",
    "abb_experimental",
    "fanuc",
    "fanuc_experimental",
    "kuka_experimental",
    "motoman",
    "staubli",
    "staubli_experimental",
    "universal_robot",
)
WORKSPACES = ("reference", "full")
# name -> (learner factory, strategy, movements)
RUNS = {
    "exact-partial-100": ("exact", "partially-overlapped", 100),
    "exact-partial-400": ("exact", "partially-overlapped", 400),
    "exact-full-400": ("exact", "fully-overlapped", 400),
    "calibrated-100": ("calibrated", "standard", 100),
    "calibrated-400": ("calibrated", "standard", 400),
}
QUERIES = 200
TRAIN_SEED = 0
QUERY_SEED = 100_000  # no training uses it
FK_SEED = 7
FK_SAMPLES = 200
TOLERANCE = (1.0, 0.01)  # mm, rad: evaluate's success
RESIDUAL_CLAIM = 1e-3  # m: a residual at most this claims success (1 mm and 0.01 rad)
# Reference box half-widths (deg), those of the catalogue's boxes: theta_1 +-60, theta_2 over 80,
# theta_3 over 60, theta_4 and theta_6 +-90, theta_5 over 85 (25..110 away from the wrist singularity).
HALF_WIDTH_DEG = np.array([60.0, 40.0, 30.0, 90.0, 42.5, 90.0])
CLEARANCE = (np.sin(np.radians(20.0)), 0.1, 0.3)  # wrist sine, shoulder / reach, Jacobian: tests/test_arms.py's


# --- 1. expansion --------------------------------------------------------------------------------
def find_packages(root: Path) -> dict[str, Path]:
    """ROS package name -> folder, for every ``package.xml`` under ``root``."""
    packages = {}
    for manifest in sorted(root.rglob("package.xml")):
        name = etree.parse(str(manifest)).getroot().findtext("name")
        if name:
            packages[name.strip()] = manifest.parent
    return packages


def _instantiates(path: Path) -> bool:
    """Whether a xacro file does more at its top level than define macros, properties and arguments."""
    root = etree.parse(str(path)).getroot()
    for element in root:
        if not isinstance(element.tag, str):
            continue  # comments
        namespace, _, local = element.tag[1:].partition("}") if element.tag.startswith("{") else ("", "", element.tag)
        if namespace and "xacro" not in namespace:
            continue  # e.g. gazebo extensions
        if "xacro" in namespace and local in ("macro", "property", "include", "arg"):
            continue
        return True
    return False


def top_level_xacros(root: Path) -> list[tuple[str, Path]]:
    """(repository, file) of every top-level robot xacro: ``<repo>/<package>/urdf/*.xacro`` that instantiates."""
    found = []
    for repository in REPOSITORIES:
        for path in sorted((root / repository).glob("*/urdf/*.xacro")):
            if _instantiates(path):
                found.append((repository, path))
    return found


def install_find(packages: dict[str, Path]) -> str:
    """Make xacro's ``$(find pkg)`` answer from ``packages``; returns how ``find`` is resolved."""
    try:
        import ament_index_python.packages  # noqa: F401

        return "ament_index_python"
    except ImportError:
        pass

    class PackageNotFoundError(KeyError):
        """No package of that name under the packages folder."""

    def get_package_share_directory(name: str) -> str:
        if name not in packages:
            raise PackageNotFoundError(f"package {name!r} is not under the packages folder")
        return str(packages[name])

    module = types.ModuleType("ament_index_python.packages")
    module.PackageNotFoundError = PackageNotFoundError
    module.get_package_share_directory = get_package_share_directory
    parent = types.ModuleType("ament_index_python")
    parent.packages = module
    sys.modules["ament_index_python"] = parent
    sys.modules["ament_index_python.packages"] = module
    return "a stand-in for ament_index_python over the packages folder"


def expansion_category(message: str) -> str:
    """A short category for an expansion failure, from xacro's message."""
    if "Undefined substitution argument" in message:
        return "a required xacro argument has no default"
    if "Is a directory" in message:
        return "an argument's empty default names a folder (a yaml file is wanted)"
    if "PackageNotFoundError" in message or "not under the packages folder" in message:
        return "a package outside the fetched repositories"
    return "other"


def expand(path: Path, cache: Path, key: str) -> tuple[Path | None, str | None]:
    """Expand one xacro into ``cache``; (urdf, None) or (None, the error)."""
    import xacro

    try:
        document = xacro.process_file(str(path))
    except Exception as error:  # xacro raises many kinds; each is a recorded failure
        return None, f"{type(error).__name__}: {error}"
    target = cache / (key.replace("/", "__") + ".urdf")
    target.write_text(document.toprettyxml(indent="  "))
    return target, None


# --- 2. loading ----------------------------------------------------------------------------------
def structure(urdf: Path) -> dict[str, Any]:
    """What the file holds, to explain a refusal: joint counts by type, mimic joints, roots."""
    robot = etree.parse(str(urdf)).getroot()
    joints = robot.findall("joint")
    kinds = Counter(joint.get("type") for joint in joints)
    mimic = [joint.get("name") for joint in joints if joint.find("mimic") is not None]
    children = {joint.find("child").get("link") for joint in joints}
    roots = [link.get("name") for link in robot.findall("link") if link.get("name") not in children]
    free = sum(1 for joint in joints if joint.get("type") != "fixed" and joint.find("mimic") is None)
    return {"joint_types": dict(kinds), "mimic_joints": mimic, "free_joints": free, "roots": roots}


def refusal_category(message: str, facts: dict[str, Any]) -> str:
    """A short category for a refusal, from ``load_urdf``'s message and the file's structure."""
    if "root links" in message:
        return "several root links"
    if "moves off it" in message:
        moving = message.split("joint '", 1)[1].split("'", 1)[0] if "joint '" in message else ""
        if moving in facts["mimic_joints"] and facts["free_joints"] == 6:
            return "6R with an off-chain mimic joint (balancing cylinder)"
        return "branches (several arms or axes off the chain)"
    if "mimics" in message:
        return "mimic joint on the chain"
    if "revolute joints between" in message:
        return "not 6R (other than 6 revolute joints on the chain)"
    if "prismatic" in message or "floating" in message or "planar" in message:
        return "prismatic or other joint on the chain"
    if "several tip links" in message:
        return "several tips (pass tip_link)"
    if "continuous" in message:
        return "continuous joint"
    return "other"


def default_tip(urdf) -> tuple[str, str]:
    """(base, tip) by load_urdf's documented rule, on a yourdfpy model: the root, the deepest leaf, tool0 among ties."""
    robot = urdf.robot
    children: dict[str, list] = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append(joint)
    base = urdf.base_link
    leaves, stack = [], [(base, 0)]
    while stack:
        link, movable = stack.pop()
        below = children.get(link, [])
        if not below:
            leaves.append((movable, link))
        stack.extend((joint.child, movable + (joint.type != "fixed")) for joint in below)
    most = max(count for count, _ in leaves)
    best = sorted(link for count, link in leaves if count == most)
    return base, "tool0" if "tool0" in best else best[0]


def fk_check(arm: ChainGeometry, urdf_path: Path) -> dict[str, float]:
    """Largest difference (mm, rad) between the chain's FK and yourdfpy's scene FK, base to tip, at random joints."""
    import yourdfpy

    urdf = yourdfpy.URDF.load(str(urdf_path), load_meshes=False, build_collision_scene_graph=False)
    base, tip = default_tip(urdf)
    rng = np.random.default_rng(FK_SEED)
    q = rng.uniform(arm.joint_limits[:, 0], arm.joint_limits[:, 1], size=(FK_SAMPLES, 6))
    ours = forward_kinematics(arm, q)
    position, rotation = [], []
    for row in q:
        urdf.update_cfg(dict(zip(arm.joint_names, row, strict=True)))
        T = urdf.get_transform(frame_to=tip, frame_from=base)
        position.append(T[:3, 3])
        rotation.append(T[:3, :3])
    position_mm = 1e3 * np.linalg.norm(ours.position - np.array(position), axis=1)
    return {
        "base": base,
        "tip": tip,
        "position_mm": float(position_mm.max()),
        "orientation_rad": float(geodesic_angle(ours.rotation, np.array(rotation)).max()),
    }


def load(urdf: Path) -> dict[str, Any]:
    """``load_urdf`` and ``gym.make`` on one URDF: the outcome, the wrist, the FK check."""
    facts = structure(urdf)
    record: dict[str, Any] = {"structure": facts}
    try:
        arm = load_urdf(urdf)
    except ValueError as error:
        record.update(outcome="refused", message=str(error), category=refusal_category(str(error), facts))
        return record
    record.update(
        outcome="loaded-spherical" if arm.has_cross_point else "loaded-offset",
        robot_name=arm.name,
        joint_names=list(arm.joint_names),
        joint_limits_deg=np.round(np.degrees(arm.joint_limits), 3).tolist(),
        wrist_offset_mm=1e3 * arm.wrist_offset,
        reach_m=arm.reach,
    )
    try:
        env = gym.make("ArmIK-v0", robot=str(urdf))
        same = env.unwrapped.robot.geometry.joint_names == arm.joint_names
        env.close()
        record["gym_make"] = "ok" if same else "ok, other joints than load_urdf's"
    except Exception as error:  # recorded, the survey goes on
        record["gym_make"] = f"{type(error).__name__}: {error}"
    try:
        record["fk_check"] = fk_check(arm, urdf)
    except Exception as error:
        record["fk_check"] = {"error": f"{type(error).__name__}: {error}"}
    return record


# --- 3. learning ---------------------------------------------------------------------------------
def _clearance(arm: ChainGeometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sine of the axis 4-6 angle, the wrist centre's distance from axis 1 / reach, the arm Jacobian's conditioning."""
    T = frames(arm, q)
    z, o, centre = T[:, :, :3, 2], T[:, :, :3, 3], cross_point(arm, q)
    wrist = np.abs(np.einsum("ij,ij->i", z[:, 3], np.cross(z[:, 4], z[:, 5])))
    r = centre - o[:, 0]
    shoulder = np.linalg.norm(r - np.einsum("ij,ij->i", r, z[:, 0])[:, None] * z[:, 0], axis=1) / arm.reach
    J = np.stack([np.cross(z[:, k], centre - o[:, k]) for k in range(3)], axis=2)
    conditioning = np.abs(np.linalg.det(J)) / np.prod(np.linalg.norm(J, axis=1), axis=1)
    return wrist, shoulder, conditioning


def _interval(limits: np.ndarray, centre: float, half: float) -> tuple[float, float]:
    """``centre +- half``, shrunk symmetrically to fit the limits."""
    centre = float(np.clip(centre, *limits))
    half = min(half, centre - limits[0], limits[1] - centre)
    return centre - half, centre + half


def _starts(limits: np.ndarray, width: float, step: float) -> np.ndarray:
    """Lower ends of the intervals of ``width`` inside ``limits``: multiples of ``step`` (else the lower limit)."""
    width = min(width, limits[1] - limits[0])
    first, last = np.ceil(limits[0] / step - 1e-9) * step, limits[1] - width
    starts = np.arange(first, last + 1e-9, step)
    return starts if len(starts) else np.array([limits[0]])


def reference_box(arm: ChainGeometry) -> tuple[np.ndarray, dict[str, float]]:
    """A reference box for a URDF arm, and its measured clearance from the singularities.

    The catalogue's widths (``HALF_WIDTH_DEG``) around theta_1 = theta_4 = theta_6 = 0; theta_5's
    85 deg interval (5 deg grid) farthest from the wrist singularity, theta_2 and theta_3's
    80 x 60 deg box (5 deg grid) whose worst point is farthest from the shoulder and elbow
    singularities, each relative to ``CLEARANCE``. Joints whose limits are narrower keep all of them.
    """
    limits = arm.joint_limits
    half = np.radians(HALF_WIDTH_DEG)
    box = np.array([_interval(limits[i], 0.0, half[i]) for i in range(6)])
    step = np.radians(5.0)
    centre = box.mean(axis=1)

    best = (-np.inf, None)
    # Descending: of two mirror intervals (theta_5 and -theta_5 clear alike), the positive one wins.
    for low in _starts(limits[4], 2 * half[4], step)[::-1]:
        q = np.tile(centre, (18, 1))
        q[:, 4] = np.linspace(low, low + min(2 * half[4], limits[4, 1] - limits[4, 0]), 18)
        score = _clearance(arm, q)[0].min()
        if score > best[0] + 1e-9:
            best = (score, low)
    box[4] = best[1], best[1] + min(2 * half[4], limits[4, 1] - limits[4, 0])

    lows2, lows3 = _starts(limits[1], 2 * half[1], step), _starts(limits[2], 2 * half[2], step)
    w2, w3 = min(2 * half[1], np.ptp(limits[1])), min(2 * half[2], np.ptp(limits[2]))
    grid2, grid3 = np.meshgrid(np.linspace(0, w2, 9), np.linspace(0, w3, 7), indexing="ij")
    corners = np.stack([grid2.ravel(), grid3.ravel()], axis=1)
    starts = np.array([(a, b) for a in lows2 for b in lows3])
    q = np.tile(box.mean(axis=1), (len(starts) * len(corners), 1))
    q[:, 1:3] = (starts[:, None, :] + corners[None, :, :]).reshape(-1, 2)
    _, shoulder, conditioning = _clearance(arm, q)
    score = np.minimum(shoulder / CLEARANCE[1], conditioning / CLEARANCE[2]).reshape(len(starts), -1).min(axis=1)
    low2, low3 = starts[int(np.argmax(score))]
    box[1], box[2] = (low2, low2 + w2), (low3, low3 + w3)

    sample = np.random.default_rng(3).uniform(box[:, 0], box[:, 1], size=(20_000, 6))
    wrist, shoulder, conditioning = _clearance(arm, sample)
    measured = {
        "wrist_sine": float(wrist.min()),
        "shoulder": float(shoulder.min()),
        "conditioning": float(conditioning.min()),
    }
    measured["clear"] = bool(all(value > bound for value, bound in zip(measured.values(), CLEARANCE, strict=False)))
    return box, measured


class _ResidualProbe:
    """Passes ``predict`` through with ``return_residual=True`` and keeps the residuals of the last call."""

    def __init__(self, ik: Any) -> None:
        self.ik = ik
        self.movements_ = getattr(ik, "movements_", -1)
        self.residual: np.ndarray | None = None

    def predict(self, X: np.ndarray) -> np.ndarray:
        joints, residual = self.ik.predict(X, return_residual=True)
        self.residual = np.asarray(residual, dtype=np.float64)
        return joints


def _supports_residual(ik: Any) -> bool:
    try:
        return "return_residual" in inspect.signature(ik.predict).parameters
    except (TypeError, ValueError):
        return False


def learn_one(robot: Any, workspace: str, run: str) -> dict[str, Any]:
    """Train one learner on a fresh ``gym.make("ArmIK-v0", robot=robot, workspace=workspace)`` and evaluate it.

    ``robot`` is anything the env takes (a catalogue name, a description, a URDF path); the learners
    get the env's nominal geometry. The numbers, or the exception.
    """
    kind, strategy, movements = RUNS[run]
    env = gym.make("ArmIK-v0", robot=robot, workspace=workspace)
    try:
        arm = env.unwrapped.robot.nominal_geometry
        env.reset(seed=TRAIN_SEED)
        ik = exact_decomposition(arm.joint_limits) if kind == "exact" else CalibratedIK(arm)
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            train(ik, env, strategy=strategy, movements=movements, random_state=TRAIN_SEED)
            fitted = time.perf_counter()
            probe = _ResidualProbe(ik) if _supports_residual(ik) else ik
            result = evaluate(probe, env, n_queries=QUERIES, random_state=QUERY_SEED)
        record = {
            "movements": int(result.movements),
            "success_pct": 100.0 * result.success_rate,
            "position_mean_mm": float(result.position_mm.mean()),
            "position_max_mm": float(result.position_mm.max()),
            "orientation_mean_rad": float(result.orientation_rad.mean()),
            "orientation_max_rad": float(result.orientation_rad.max()),
            "outside_limits": result.n_outside_limits,
            "wrong": int(np.sum(_off(result))),
            "silent_wrong": None,
            "flagged_wrong": None,
            "false_alarms": None,
            "unchecked": None,
            "train_s": fitted - start,
            "evaluate_s": time.perf_counter() - fitted,
            "warnings": sorted({f"{w.category.__name__}: {str(w.message)[:160]}" for w in caught}),
        }
        if isinstance(probe, _ResidualProbe):
            record.update(trust(result, probe.residual))
        return record
    except Exception as error:  # one failure must not stop the survey
        stack = traceback.extract_tb(error.__traceback__)[-3:]
        where = [f"{Path(frame.filename).name}:{frame.lineno} in {frame.name}" for frame in stack]
        return {"error": f"{type(error).__name__}: {error}", "where": where}
    finally:
        env.close()


def _off(result: Any) -> np.ndarray:
    """Answers (n,) more than 1 mm or 0.01 rad from their query on the robot (the limits aside)."""
    return (result.position_mm > TOLERANCE[0]) | (result.orientation_rad > TOLERANCE[1])


def trust(result: Any, residual: np.ndarray) -> dict[str, Any]:
    """The self-check against the robot: silent and flagged wrong answers, false alarms, the silent ones' details.

    Wrong: more than 1 mm or 0.01 rad off on the robot. Silent: wrong while the residual claims
    at most ``RESIDUAL_CLAIM``. Flagged: wrong and the residual above it. False alarm: right and
    the residual above it. Unchecked: NaN residuals (no forward model).
    """
    off = _off(result)
    claimed = residual <= RESIDUAL_CLAIM  # NaN compares False: an unchecked answer claims nothing
    flagged = residual > RESIDUAL_CLAIM
    silent = np.flatnonzero(off & claimed)
    outside = result.outside_limits if result.outside_limits is not None else np.zeros(len(off), dtype=bool)
    return {
        "silent_wrong": len(silent),
        "flagged_wrong": int(np.sum(off & flagged)),
        "false_alarms": int(np.sum(~off & flagged)),
        "unchecked": int(np.sum(np.isnan(residual))),
        "outside_limits_claimed": int(np.sum(outside & claimed)),
        "residual_max_m": float(np.nanmax(residual)) if np.any(~np.isnan(residual)) else None,
        "silent_details": [
            {
                "query": int(i),
                "position_mm": float(result.position_mm[i]),
                "orientation_rad": float(result.orientation_rad[i]),
                "residual_m": float(residual[i]),
                "outside_limits": bool(outside[i]),
            }
            for i in silent[:20]
        ],
    }


def learn_runs(robot: Any) -> dict[str, Any]:
    """``learn_one`` for every workspace of ``WORKSPACES`` and run of ``RUNS``, keyed ``workspace/run``."""
    return {f"{workspace}/{run}": learn_one(robot, workspace, run) for workspace in WORKSPACES for run in RUNS}


def learn(urdf: Path) -> dict[str, Any]:
    """Every workspace and run of ``RUNS`` on one spherical-wrist arm."""
    arm = load_urdf(urdf)
    box, clearance = reference_box(arm)
    arm = load_urdf(urdf, reference=box)
    record: dict[str, Any] = {"reference_deg": np.round(np.degrees(box), 2).tolist(), "reference_clearance": clearance}
    record.update(learn_runs(arm))
    return record


# --- 4. reporting --------------------------------------------------------------------------------
def _cell(run: dict[str, Any] | None) -> str:
    if run is None:
        return ""
    if "error" in run:
        return "error"
    silent = "n/a" if run["silent_wrong"] is None else str(run["silent_wrong"])
    flagged = "n/a" if run.get("flagged_wrong") is None else str(run["flagged_wrong"])
    outside = f", {run['outside_limits']} out" if run["outside_limits"] else ""
    return (
        f"{run['success_pct']:.1f}% / {run['position_max_mm']:.3g} mm / {run['orientation_max_rad']:.3g} rad / "
        f"{silent} / {flagged}{outside}"
    )


COUNTS = ("wrong", "silent_wrong", "flagged_wrong", "false_alarms", "unchecked")


def totals(arms: list[tuple[str, dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Per ``workspace/run``, over the arms ``(label, learning)``: answers, successes, worst errors, counts."""
    out: dict[str, dict[str, Any]] = {}
    for workspace in WORKSPACES:
        for run in RUNS:
            key = f"{workspace}/{run}"
            runs = [(label, learning[key]) for label, learning in arms if key in learning]
            good = [(label, r) for label, r in runs if "error" not in r]
            total: dict[str, Any] = {"arms": len(runs), "errors": len(runs) - len(good)}
            if good:
                worst_p = max(good, key=lambda item: item[1]["position_max_mm"])
                worst_o = max(good, key=lambda item: item[1]["orientation_max_rad"])
                total.update(
                    answers=QUERIES * len(good),
                    success_pct=sum(r["success_pct"] for _, r in good) / len(good),
                    arms_all_right=sum(1 for _, r in good if r["success_pct"] == 100.0),
                    position_max_mm=worst_p[1]["position_max_mm"],
                    position_max_arm=worst_p[0],
                    orientation_max_rad=worst_o[1]["orientation_max_rad"],
                    orientation_max_arm=worst_o[0],
                    outside_limits=sum(r["outside_limits"] for _, r in good),
                )
                for name in COUNTS:
                    values = [r.get(name) for _, r in good]
                    total[name] = None if any(v is None for v in values) else sum(values)
            out[key] = total
    return out


def totals_table(summary: dict[str, dict[str, Any]]) -> list[str]:
    """Markdown lines: one row per ``workspace/run`` of ``totals``."""
    lines = [
        "| workspace | run | arms | answers | success | arms at 100% | worst position (mm, arm) | "
        "worst orientation (rad, arm) | wrong | silent wrong | flagged wrong | false alarms | outside limits |",
        "|" + "---|" * 13,
    ]
    for key, t in summary.items():
        workspace, run = key.split("/")
        if "answers" not in t:
            lines.append(f"| {workspace} | `{run}` | {t['arms']} | errors: {t['errors']} |" + " |" * 9)
            continue
        count = {name: "n/a" if t[name] is None else str(t[name]) for name in COUNTS}
        lines.append(
            f"| {workspace} | `{run}` | {t['arms']} | {t['answers']} | {t['success_pct']:.2f}% | "
            f"{t['arms_all_right']} | "
            f"{t['position_max_mm']:.3g} (`{t['position_max_arm']}`) | "
            f"{t['orientation_max_rad']:.3g} (`{t['orientation_max_arm']}`) | {count['wrong']} | "
            f"{count['silent_wrong']} | {count['flagged_wrong']} | {count['false_alarms']} | {t['outside_limits']} |"
        )
    return lines


CELL_LEGEND = (
    "each cell is success (within 1 mm and 0.01 rad, inside the limits) / worst position / worst orientation / "
    "silent wrong answers (more than 1 mm or 0.01 rad off on the robot while the self-check residual of "
    "`predict(X, return_residual=True)` is at most 1e-3 m) / flagged wrong answers (off, and the residual above "
    "1e-3 m), then answers outside the limits if any"
)


def table(results: dict[str, Any]) -> str:
    """The Markdown report: the counts, then one row per file."""
    files = results["files"]
    outcomes = Counter(entry.get("outcome", "expansion failed") for entry in files)
    refusals = Counter(entry["category"] for entry in files if entry.get("outcome") == "refused")
    failures = Counter(entry["expansion_category"] for entry in files if "expansion_error" in entry)
    lines = [
        "# ROS-Industrial arm descriptions: loading and learning",
        "",
        f"{len(files)} top-level xacro files of {len(REPOSITORIES)} repositories (commits below), xacro "
        f"{results['xacro_version']}, `$(find pkg)` through {results['find']}. "
        f"Expanded: {sum(1 for e in files if e.get('urdf'))}; failed: {outcomes['expansion failed']}.",
        "",
        "| outcome | files |",
        "|---|---|",
        *(f"| {name} | {count} |" for name, count in sorted(outcomes.items())),
        *(f"| refused: {name} | {count} |" for name, count in sorted(refusals.items())),
        *(f"| expansion failed: {name} | {count} |" for name, count in sorted(failures.items())),
        "",
        f"Learning, spherical-wrist arms: {CELL_LEGEND}. "
        f"{QUERIES} queries (seed {QUERY_SEED}), training seed {TRAIN_SEED}. Runs: "
        + "; ".join(f"`{name}` {kind} {strategy} {n}" for name, (kind, strategy, n) in RUNS.items())
        + ". FK: largest difference from yourdfpy's scene FK at "
        f"{FK_SAMPLES} random joint vectors (mm / rad).",
        "",
    ]
    checks = [entry["fk_check"] for entry in files if "position_mm" in entry.get("fk_check", {})]
    if checks:
        lines += [
            f"FK check over the {len(checks)} loaded chains: at most "
            f"{max(c['position_mm'] for c in checks):.1e} mm and {max(c['orientation_rad'] for c in checks):.1e} rad.",
            "",
        ]
    learned = [
        (f"{e['repository']}/{e['arm']}", e["learning"])
        for e in files
        if "error" not in e.get("learning", {"error": 1})
    ]
    if learned:
        spherical = sum(1 for entry in files if entry.get("outcome") == "loaded-spherical")
        subset = results.get("per_family")
        lines += [
            f"Totals over the {len(learned)} spherical-wrist arms learned (of {spherical} loaded"
            + (f"; the first {subset} of each repository" if subset else "")
            + "): success is the mean over the arms; silent wrong answers are off on the robot while the self-check "
            "passes, flagged ones are off and flagged, false alarms are right and flagged.",
            "",
            *totals_table(totals(learned)),
            "",
        ]
    header = ["arm", "source", "outcome", "wrist offset (mm)", "FK check (mm / rad)", "workspace", *RUNS]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for entry in files:
        outcome = entry.get("outcome", "expansion failed")
        if outcome == "refused":
            outcome = f"refused: {entry['category']}"
        elif outcome == "expansion failed":
            outcome = f"expansion failed: {entry['expansion_category']}"
        fk = entry.get("fk_check", {})
        fk_cell = (
            f"{fk['position_mm']:.1e} / {fk['orientation_rad']:.1e}" if "position_mm" in fk else fk.get("error", "")
        )
        offset = f"{entry['wrist_offset_mm']:.3g}" if "wrist_offset_mm" in entry else ""
        row = [f"`{entry['arm']}`", f"{entry['repository']}: `{entry['path']}`", outcome, offset, fk_cell]
        learning = entry.get("learning")
        if not learning:
            lines.append("| " + " | ".join([*row, "", *[""] * len(RUNS)]) + " |")
        elif "error" in learning:
            lines.append("| " + " | ".join([*row, f"error: {learning['error']}", *[""] * len(RUNS)]) + " |")
        else:
            for workspace in WORKSPACES:
                cells = [_cell(learning.get(f"{workspace}/{run}")) for run in RUNS]
                lines.append("| " + " | ".join([*row, workspace, *cells]) + " |")
                row = ["", "", "", "", ""]
    lines += [
        "",
        "Reference boxes (deg, chosen by `reference_box`) and their clearance over 20,000 samples: the smallest "
        "sine of the axis 4-6 angle, distance of the wrist centre from axis 1 / reach, normalised Jacobian "
        f"determinant of the wrist centre in theta_1..3 (bounds {CLEARANCE[0]:.3f}, {CLEARANCE[1]}, {CLEARANCE[2]}).",
        "",
        "| arm | source | theta_1 | theta_2 | theta_3 | theta_4 | theta_5 | theta_6 | clearance | clear |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for entry in files:
        learning = entry.get("learning", {})
        if "reference_deg" not in learning:
            continue
        box = [f"{low:g}..{high:g}" for low, high in learning["reference_deg"]]
        c = learning["reference_clearance"]
        lines.append(
            f"| `{entry['arm']}` | {entry['repository']}: `{entry['path']}` | {' | '.join(box)} | "
            f"{c['wrist_sine']:.2f} / {c['shoulder']:.2f} / {c['conditioning']:.2f} | {'yes' if c['clear'] else 'no'} |"
        )
    lines += ["", "| repository | commit |", "|---|---|"]
    lines += [f"| https://github.com/ros-industrial/{name} | {commit} |" for name, commit in results["commits"].items()]
    return "\n".join(lines) + "\n"


def _commit(folder: Path) -> str | None:
    head = folder / ".git" / "HEAD"
    if not head.is_file():
        return None
    ref = head.read_text().strip()
    if ref.startswith("ref: "):
        target = folder / ".git" / ref[5:]
        return target.read_text().strip() if target.is_file() else None
    return ref


def _scrub(value: Any, folders: dict[str, str]) -> Any:
    """``value`` with the local folders in its strings replaced by their names, for results that travel."""
    if isinstance(value, str):
        for folder, name in folders.items():
            value = value.replace(folder, name)
        return value
    if isinstance(value, dict):
        return {key: _scrub(item, folders) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_scrub(item, folders) for item in value]
    return value


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("packages", type=Path, help="folder holding the cloned repositories")
    parser.add_argument("--cache", type=Path, required=True, help="folder for the expanded URDFs")
    parser.add_argument("--out", type=Path, default=Path("docs/results/ros-arms"))
    parser.add_argument("--per-family", type=int, default=None, help="learn on the first N spherical arms a repository")
    parser.add_argument("--skip-learning", action="store_true")
    parser.add_argument("--commits", type=Path, help="JSON repository -> commit, for checkouts without .git")
    parser.add_argument(
        "--resume", action="store_true", help="keep the files of --out's results.json measured with the same settings"
    )
    args = parser.parse_args(argv)
    args.packages, args.cache = args.packages.resolve(), args.cache.resolve()  # absolute: scrubbed from the results
    args.cache.mkdir(parents=True, exist_ok=True)
    args.out.mkdir(parents=True, exist_ok=True)
    from importlib.metadata import version

    commits = json.loads(args.commits.read_text()) if args.commits else {}
    results: dict[str, Any] = {
        "xacro_version": version("xacro"),
        "find": install_find(find_packages(args.packages)),
        "commits": {name: commits.get(name) or _commit(args.packages / name) for name in REPOSITORIES},
        "runs": {name: list(spec) for name, spec in RUNS.items()},
        "per_family": args.per_family,
        "files": [],
    }
    done: dict[tuple[str, str], dict[str, Any]] = {}
    previous = args.out / "results.json"
    if args.resume and previous.is_file():
        old = json.loads(previous.read_text())
        same = all(old.get(key) == results[key] for key in ("xacro_version", "find", "commits", "runs", "per_family"))
        if not same:
            parser.error(f"--resume: {previous} was measured with other settings (xacro, commits, runs, --per-family)")
        done = {(entry["repository"], entry["path"]): entry for entry in old["files"]}
    learned: Counter[str] = Counter()
    folders = {str(args.cache): "CACHE", str(args.packages): "DIR"}
    for repository, path in top_level_xacros(args.packages):
        relative = path.relative_to(args.packages / repository).as_posix()
        if (repository, relative) in done:
            entry = done[(repository, relative)]
            learned[repository] += "learning" in entry
            results["files"].append(entry)
            continue
        entry: dict[str, Any] = {"arm": path.stem, "repository": repository, "path": relative}
        start = time.perf_counter()
        urdf, error = expand(path, args.cache, f"{repository}/{relative}")
        if error is not None:
            entry.update(expansion_error=error, expansion_category=expansion_category(error))
        else:
            entry["urdf"] = urdf.name
            try:
                entry.update(load(urdf))
            except Exception as failure:  # one file must not stop the survey
                entry.update(outcome="error", message=f"{type(failure).__name__}: {failure}")
            wanted = args.per_family is None or learned[repository] < args.per_family
            if entry.get("outcome") == "loaded-spherical" and not args.skip_learning and wanted:
                learned[repository] += 1
                try:
                    entry["learning"] = learn(urdf)
                except Exception as failure:
                    entry["learning"] = {"error": f"{type(failure).__name__}: {failure}"}
        entry["seconds"] = time.perf_counter() - start
        results["files"].append(entry)
        print(
            f"{repository}/{relative}: {entry.get('outcome', 'expansion failed')} ({entry['seconds']:.1f} s)",
            flush=True,
        )
        # Written after every file: a long run that stops keeps what it measured.
        scrubbed = _scrub(results, folders)
        (args.out / "results.json").write_text(json.dumps(scrubbed, indent=1, default=float) + "\n")
        (args.out / "table.md").write_text(table(scrubbed))


if __name__ == "__main__":
    main()
