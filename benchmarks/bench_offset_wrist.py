"""Offset-wrist arms (UR family, CRX): the offset-wrist decomposition against the standard procedure.

Run (from the repository root)::

    nice -n 10 python benchmarks/bench_offset_wrist.py [--arms ur5e ur10e fanuc-crx10ia-l] [--seeds 3] \
        [--out docs/results/offset-wrist] [--parts ...] [--merge FILE]

Every run learns a robot whose geometry differs from its nominal description by a random
geometric change (seeded: encoder offsets of sd 0.01 rad, joint-origin shifts of sd 2 mm and
turns of sd 3 mrad on every joint, a tool 50 mm out and 10 mm aside), in the arm's ``reference``
box of ``ArmIK-v0``, noise-free (PyBullet's float32 poses). Errors are measured on the true robot
at 400 queries (200 on-line) drawn uniformly in the box; each answer's self-check
(``predict(X, return_residual=True)``) is held against its true error.

1. Exactness: ``OffsetWristIK()`` (the 27-term halves, fitted jointly) trained by the partially and
   the fully overlapped strategies at ``BUDGETS`` movements, against ``learners.exact_direct``
   (729 terms over all six joints) and ``learners.CalibratedIK`` at the same budgets where they
   apply. Target: 0.01 mm and 1e-4 rad mean within 200 movements, every self-check within 1 mm.
2. On-line after a change: the learner trained fully overlapped for ``BEFORE`` movements, then a
   second, unannounced geometric change of the same kind, learning going on in chunks of 25
   through ``train`` called again. Target: back at 0.01 mm and 1e-4 rad within 200 movements.
3. Generic regressor: 1-nearest neighbour in ``OffsetWristIK(KNeighborsRegressor(1))``
   (partially overlapped) at ``NN_BUDGETS`` against ``DirectIK`` (1-NN, the standard procedure)
   at 20,000 movements, in the same process: the fewest movements at which the decomposition's
   mean position and orientation errors are both at most the standard procedure's. Target: at
   least 10 times fewer.
4. The spherical-wrist alternative (``--parts spherical``): ``learners.exact_decomposition``
   (``DecomposedIK``, whose cross-point these arms lack) at ``SPHERICAL_BUDGETS``, partially
   overlapped, its ``WristOffsetWarning`` caught and counted.
5. Sensor noise (``--parts noise``) and 6. latency (``--parts latency``): ``OffsetWristIK``
   against ``CalibratedIK`` (and the exact direct learner's latency), in ``_offset_wrist_noise``.

``--merge results.json`` keeps the parts of an earlier run that this one does not repeat.
Writes ``results.json`` and ``results.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np
from _offset_wrist_noise import latency, noise, report_lines
from _offset_wrist_setup import TARGET, change, make_env, measure
from sklearn.neighbors import KNeighborsRegressor

import ik_env
from decomposition import DirectIK, OffsetWristIK, WristOffsetWarning, train
from learners import CalibratedIK, exact_decomposition, exact_direct

BUDGETS = (40, 60, 80, 100, 150, 200)
DIRECT_BUDGETS = (200, 800)
BEFORE = 200
CHUNK = 25
AFTER = 400
NN_BUDGETS = (100, 200, 400, 600, 800, 1000, 2000)
NN_DIRECT = 20_000
SPHERICAL_BUDGETS = (100, 400)


def exactness(arm: str, seed: int) -> list[dict]:
    rows = []
    limits = ik_env.ROBOTS[arm].joint_limits
    learners = {
        ("offset-wrist", "partially-overlapped"): (lambda: OffsetWristIK(), BUDGETS),
        ("offset-wrist", "fully-overlapped"): (lambda: OffsetWristIK(), BUDGETS),
        ("exact direct (729 terms)", "standard"): (lambda: exact_direct(limits), DIRECT_BUDGETS),
        ("calibration", "standard"): (lambda: CalibratedIK(ik_env.ROBOTS[arm]), (40, 200)),
    }
    for (name, strategy), (make, budgets) in learners.items():
        for budget in budgets:
            env = make_env(arm, seed)
            start = time.perf_counter()
            ik = train(make(), env, strategy=strategy, movements=budget, random_state=seed)
            fitted = time.perf_counter() - start
            row = {"arm": arm, "seed": seed, "learner": name, "strategy": strategy, "movements": budget}
            row |= measure(ik, env, 400, seed) | {"fit_s": fitted}
            rows.append(row)
            print(json.dumps(row), flush=True)
            env.close()
    return rows


def online(arm: str, seed: int) -> dict:
    env = make_env(arm, seed)
    ik = train(OffsetWristIK(), env, strategy="fully-overlapped", movements=BEFORE, random_state=seed)
    before = measure(ik, env, 200, seed)
    env.unwrapped.robot.perturb(change(1000 + seed))
    just_after = measure(ik, env, 200, seed)
    curve, back = [], None
    rng = np.random.default_rng(2000 + seed)
    for spent in range(CHUNK, AFTER + 1, CHUNK):
        train(ik, env, strategy="fully-overlapped", movements=CHUNK, random_state=rng)
        errors = measure(ik, env, 200, seed)
        curve.append({"after": spent, **errors})
        if back is None and errors["position_mm"] <= TARGET[0] and errors["orientation_rad"] <= TARGET[1]:
            back = spent
    row = {
        "arm": arm,
        "seed": seed,
        "before": before,
        "just_after": just_after,
        "back_at_target_after": back,
        "changes_detected_at": [c - BEFORE for c in ik.changes_],
        "curve": curve,
    }
    print(json.dumps({k: v for k, v in row.items() if k != "curve"}), flush=True)
    env.close()
    return row


def nearest_neighbour(arm: str, seed: int) -> dict:
    env = make_env(arm, seed)
    direct = train(
        DirectIK(KNeighborsRegressor(n_neighbors=1)), env, strategy="standard", movements=NN_DIRECT, random_state=seed
    )
    standard = measure(direct, env, 400, seed)
    env.close()
    decomposed = []
    for budget in NN_BUDGETS:
        env = make_env(arm, seed)
        ik = train(
            OffsetWristIK(KNeighborsRegressor(n_neighbors=1)),
            env,
            strategy="partially-overlapped",
            movements=budget,
            random_state=seed,
        )
        decomposed.append({"movements": budget, **measure(ik, env, 400, seed)})
        env.close()
    matched = [
        d["movements"]
        for d in decomposed
        if d["position_mm"] <= standard["position_mm"] and d["orientation_rad"] <= standard["orientation_rad"]
    ]
    row = {
        "arm": arm,
        "seed": seed,
        "standard_20000": standard,
        "decomposed": decomposed,
        "fewest_matching": min(matched) if matched else None,
    }
    print(
        json.dumps(
            {
                "arm": arm,
                "seed": seed,
                "fewest_matching": row["fewest_matching"],
                "standard_position_mm": standard["position_mm"],
            }
        ),
        flush=True,
    )
    return row


def spherical(arm: str, seed: int) -> list[dict]:
    rows = []
    for budget in SPHERICAL_BUDGETS:
        env = make_env(arm, seed)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", WristOffsetWarning)
            ik = train(
                exact_decomposition(ik_env.ROBOTS[arm].joint_limits),
                env,
                strategy="partially-overlapped",
                movements=budget,
                random_state=seed,
            )
        warned = sum(issubclass(w.category, WristOffsetWarning) for w in caught)
        row = {"arm": arm, "seed": seed, "movements": budget, "wrist_warnings": warned, **measure(ik, env, 400, seed)}
        rows.append(row)
        print(json.dumps(row), flush=True)
        env.close()
    return rows


def report(results: dict) -> str:
    lines = ["# Offset-wrist arms: measured by `benchmarks/bench_offset_wrist.py`", ""]
    lines += [
        "## Exactness (means over seeds; 400 queries each)",
        "",
        "| arm | learner | strategy | movements | position mm | orientation rad | worst mm "
        "| worst self-check mm | silent wrong |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    rows = results["exactness"]
    keys = sorted(
        {(r["arm"], r["learner"], r["strategy"], r["movements"]) for r in rows}, key=lambda k: (k[0], k[1], k[2], k[3])
    )
    for key in keys:
        group = [r for r in rows if (r["arm"], r["learner"], r["strategy"], r["movements"]) == key]
        checks = [r["self_check_max_mm"] for r in group if r["self_check_max_mm"] is not None]
        lines.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {np.mean([r['position_mm'] for r in group]):.2e} | "
            f"{np.mean([r['orientation_rad'] for r in group]):.2e} | {max(r['position_max_mm'] for r in group):.2e} | "
            f"{(f'{max(checks):.2e}' if checks else 'n/a')} | {sum(r['silent_wrong'] for r in group)} |"
        )
    lines += [
        "",
        "## On-line after an unannounced change",
        "",
        "| arm | seed | before (mm) | just after (mm) | back at 0.01 mm and 1e-4 rad after | detected at |",
        "|---|---|---|---|---|---|",
    ]
    for r in results["online"]:
        lines.append(
            f"| {r['arm']} | {r['seed']} | {r['before']['position_mm']:.2e} | "
            f"{r['just_after']['position_mm']:.2f} | {r['back_at_target_after']} | {r['changes_detected_at']} |"
        )
    lines += [
        "",
        "## 1-NN: offset-wrist decomposition against the standard procedure at 20,000 movements",
        "",
        "| arm | seed | standard mm / rad | decomposition, fewest movements matching | ratio | its mm / rad |",
        "|---|---|---|---|---|---|",
    ]
    for r in results["nearest_neighbour"]:
        fewest = r["fewest_matching"]
        match = next((d for d in r["decomposed"] if d["movements"] == fewest), None)
        ratio = f"{NN_DIRECT / fewest:.0f}x" if fewest else "not reached"
        theirs = f"{match['position_mm']:.1f} / {match['orientation_rad']:.3f}" if match else "-"
        lines.append(
            f"| {r['arm']} | {r['seed']} | {r['standard_20000']['position_mm']:.1f} / "
            f"{r['standard_20000']['orientation_rad']:.3f} | {fewest} | {ratio} | {theirs} |"
        )
    if "spherical" in results:
        lines += [
            "",
            "## The spherical-wrist exact decomposition on the same arms",
            "",
            "| arm | movements | position mm | orientation rad | runs with WristOffsetWarning |",
            "|---|---|---|---|---|",
        ]
        for arm in results["arms"]:
            for budget in SPHERICAL_BUDGETS:
                group = [r for r in results["spherical"] if r["arm"] == arm and r["movements"] == budget]
                if not group:
                    continue
                lines.append(
                    f"| {arm} | {budget} | {np.mean([r['position_mm'] for r in group]):.3g} | "
                    f"{np.mean([r['orientation_rad'] for r in group]):.3g} | "
                    f"{sum(r['wrist_warnings'] > 0 for r in group)} of {len(group)} |"
                )
    lines += report_lines(results)
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", nargs="+", default=["ur5e", "ur10e", "fanuc-crx10ia-l"])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("docs/results/offset-wrist"))
    parser.add_argument(
        "--parts", nargs="+", default=["exactness", "online", "nearest_neighbour", "spherical", "noise", "latency"]
    )
    parser.add_argument(
        "--merge",
        type=Path,
        default=None,
        help="a results.json this run adds to (rows of the parts and arms it runs are replaced)",
    )
    args = parser.parse_args()
    parts = {
        "exactness": exactness,
        "online": online,
        "nearest_neighbour": nearest_neighbour,
        "spherical": spherical,
        "noise": noise,
        "latency": latency,
    }
    results: dict = {"arms": args.arms, "seeds": args.seeds}
    if args.merge is not None:
        results = json.loads(args.merge.read_text())
        results["arms"] = list(dict.fromkeys(results["arms"] + args.arms))
    start = time.perf_counter()
    for part in args.parts:
        # A merged part keeps its rows of the arms this run does not repeat.
        results[part] = [r for r in results.get(part, []) if r["arm"] not in args.arms]
        for arm in args.arms:
            for seed in range(args.seeds):
                outcome = parts[part](arm, seed)
                results[part] += outcome if isinstance(outcome, list) else [outcome]
    spent = time.perf_counter() - start
    results["seconds"] = results.get("seconds", 0.0) + spent
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    if {"exactness", "online", "nearest_neighbour"} <= set(results):
        (args.out / "results.md").write_text(report(results))
    print(f"done in {spent:.0f} s ({results['seconds']:.0f} s with the merged runs)")


if __name__ == "__main__":
    main()
