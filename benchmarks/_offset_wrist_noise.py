"""The noise and latency parts of ``bench_offset_wrist.py``: ``OffsetWristIK`` against ``CalibratedIK``.

- ``noise``: 0.1 mm / 0.001 rad sensor noise (sd per axis and per rotation-vector component) at
  ``NOISE_BUDGETS`` movements. ``OffsetWristIK()`` trained by its own strategy (partially
  overlapped), then ``OffsetWristIK(nominal=arm)`` and ``CalibratedIK(arm)`` fitted on the very same
  observations of random movements in the box (``fit(X, y)``), so that the two differ only in the
  model. Errors on the true, noise-free robot; the self-check against them.
- ``latency``: one query at a time (``predict`` on a (1, 12) array: 50th, 95th and 99th percentiles)
  and the whole batch (time per query, best of three), noise-free, each learner at the budget where
  it is exact (``DirectIK`` exact at 800 movements, its 0.01 mm class), in one process: the ratios
  to ``CalibratedIK`` are the figures that survive a shared machine's load.
"""

from __future__ import annotations

import json
import time
import warnings

import numpy as np
from _offset_wrist_setup import make_env, measure
from sklearn.neighbors import KNeighborsRegressor

import ik_env
from decomposition import OffsetWristIK, SelfCheckWarning, train
from learners import CalibratedIK, exact_direct

__all__ = ["LATENCY_QUERIES", "NOISE", "NOISE_BUDGETS", "latency", "noise", "report_lines"]

NOISE = (1e-4, 1e-3)  # m, rad
NOISE_BUDGETS = (60, 200, 800)
LATENCY_QUERIES = 200
_WARM_UP = 5


def noise(arm: str, seed: int) -> list[dict]:
    rows = []
    nominal = ik_env.ROBOTS[arm]
    for budget in NOISE_BUDGETS:
        row = {"arm": arm, "seed": seed, "movements": budget}
        env = make_env(arm, seed, *NOISE)
        ik = train(OffsetWristIK(), env, strategy="partially-overlapped", movements=budget, random_state=seed)
        rows.append(row | {"learner": "offset-wrist", "strategy": "partially-overlapped"} | measure(ik, env, 400, seed))
        print(json.dumps(rows[-1]), flush=True)
        env.close()
        env = make_env(arm, seed, *NOISE)
        robot = env.unwrapped.robot
        joints = robot.workspace.sample(budget, np.random.default_rng(seed))
        observed = robot.move(joints).to_array()
        for name, ik in (("offset-wrist", OffsetWristIK(nominal=nominal)), ("calibration", CalibratedIK(nominal))):
            start = time.perf_counter()
            ik.fit(observed, joints)
            fitted = time.perf_counter() - start
            rows.append(row | {"learner": name, "strategy": "same random movements"} | measure(ik, env, 400, seed))
            rows[-1]["fit_s"] = fitted
            print(json.dumps(rows[-1]), flush=True)
        env.close()
    return rows


def _timed(ik, poses: np.ndarray) -> dict[str, float]:
    """Single-query percentiles and the batched time per query, in microseconds."""
    for i in range(_WARM_UP):  # first calls build caches (numba kernels, closed forms)
        ik.predict(poses[i : i + 1])
    single = np.empty(len(poses))
    for i in range(len(poses)):
        start = time.perf_counter()
        ik.predict(poses[i : i + 1])
        single[i] = time.perf_counter() - start
    batched = []
    for _ in range(3):
        start = time.perf_counter()
        ik.predict(poses)
        batched.append((time.perf_counter() - start) / len(poses))
    p50, p95, p99 = 1e6 * np.percentile(single, [50, 95, 99])
    return {"p50_us": p50, "p95_us": p95, "p99_us": p99, "batched_us": 1e6 * min(batched)}


