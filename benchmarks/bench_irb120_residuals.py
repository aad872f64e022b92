"""What `AdaptiveIK` leaves on the ABB IRB 120 tracker data: the tracker's own noise, and what the residuals follow.

The cross-validated report (``bench_irb120_tracker.py``) puts ``AdaptiveIK`` at 0.335 mm mean
held-out position error on the 982 usable poses. This script asks where that error comes from:

1. The tracker: the three base reflectors stay still during the whole run, so their scatter is
   the tracker's repeatability at 2.6-3.1 m; the three tool reflectors are one rigid triad, so the
   scatter of their distances is its noise along those lines.
2. The held-out residuals of ``AdaptiveTracker`` (5 folds, the report's split: seed 0, a
   permutation of the poses cut in five), pooled, then predicted from candidate explanations by a
   second 5-fold cross-validation among them (ridge with its penalty chosen inside the folds): the
   log order (drift), each joint's direction and size of motion since the previous pose
   (backlash), per-joint harmonics (gear errors), the tool's position and orientation in the
   tracker's frame (the tracker's own errors), and nearest neighbours in joint space (anything
   smooth on the scale of the poses' spacing). A row's figure is the mean error left.
3. How the residuals' size varies with the configuration (their correlation with each joint).

Run (the data set is not shipped, see ``bench_irb120_tracker.py``)::

    python benchmarks/bench_irb120_residuals.py DATA_FOLDER irb120_3_58.urdf
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from bench_irb120_tracker import convert
from sklearn.linear_model import HuberRegressor, RidgeCV
from sklearn.model_selection import KFold, cross_val_predict
from sklearn.neighbors import KNeighborsRegressor

from ik_env import load_urdf
from learners.measurements import read_log
from learners.tracker_adaptive import AdaptiveTracker


def tracker_noise(folder: Path) -> list[str]:
    """The static base reflectors' scatter and the tool triad's distance scatter (mm), as report lines."""
    base = np.stack([np.loadtxt(folder / f"measured_base_{k}.txt") for k in (1, 2, 3)], axis=1)
    tool = np.stack([np.loadtxt(folder / f"measured_SMR_{k}.txt") for k in (1, 2, 3)], axis=1)
    seen = ~np.all(base == 0.0, axis=2).any(axis=1) & ~np.all(tool == 0.0, axis=2).any(axis=1)
    still = np.linalg.norm(base - np.median(base[seen], axis=0), axis=2).max(axis=1) <= 0.2  # as convert drops
    base, tool = base[seen & still], tool[seen & still]
    scatter = base - base.mean(axis=0)
    pairs = ((0, 1), (1, 2), (0, 2))
    triad = [np.linalg.norm(tool[:, i] - tool[:, j], axis=1).std() for i, j in pairs]
    return [
        f"- base reflectors, {len(base)} readings each, 2.6-3.1 m from the tracker: scatter per axis "
        f"{scatter.std(axis=0).min():.3f}-{scatter.std(axis=0).max():.3f} mm (sd), "
        f"{np.linalg.norm(scatter, axis=2).mean():.3f} mm mean distance from their mean",
        f"- tool triad: its three distances' sd {min(triad):.4f}-{max(triad):.4f} mm",
    ]


def held_out_residuals(csv: Path, urdf: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joints (n, 6) rad, predicted tool frames (n, 4, 4) and residuals (n, 3) m, each pose held out once."""
    nominal = load_urdf(urdf)
    log = read_log(csv, nominal)
    order = np.random.default_rng(0).permutation(len(log))  # the report's split (seed 0)
    n = len(log)
    joints, frames, residual = np.empty((n, 6)), np.empty((n, 4, 4)), np.empty((n, 3))
    for held in np.array_split(order, 5):
        held = np.sort(held)
        model = AdaptiveTracker(nominal).fit(log.subset(np.setdiff1d(np.arange(n), held)))
        poses = log.subset(held).as_poses()
        predicted = model.predict_pose(poses.joints)
        joints[held], frames[held] = poses.joints, predicted
        residual[held] = predicted[:, :3, 3] - poses.positions
    return joints, frames, residual


