"""Time one (arm, change) slice of the benchmark's full tier on a backend, and extrapolate to the tier.

Run from the repository root, the project installed with ``pip install -e .`` or with
``PYTHONPATH=.`` (a script's own folder comes first on its path)::

    nice -n 10 python benchmarks/bench_full_tier.py --method decomposition:DirectIK \
        --arm puma560 --change "encoder shift" --backend dask --out docs/results/benchmark-full-tier/1-NN-standard

The slice is every run the full tier of ``adaptive-ik-v1`` makes for that arm and change: its
three noise levels (or those ``--noise`` names), seven budgets (those the method can start from)
and five seeds, 200 queries in each of the four sets, exactly as ``ik-compare benchmark --tier
full`` builds them (``comparison.benchmark.benchmark_specs``) and runs them
(``comparison.benchmark.run_one`` through ``comparison.runner.execute`` on ``--backend``).
Dask's backend uses every worker of its cluster (a local one, one worker per core, unless
``DASK_SCHEDULER_ADDRESS`` names another).

The full tier has 8 arms x 6 changes x 3 noise levels = 144 (arm, change, noise) parts. The
extrapolation printed, the slice's wall time times the number of such slices in the tier,
assumes every slice costs what this one does: the arms cost the same per movement
(``docs/env.md``), but a change or a noise level can make a method's fit or its answers slower
or faster, so it is an estimate, not a measurement.

Writes ``slice.json`` to ``--out``: the settings, and as each run ends its index and the seconds
since the start (``finished``; a stopped slice still shows its pace); at the end the wall time,
the extrapolation and every run's row (``complete`` true).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

from comparison.bench_record import finite_or_none, machine, package_commit
from comparison.benchmark import benchmark_specs, run_one
from comparison.learner_spec import parse_params
from comparison.protocol import load_protocol
from comparison.runner import BACKENDS, execute


def _write(folder: Path, result: dict[str, Any]) -> None:
    (folder / "slice.json").write_text(json.dumps(finite_or_none(result), indent=1, allow_nan=False) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", required=True, help="module:callable or path/to/file.py:callable")
    parser.add_argument("--param", action="append", default=[], help="name=value for the callable; repeatable")
    parser.add_argument("--sampling", default="random", choices=("random", "grid"))
    parser.add_argument("--arm", required=True, help="an arm of the full tier")
    parser.add_argument("--change", required=True, help="a change of the full tier")
    parser.add_argument("--noise", action="append", default=None, help="only these noise levels; repeatable")
    parser.add_argument("--backend", choices=BACKENDS, default="dask")
    parser.add_argument("--jobs", type=int, default=2, help="workers (Dask uses its cluster's, whatever this)")
    parser.add_argument("--out", type=Path, required=True, help="folder for slice.json")
    options = parser.parse_args()

    protocol = load_protocol()
    tier = protocol.tier("full")
    noise = options.noise or list(tier.noise)
    checks = [
        ("arm", [options.arm], tier.arms),
        ("change", [options.change], tier.changes),
        ("noise", noise, tier.noise),
    ]
    for name, value, allowed in checks:
        if not set(value) <= set(allowed):
            raise SystemExit(f"--{name} must be among {list(allowed)}, got {value!r}")
    if not options.out.is_dir():
        raise SystemExit(f"--out {options.out}: no such folder")
    params = parse_params(options.param)
    specs = benchmark_specs(protocol, "full", options.method, params, options.sampling)
    every = len(specs)
    chosen = (options.arm, options.change)
    specs = [s | {"protocol_file": None} for s in specs if (s["arm"], s["change"]) == chosen and s["noise"] in noise]
    # How many slices like this one the tier has: every arm and change, and the noise levels left out.
    slices = len(tier.arms) * len(tier.changes) * len(tier.noise) / len(set(noise))
    result: dict[str, Any] = {
        "method": options.method,
        "params": params,
        "sampling": options.sampling,
        "arm": options.arm,
        "change": options.change,
        "noise": noise,
        "backend": options.backend,
        "jobs": options.jobs,
        "dask_scheduler": os.environ.get("DASK_SCHEDULER_ADDRESS"),
        "commit": package_commit(),
        "machine": machine(),
        "runs": len(specs),
        "full_tier_runs": every,
        "slices": slices,
        "complete": False,
        "finished": [],
    }
    start = time.perf_counter()

    def finished(index: int, _: dict[str, Any]) -> None:
        # Each run's end, s after the start, kept as it comes: a stopped slice still tells its pace.
        result["finished"].append([index, round(time.perf_counter() - start, 1)])
        _write(options.out, result)

    rows = execute(
        run_one,
        specs,
        jobs=options.jobs,
        backend_name=options.backend,
        description="full-tier slice",
        on_result=finished,
    )
    seconds = time.perf_counter() - start
    result.update(
        complete=True,
        seconds=round(seconds, 1),
        extrapolated_full_tier_hours=round(seconds * slices / 3600, 2),
        rows=rows,
    )
    _write(options.out, result)
    print(
        f"{options.method} on the full tier's {options.arm} / {options.change} / {noise}: {len(rows)} of "
        f"{every} runs in {seconds:.1f} s on {options.backend}; times {slices:g} slices: about "
        f"{result['extrapolated_full_tier_hours']} h for the tier (an extrapolation)"
    )


if __name__ == "__main__":
    main()