def latency(arm: str, seed: int) -> list[dict]:
    nominal = ik_env.ROBOTS[arm]
    plans = {
        "offset-wrist": (lambda: OffsetWristIK(), "partially-overlapped", 200),
        "offset-wrist, 1-NN halves": (
            lambda: OffsetWristIK(KNeighborsRegressor(n_neighbors=1)),
            "partially-overlapped",
            600,
        ),
        "calibration": (lambda: CalibratedIK(nominal), "standard", 200),
        "exact direct (729 terms)": (lambda: exact_direct(nominal.joint_limits), "standard", 800),
    }
    rows = []
    for name, (make, strategy, budget) in plans.items():
        env = make_env(arm, seed)
        ik = train(make(), env, strategy=strategy, movements=budget, random_state=seed)
        robot = env.unwrapped.robot
        rng = np.random.default_rng(60_000 + seed)
        poses = robot.true_pose(robot.workspace.sample(LATENCY_QUERIES, rng)).to_array()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SelfCheckWarning)
            timing = _timed(ik, poses)
        rows.append({"arm": arm, "seed": seed, "learner": name, "movements": budget, **timing})
        rows[-1] |= {"position_mm": measure(ik, env, 200, seed)["position_mm"]}
        env.close()
    calibration = next(r for r in rows if r["learner"] == "calibration")
    for row in rows:
        row["p50_ratio"] = row["p50_us"] / calibration["p50_us"]
        row["p99_ratio"] = row["p99_us"] / calibration["p99_us"]
        row["batched_ratio"] = row["batched_us"] / calibration["batched_us"]
        print(json.dumps(row), flush=True)
    return rows


def _mean(group: list[dict], key: str) -> float:
    return float(np.mean([r[key] for r in group]))


def report_lines(results: dict) -> list[str]:
    """The noise and latency sections of ``results.md`` (those of the parts ``results`` holds)."""
    lines: list[str] = []
    if "noise" in results:
        lines += [
            "",
            f"## Sensor noise: {1e3 * NOISE[0]:g} mm / {NOISE[1]:g} rad (means over seeds; 400 noise-free queries)",
            "",
            "| arm | learner | trained on | movements | position mean / p95 mm | orientation mean / p95 rad "
            "| worst mm | self-check median / worst mm | wrong (> 1 mm or 0.01 rad) | silent wrong |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        rows = results["noise"]
        keys = sorted({(r["arm"], r["learner"], r["strategy"], r["movements"]) for r in rows})
        for arm, learner, strategy, budget in keys:
            group = [
                r
                for r in rows
                if (r["arm"], r["learner"], r["strategy"], r["movements"]) == (arm, learner, strategy, budget)
            ]
            lines.append(
                f"| {arm} | {learner} | {strategy} | {budget} | {_mean(group, 'position_mm'):.3g} / "
                f"{_mean(group, 'position_p95_mm'):.3g} | {_mean(group, 'orientation_rad'):.2e} / "
                f"{_mean(group, 'orientation_p95_rad'):.2e} | {max(r['position_max_mm'] for r in group):.3g} | "
                f"{_mean(group, 'self_check_median_mm'):.2e} / {max(r['self_check_max_mm'] for r in group):.2e} | "
                f"{sum(r['wrong'] for r in group)} | {sum(r['silent_wrong'] for r in group)} |"
            )
    if "latency" in results:
        lines += [
            "",
            f"## Latency ({LATENCY_QUERIES} queries, noise-free; means over seeds of each run's figures, us)",
            "",
            "| arm | learner | movements | single p50 | p95 | p99 | batched per query | p50 / p99 / batched "
            "against CalibratedIK | position mean mm |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        rows = results["latency"]
        for arm in results["arms"]:
            for learner in dict.fromkeys(r["learner"] for r in rows):
                group = [r for r in rows if r["arm"] == arm and r["learner"] == learner]
                if not group:
                    continue
                lines.append(
                    f"| {arm} | {learner} | {group[0]['movements']} | {_mean(group, 'p50_us'):.0f} | "
                    f"{_mean(group, 'p95_us'):.0f} | {_mean(group, 'p99_us'):.0f} | {_mean(group, 'batched_us'):.0f} | "
                    f"{_mean(group, 'p50_ratio'):.2f} / {_mean(group, 'p99_ratio'):.2f} / "
                    f"{_mean(group, 'batched_ratio'):.2f} | {_mean(group, 'position_mm'):.2e} |"
                )
    return lines