def _left(features: np.ndarray, residual: np.ndarray, model: object | None = None) -> float:
    """Mean error (mm) left after predicting the residuals (n, 3) from ``features`` by 5-fold cross-validation."""
    folds = KFold(5, shuffle=True, random_state=1)
    if model is None:
        scaled = (features - features.mean(axis=0)) / (features.std(axis=0) + 1e-12)
        predicted = cross_val_predict(RidgeCV(alphas=np.logspace(-3, 4, 30)), scaled, residual, cv=folds)
    elif isinstance(model, HuberRegressor):
        scaled = (features - features.mean(axis=0)) / (features.std(axis=0) + 1e-12)
        predicted = np.column_stack([cross_val_predict(model, scaled, residual[:, a], cv=folds) for a in range(3)])
    else:
        predicted = cross_val_predict(model, features, residual, cv=folds)
    return 1e3 * float(np.linalg.norm(residual - predicted, axis=1).mean())


def probes(joints: np.ndarray, frames: np.ndarray, residual: np.ndarray) -> list[tuple[str, int, float]]:
    """(explanation, its number of features, mean error left in mm) for each candidate."""
    n = len(joints)
    motion = np.vstack([np.zeros((1, 6)), np.diff(joints, axis=0)])  # since the previous pose, in the log's order
    rows = [("log order (drift)", np.arange(n, dtype=float)[:, None], None)]
    rows += [("each joint's direction of motion (backlash)", np.sign(motion), None)]
    rows += [("direction and size of motion", np.hstack([np.sign(motion), motion]), None)]
    rows += [("direction and size of motion, Huber loss", np.hstack([np.sign(motion), motion]), HuberRegressor())]
    for harmonics in (3, 10, 40):
        k = np.arange(1, harmonics + 1)
        waves = [np.sin(joints[:, [j]] * k) for j in range(6)] + [np.cos(joints[:, [j]] * k) for j in range(6)]
        rows.append((f"per-joint harmonics 1-{harmonics} (gears)", np.hstack(waves), None))
    rows.append(("tool position in the tracker's frame", frames[:, :3, 3], None))
    rows.append(("tool orientation", frames[:, :3, :3].reshape(n, 9), None))
    for k in (1, 3, 10, 30):
        rows.append((f"{k} nearest poses in joint space", joints, KNeighborsRegressor(k, weights="distance")))
    return [(name, features.shape[1], _left(features, residual, model)) for name, features, model in rows]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, help="the data set's 4-DataProcess/Input folder")
    parser.add_argument("urdf", type=Path, help="the IRB 120 URDF (irb120_3_58, expanded)")
    options = parser.parse_args(argv)
    print("$ python benchmarks/bench_irb120_residuals.py DATA_FOLDER irb120_3_58.urdf\n")
    print("The tracker's noise")
    print("\n".join(tracker_noise(options.data)))
    with tempfile.TemporaryDirectory() as tmp:
        csv, _ = convert(options.data, Path(tmp) / "irb120.csv")
        joints, frames, residual = held_out_residuals(csv, options.urdf)
    size = 1e3 * np.linalg.norm(residual, axis=1)
    print(f"\nAdaptiveIK's held-out residuals ({len(size)} poses): mean {size.mean():.3f} mm")
    quantiles = np.percentile(size, [25, 50, 75, 90, 99])
    print("- quantiles 25/50/75/90/99%: " + ", ".join(f"{q:.3f}" for q in quantiles) + f" mm; max {size.max():.3f}")
    print("- sd per axis (x, y, z): " + ", ".join(f"{s:.3f}" for s in 1e3 * residual.std(axis=0)) + " mm")
    print(
        "- correlation of their size with each joint: "
        + ", ".join(f"q{j + 1} {np.corrcoef(size, joints[:, j])[0, 1]:+.2f}" for j in range(6))
    )
    gap = np.degrees(np.median(np.sort(np.linalg.norm(joints[:, None] - joints[None], axis=2), axis=1)[:, 1]))
    print(f"- the poses' spacing: median distance to the nearest other in joint space {gap:.0f} deg")
    print("\n| predicted from | features | mean error left (mm) |\n| --- | --- | --- |")
    print(f"| nothing | 0 | {size.mean():.4f} |")
    for name, count, left in probes(joints, frames, residual):
        print(f"| {name} | {count} | {left:.4f} |")


if __name__ == "__main__":
    main()
