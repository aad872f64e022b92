"""``python -m comparison EXPERIMENT [options]`` (also ``ik-compare``): run, save, plot, report."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from comparison.experiments import EXPERIMENTS
from comparison.reporting import write_raw, write_report
from comparison.runner import BACKENDS, execute

__all__ = ["main", "run_experiment"]


def _common(parser: argparse.ArgumentParser, default_seeds: int | None) -> None:
    parser.add_argument(
        "--quick", action="store_true", help="a reduced run (under 2 minutes on 2 cores) for smoke tests"
    )
    seeds_help = "seeds; results are mean and sd over them" + (
        f" (default {default_seeds}; 1 with --quick)" if default_seeds else ""
    )
    parser.add_argument("--seeds", type=int, default=None, help=seeds_help)
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder (default: %(default)s)")
    parser.add_argument("--jobs", type=int, default=1, help="parallel runs; -1 uses every core (default: 1)")
    parser.add_argument("--backend", choices=BACKENDS, default="loky", help="where runs execute (default: %(default)s)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ik-compare",
        description="Reproduce the paper's figures and tables and compare learners. Each experiment writes "
        "results.json, results.csv, PNG plots and results.md into OUT/EXPERIMENT.",
    )
    sub = parser.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT")
    for name, module in EXPERIMENTS.items():
        experiment = sub.add_parser(name, help=module.HELP, description=module.HELP)
        _common(experiment, module.DEFAULT_SEEDS)
        if hasattr(module, "add_arguments"):
            module.add_arguments(experiment)
    everything = sub.add_parser("all", help="every experiment above, one after the other")
    _common(everything, None)
    return parser


def run_experiment(name: str, options: argparse.Namespace) -> Path:
    """Run one experiment with ``options`` and write its files; returns its output folder.

    The files: ``results.json`` and ``results.csv`` (the rows), the report's figures as PNG and
    its text as ``results.md``, which is also printed.
    """
    module = EXPERIMENTS[name]
    seeds = options.seeds if options.seeds is not None else (1 if options.quick else module.DEFAULT_SEEDS)
    if seeds < 1:
        raise SystemExit(f"--seeds must be at least 1, got {seeds}")
    options = argparse.Namespace(**{**vars(options), "seeds": seeds})
    for attribute, default in (("param", []), ("workspace", "paper-nn")):
        if not hasattr(options, attribute):
            setattr(options, attribute, default)
    specs = module.specs(options)  # validates the options before anything is written
    out = options.out / name
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    rows = execute(
        module.run,
        specs,
        jobs=options.jobs,
        backend_name=options.backend,
        description=name,
        progress=not options.no_progress,
    )
    recorded = {k: v for k, v in vars(options).items() if k not in ("out",)}
    recorded["seconds"] = round(time.perf_counter() - start, 1)
    write_raw(out, name, recorded, rows)
    report = module.report(rows, options)
    write_report(out, report)
    print(report.markdown)
    print(f"\n{name}: {len(rows)} runs in {recorded['seconds']} s; results in {out}", file=sys.stderr)
    return out


def main(argv: list[str] | None = None) -> None:
    options = build_parser().parse_args(argv)
    try:
        if options.experiment == "all":
            for name in EXPERIMENTS:
                if name == "learners":
                    continue  # it needs a user's learner; the others cover the default 1-NN
                run_experiment(name, options)
        else:
            run_experiment(options.experiment, options)
    except ValueError as error:
        raise SystemExit(f"ik-compare {options.experiment}: {error}") from error
