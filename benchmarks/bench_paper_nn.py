"""The paper's Sec. IV-A: 1-NN decomposed (partially overlapped) against standard on ``paper-nn``.

Run: ``python benchmarks/bench_paper_nn.py [--seeds 5] [--queries 200] [--out results.json]``.

For each budget (log-spaced, 40 to 45000 movements) and seed, a fresh robot learns with each
procedure and 200 random queries measure mean position (mm) and orientation (rad) errors. The
script prints the error table, the movements each procedure needs to reach the paper's
precisions (interpolated in log-log between budgets), and their ratio standard/decomposed.
Paper targets: decomposed about 50 mm at 40 movements and about 20 mm at 400; standard about
50 mm at 280 and about 20 mm only near 45000; the ratio grows with precision.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from sklearn.neighbors import KNeighborsRegressor

from decomposition import DecomposedIK, DirectIK, evaluate, train
from ik_env import PumaIKEnv

BUDGETS = (40, 70, 100, 160, 280, 400, 700, 1100, 2000, 4000, 7000, 12000, 20000, 30000, 45000)
TARGETS = {"position_mean_mm": (50.0, 30.0, 20.0), "orientation_mean_rad": (0.1, 0.05, 0.04)}


def run(procedure: str, movements: int, seed: int, queries: int) -> dict:
    env = PumaIKEnv("paper-nn")
    env.reset(seed=seed)
    if procedure == "decomposed":
        ik = DecomposedIK(KNeighborsRegressor(n_neighbors=1))
        train(ik, env, strategy="partially-overlapped", movements=movements, random_state=seed)
    else:
        ik = DirectIK(KNeighborsRegressor(n_neighbors=1))
        train(ik, env, strategy="standard", movements=movements, random_state=seed)
    result = evaluate(ik, env, n_queries=queries, random_state=10_000 + seed).as_dict()
    env.close()
    return {"procedure": procedure, "seed": seed, **result}


def movements_for(budgets: np.ndarray, errors: np.ndarray, target: float) -> float:
    """Movements at which a (noisy, mostly falling) error curve first reaches ``target``, log-log."""
    below = np.flatnonzero(errors <= target)
    if not len(below):
        return float("inf")  # not reached within the budgets
    i = below[0]
    if i == 0:
        return float(budgets[0])  # reached at the smallest budget already: an upper bound
    x0, x1, y0, y1 = np.log(budgets[i - 1]), np.log(budgets[i]), np.log(errors[i - 1]), np.log(errors[i])
    return float(np.exp(x0 + (np.log(target) - y0) * (x1 - x0) / (y1 - y0)))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--queries", type=int, default=200)
    parser.add_argument("--out", default=None, help="write the raw rows as JSON here")
    args = parser.parse_args(argv)
    rows = [run(p, m, s, args.queries) for m in BUDGETS for p in ("decomposed", "standard") for s in range(args.seeds)]
    if args.out:
        with open(args.out, "w") as file:
            json.dump({"budgets": BUDGETS, "seeds": args.seeds, "queries": args.queries, "rows": rows}, file, indent=1)
    print(f"1-NN on paper-nn, {args.queries} queries, mean +- sd over {args.seeds} seeds")
    print(f"{'movements':>9} | {'decomposed mm':>15} {'rad':>15} | {'standard mm':>15} {'rad':>15}")
    curves = {}
    for m in BUDGETS:
        cells = []
        for p in ("decomposed", "standard"):
            sel = [r for r in rows if r["procedure"] == p and r["movements"] == m]
            for key in ("position_mean_mm", "orientation_mean_rad"):
                values = np.array([r[key] for r in sel])
                curves.setdefault((p, key), []).append(values.mean())
                cells.append(
                    f"{values.mean():8.3f} +- {values.std():5.3f}"
                    if "mm" in key
                    else f"{values.mean():7.4f} +- {values.std():.4f}"
                )
        print(f"{m:>9} | {cells[0]:>15} {cells[1]:>15} | {cells[2]:>15} {cells[3]:>15}")
    print("\nmovements needed to reach a precision (log-log interpolation between budgets)")
    budgets = np.array(BUDGETS, dtype=float)
    for key, targets in TARGETS.items():
        for target in targets:
            dec = movements_for(budgets, np.array(curves[("decomposed", key)]), target)
            std = movements_for(budgets, np.array(curves[("standard", key)]), target)
            unit = "mm" if "mm" in key else "rad"
            print(f"  {target:6g} {unit}: decomposed {dec:8.0f}, standard {std:8.0f}, ratio {std / dec:6.1f}")


if __name__ == "__main__":
    main()
