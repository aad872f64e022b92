"""The payload-aware decomposition against its blind twin, on a payload that changes between movements.

Run: ``python benchmarks/bench_payload_decomposition.py [--budgets 400 1000 4000] [--seeds 3] [--out DIR]``.

The calibration experiment's runs (``comparison.experiments.calibration.run``: the PUMA 560 on
``paper-psom`` with joint compliance, each training movement and each of 200 queries carrying
0-5 kg, partially overlapped movements), for its kind ``varying payload`` only and the budgets
given (the experiment's own budgets start at 6 movements, where the exact bases are not yet
determined and a run costs minutes): ``exact`` and ``exact, degree 2`` (blind to the payload)
against ``exact, payload-aware`` and ``exact, degree 2, payload-aware``
(``learners.exact_decomposition(payload=True)``), noise-free and with 0.1 mm / 0.001 rad sensor
noise. Writes ``rows.jsonl`` (one run a line, as the experiment's) and ``results.md`` (mean
position error over the seeds, and blind / aware) to ``--out``; rows already there are kept
(``--resume``).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np

from comparison.experiments import calibration

KIND = "varying payload"
TWINS = {"exact": "exact, payload-aware", "exact, degree 2": "exact, degree 2, payload-aware"}


def _key(row: dict) -> tuple:
    return row["noise"], row["learner"], row["movements"], row["seed"]


def _table(rows: list[dict], budgets: list[int]) -> list[str]:
    def mean(noise: str, learner: str, m: int, statistic: str) -> float:
        values = [r[statistic] for r in rows if (r["noise"], r["learner"], r["movements"]) == (noise, learner, m)]
        return float(np.mean(values)) if values else float("nan")

    lines = [
        "| noise | blind learner | movements | blind mean / p95 (mm) | aware mean / p95 (mm) | blind / aware (mean) |",
        "|---|---|---|---|---|---|",
    ]
    for noise in calibration.NOISE:
        for blind, aware in TWINS.items():
            for m in budgets:
                b, a = mean(noise, blind, m, "position_mean_mm"), mean(noise, aware, m, "position_mean_mm")
                if np.isnan(b) or np.isnan(a):
                    continue
                bp, ap = mean(noise, blind, m, "position_p95_mm"), mean(noise, aware, m, "position_p95_mm")
                lines.append(f"| {noise} | {blind} | {m} | {b:.3g} / {bp:.3g} | {a:.3g} / {ap:.3g} | {b / a:.2f}x |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--budgets", type=int, nargs="+", default=[400, 1000, 4000])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument(
        "--out", type=pathlib.Path, default=pathlib.Path("docs/results/calibration-payload-decomposition")
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "rows.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []
    done = {_key(r) for r in rows}
    specs = [
        {"kind": KIND, "noise": noise, "learner": learner, "movements": m, "seed": seed}
        for noise in calibration.NOISE
        for m in sorted(args.budgets)
        for pair in TWINS.items()
        for learner in pair
        if not ("degree 2" in learner and m < calibration.DEGREE_2_FROM)
        for seed in range(args.seeds)
    ]
    start = time.perf_counter()
    for spec in specs:
        if _key(spec) in done:
            continue
        began = time.perf_counter()
        row = {**spec, **calibration.run(spec), "seconds": time.perf_counter() - began}
        rows.append(row)
        with path.open("a") as out:
            out.write(json.dumps(row) + "\n")
        print(
            f"{spec['noise']:10s} {spec['learner']:31s} {spec['movements']:5d} seed {spec['seed']}: "
            f"{row['position_mean_mm']:.4g} mm mean, {row['seconds']:.0f} s",
            flush=True,
        )
    print(f"{time.perf_counter() - start:.0f} s for the runs not already in {path}")
    seeds = len({r["seed"] for r in rows})
    text = [
        "# The payload-aware decomposition against its blind twin (varying payload, 0-5 kg per movement)",
        "",
        f"`python benchmarks/bench_payload_decomposition.py --budgets {' '.join(map(str, sorted(args.budgets)))}`: "
        f"the calibration experiment's runs, mean over {seeds} seed(s), 200 queries each.",
        "",
        *_table(rows, sorted({r["movements"] for r in rows})),
        "",
    ]
    (args.out / "results.md").write_text("\n".join(text))
    print("\n".join(text))


if __name__ == "__main__":
    main()
