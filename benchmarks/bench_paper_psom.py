"""The paper's Tables II and III: local PSOM (4 points per axis) on ``paper-psom``, grid sampling.

Run: ``python benchmarks/bench_paper_psom.py [--queries 400] [--seeds 3]``.

Decomposed (partially overlapped, two 3-D grids of n^3) at 54 .. 1024 movements and standard
(one 6-D grid of n^6) at 64, 729, 4096 movements; each row is evaluated on ``--seeds`` sets of
400 random queries (grid training itself draws nothing at random). Target: every decomposed row
at or below the paper's mean errors, standard rows of the paper's magnitude. Also times the
queries: decomposed LPSOM should answer in under 1 ms a query in batches of 400.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from decomposition import DecomposedIK, DirectIK, evaluate, train
from ik_env import PumaIKEnv
from learners import LocalPSOM

PAPER_DECOMPOSED = {
    54: (57.7, 27.2, 0.420, 0.255),
    128: (9.7, 6.0, 0.158, 0.150),
    250: (3.0, 2.7, 0.068, 0.134),
    432: (1.0, 0.8, 0.020, 0.029),
    686: (0.6, 1.0, 0.015, 0.032),
    1024: (0.2, 0.2, 0.006, 0.028),
}
PAPER_STANDARD = {64: (591, 234, 2.145, 0.655), 729: (195, 132, 0.316, 0.253), 4096: (38, 50, 0.138, 0.163)}


def row(procedure: str, movements: int, queries: int, seeds: int, orientation: str = "five") -> dict:
    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    if procedure == "decomposed":
        ik = DecomposedIK(LocalPSOM(n_local=4), orientation=orientation)
        train(ik, env, strategy="partially-overlapped", movements=movements, sampling="grid")
    else:
        ik = DirectIK(LocalPSOM(n_local=4))
        train(ik, env, strategy="standard", movements=movements, sampling="grid")
    results, seconds = [], []
    for seed in range(seeds):
        start = time.perf_counter()
        results.append(evaluate(ik, env, n_queries=queries, random_state=1 + seed))
        seconds.append(time.perf_counter() - start)
    env.close()
    position = np.concatenate([r.position_mm for r in results])
    orientation = np.concatenate([r.orientation_rad for r in results])
    return {
        "movements": ik.movements_,
        "errors": (position.mean(), position.std(), orientation.mean(), orientation.std()),
        "seed_means": [(r.position_mean, r.orientation_mean) for r in results],
        "ms_per_query": 1e3 * float(np.mean(seconds)) / queries,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=400)
    parser.add_argument("--seeds", type=int, default=3, help="query sets per row")
    args = parser.parse_args(argv)
    print(f"LPSOM (4 points per axis), paper-psom, grid sampling, {args.queries} queries x {args.seeds} query seeds")
    for title, procedure, paper in (
        ("Table III, decomposed", "decomposed", PAPER_DECOMPOSED),
        ("Table II, standard", "standard", PAPER_STANDARD),
    ):
        print(f"\n{title}: ours mean / sd (paper mean / sd)")
        print(f"{'movements':>9} | {'position mm':>26} | {'orientation rad':>30} | per-seed means | ms/query")
        for movements, reference in paper.items():
            r = row(procedure, movements, args.queries, args.seeds)
            p_mean, p_sd, o_mean, o_sd = r["errors"]
            seeds = ", ".join(f"{p:.3g}/{o:.3g}" for p, o in r["seed_means"])
            print(
                f"{r['movements']:>9} | {p_mean:7.3f} / {p_sd:7.3f} ({reference[0]:5g} / {reference[1]:5g}) | "
                f"{o_mean:7.4f} / {o_sd:7.4f} ({reference[2]:5g} / {reference[3]:5g}) | {seeds} | "
                f"{r['ms_per_query']:.3f}"
            )


if __name__ == "__main__":
    main()
