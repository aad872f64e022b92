"""The ABB IRB 120 laser-tracker data set as a measurement log, and its cross-validated calibration report.

The data set (icelinker/Robot-Calibration-LaserTracker on GitHub: 1000 configurations, three
reflectors on the tool and three on the base, a FARO tracker, joints in deg, points in mm) has no
licence file, so it is not shipped: fetch it, then point this script at its ``4-DataProcess/Input``
folder and at the ROS-Industrial IRB 120 description (``abb_irb120_support/urdf/irb120_3_58.xacro``
expanded to URDF)::

    git clone https://github.com/icelinker/Robot-Calibration-LaserTracker
    python benchmarks/bench_irb120_tracker.py Robot-Calibration-LaserTracker/4-DataProcess/Input \\
        irb120_3_58.urdf --out docs/results/irb120-tracker --data-commit <its commit>

It writes the log (``irb120.csv``, in a temporary folder), runs ``ik-compare measurements`` on all
usable poses (5 folds) and on 36-pose subsets (5 folds within each of 10 random subsets), and
writes both reports with the command and the data set's commit into ``--out``. Configurations
whose base reflectors moved (farther than 0.2 mm from their median: the base or the tracker was
bumped) or were not seen are dropped here, as the data set's own processing does; the log's checks drop the rows
where the tracker lost a reflector (all zeros).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from comparison.cli import main as ik_compare
from ik_env import load_urdf
from learners.measurements import MeasurementLog, read_log, write_log
from learners.registration import TrackerCalibration, export_calibration

BASE_MOVED_M = 2e-4


def convert(folder: Path, out: Path) -> tuple[Path, int]:
    """The data set's text files as a log at ``out``; returns it and the configurations dropped for the base.

    Dropped: configurations where a base reflector was not seen or moved.
    """
    joints = np.loadtxt(folder / "measured_joints.txt")
    tool = np.stack([np.loadtxt(folder / f"measured_SMR_{k}.txt") for k in (1, 2, 3)], axis=1) * 1e-3
    base = np.stack([np.loadtxt(folder / f"measured_base_{k}.txt") for k in (1, 2, 3)], axis=1) * 1e-3
    unseen = np.all(base == 0.0, axis=2).any(axis=1)
    moved = np.linalg.norm(base - np.median(base[~unseen], axis=0), axis=2).max(axis=1) > BASE_MOVED_M
    # Unseen base reflectors cannot vouch for the base; rows where a tool reflector was lost are kept
    # here for the log's checks to drop, with their warning.
    moved |= unseen
    log = MeasurementLog(np.radians(joints[~moved]), points=tool[~moved], source=str(out))
    write_log(out, log, unit="mm", angles="deg")
    return out, int(moved.sum())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, help="the data set's 4-DataProcess/Input folder")
    parser.add_argument("urdf", type=Path, help="the IRB 120 URDF (irb120_3_58, expanded)")
    parser.add_argument("--out", type=Path, required=True, help="where the reports go")
    parser.add_argument("--data-commit", default="unknown", help="the data set's git commit, for the record")
    parser.add_argument("--subset-seeds", type=int, default=10, help="random 36-pose subsets (default: 10)")
    parser.add_argument("--jobs", default="1", help="parallel runs, as for ik-compare (default: 1)")
    options = parser.parse_args(argv)
    options.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        csv, moved = convert(options.data, Path(tmp) / "irb120.csv")
        print(f"dropped {moved} configurations whose base reflectors moved or were not seen", file=sys.stderr)
        runs = {
            "all": ["--folds", "5"],
            "subset36": ["--folds", "5", "--subset", "36", "--seeds", str(options.subset_seeds)],
        }
        record = {"data_commit": options.data_commit, "dropped_base_moved": moved, "runs": {}}
        for name, extra in runs.items():
            command = ["measurements", str(csv), "--robot", str(options.urdf), *extra, "--out", str(Path(tmp) / name)]
            start = time.perf_counter()
            ik_compare([*command, "--no-progress", "--jobs", options.jobs])
            seconds = time.perf_counter() - start
            produced = Path(tmp) / name / "measurements"
            for file in ("results.md", "results.json"):  # with the file names only, not this machine's paths
                text = (produced / file).read_text().replace(str(csv), csv.name)
                (options.out / f"{name}-{file}").write_text(text.replace(str(options.urdf), options.urdf.name))
            shown = ["ik-compare", "measurements", "irb120.csv", "--robot", "irb120_3_58.urdf", *extra]
            record["runs"][name] = {"command": " ".join(shown), "seconds": round(seconds, 1)}
        nominal = load_urdf(options.urdf)
        calibration = TrackerCalibration(nominal).fit(read_log(csv, nominal))
        export_calibration(calibration, Path(tmp) / "export")
        record["all_poses"] = {
            "poses": len(calibration.residuals(read_log(csv, nominal))),
            "tracker_from_base": calibration.tracker_from_base_.tolist(),
            "flange_points_mm": (calibration.flange_points_ * 1e3).tolist(),
            "training_rms_mm": calibration.position_rms_ * 1e3,
            "identified": calibration.identified_,
        }
    (options.out / "record.json").write_text(json.dumps(record, indent=1) + "\n")
    print(json.dumps(record["runs"], indent=1))


if __name__ == "__main__":
    main()
