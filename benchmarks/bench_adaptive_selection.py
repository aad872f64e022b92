"""AdaptiveIK's choice of layer-2 terms at small budgets: the calibration experiment's cells it decides.

Run: ``python benchmarks/bench_adaptive_selection.py --out DIR [--resume]``.

Runs ``comparison.experiments.calibration.run`` (the ``calibration`` experiment's runs: PUMA 560
on ``paper-psom``, 200 fresh queries, 3 seeds) for ``calibrated``, ``elasto-geometric`` and
``adaptive`` on the cells where the choice of layer 2's penalties decides the outcome: 6, 12 and 16
movements on the eight changes, noise-free and with 0.1 mm / 0.001 rad sensor noise, and the
cells the choice must not spoil (periodic errors noise-free and compliance with 5 kg noisy, at
400 movements). Each run is saved as it finishes in ``DIR/rows.jsonl`` (``--resume`` skips the
saved ones); ``DIR/results.json`` holds the rows and ``DIR/results.md`` the mean position error
of each learner and the ratio of ``adaptive`` to ``calibrated`` and to the best of the three.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from comparison.experiments import calibration
from comparison.files import package_versions, write_raw
from comparison.journal import RowJournal
from comparison.tables import markdown_table

LEARNERS = ("calibrated", "elasto-geometric", "adaptive")
KINDS = tuple(k for k in calibration.KINDS if k not in calibration.PAYLOAD_RANGES)
CELLS = [
    *((kind, noise, m) for m in (6, 12, 16) for noise in calibration.NOISE for kind in KINDS),
    ("periodic", "noise-free", 400),
    ("compliance 5 kg", "noisy", 400),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="the folder of rows.jsonl, results.json and .md")
    parser.add_argument("--resume", action="store_true", help="skip the runs saved in OUT/rows.jsonl")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0 to N-1 (default: 3)")
    options = parser.parse_args()
    options.out.mkdir(parents=True, exist_ok=True)
    specs = [
        {"kind": kind, "noise": noise, "learner": learner, "movements": m, "seed": seed}
        for kind, noise, m in CELLS
        for learner in LEARNERS
        for seed in range(options.seeds)
    ]
    shaping = {"benchmark": "adaptive-selection", "seeds": options.seeds}
    start = time.perf_counter()
    rows = []
    journal = RowJournal(
        options.out / "rows.jsonl", shaping, package_versions(), resume=options.resume, check=calibration.check_result
    )
    with journal:
        for spec in specs:
            result = journal.result(spec)
            if result is None:
                result = calibration.run(spec)
                journal.append(spec, result)
                print(f"{spec} {result['position_mean_mm']:.4g} mm", flush=True)
            rows.append({**spec, **result})
    write_raw(options.out, "adaptive-selection", {**shaping, "seconds": round(time.perf_counter() - start, 1)}, rows)
    table = []
    for kind, noise, m in CELLS:
        cell = [r for r in rows if (r["kind"], r["noise"], r["movements"]) == (kind, noise, m)]
        mean = {
            name: float(np.mean([r["position_mean_mm"] for r in cell if r["learner"] == name])) for name in LEARNERS
        }
        ratios = (mean["adaptive"] / mean["calibrated"], mean["adaptive"] / min(mean.values()))
        table.append([kind, noise, m, *(f"{mean[name]:.3g}" for name in LEARNERS), *(f"{x:.3f}" for x in ratios)])
    header = ["change", "noise", "movements", *LEARNERS, "adaptive / calibrated", "adaptive / best"]
    text = (
        "# AdaptiveIK's choice of layer-2 terms: the cells it decides\n\n"
        f"Mean position error (mm) over 200 fresh queries, mean of {options.seeds} seeds "
        "(`python benchmarks/bench_adaptive_selection.py`).\n\n" + markdown_table(header, table) + "\n"
    )
    (options.out / "results.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
