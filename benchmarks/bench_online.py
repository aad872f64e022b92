"""On-line learning by the exact joint solve: convergence, relearning after a change, the detector, cost.

Run: ``python benchmarks/bench_online.py [--seeds N] [--quiet-movements N] [--out DIR]``.

The exact set-up (``learners.exact_decomposition(joint_limits)``) learns fully overlapped from
random movements of the PyBullet env (``paper-psom``), through ``decomposition.train`` called
again and again as the ``relearn`` experiment does. Measured, each over ``--seeds`` seeds:

1. convergence: mean errors (``decomposition.evaluate``, 200 queries) against movements,
   noise-free (target: 0.01 mm and 1e-4 rad within 100 movements);
2. relearning: each perturbation of ``comparison.perturbations`` applied after movement 100,
   learning continuing on-line without being told: movements after the change until the
   errors are back at 0.01 mm and 1e-4 rad (noise-free), or within 1.5x of the error just
   before the change (sensor noise of 0.1 mm and 0.001 rad); the detector's delay;
3. false alarms: ``--quiet-movements`` (20,000) movements of a robot that does not change,
   with and without the sensor noise, and the largest standardised residual seen;
4. cost: the joint solve's update per movement, and ``partial_fit`` per movement in chunks of
   50 (which adds refitting tau's and phi_0's inversions once per chunk).

Writes ``results.md``, ``results.json`` and ``online.png`` to ``--out`` (default
``docs/results/online``).
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path

import numpy as np

from comparison.perturbations import PERTURBATIONS
from comparison.reporting import plt
from decomposition import evaluate, train
from ik_env import PumaIKEnv
from learners import exact_decomposition

WORKSPACE = "paper-psom"
NOISE = (1e-4, 1e-3)  # m, rad: sd of the sensor noise
TARGET = (0.01, 1e-4)  # mm, rad
CHANGE = 100
CHECKPOINTS = (53, 60, 70, 80, 90, 100, 150, 200)
AFTER = (25, 50, 60, 75, 100, 150, 200, 300, 400)


def _env(noise: bool, seed: int) -> PumaIKEnv:
    position, orientation = NOISE if noise else (0.0, 0.0)
    env = PumaIKEnv(WORKSPACE, position_noise=position, orientation_noise=orientation)
    env.reset(seed=seed)
    return env


def _errors(ik, env, seed: int) -> tuple[float, float]:
    result = evaluate(ik, env, n_queries=200, random_state=10_000 + seed)
    return result.position_mean, result.orientation_mean


def _learn_until(ik, env, rng, checkpoints, seed: int) -> list[tuple[int, float, float]]:
    """Train on-line up to each checkpoint (movements learned), evaluating there."""
    curve = []
    for checkpoint in checkpoints:
        spent = getattr(ik, "movements_", 0)
        train(ik, env, strategy="fully-overlapped", movements=checkpoint - spent, random_state=rng)
        curve.append((checkpoint, *_errors(ik, env, seed)))
    return curve


def convergence(seeds: int) -> list[list[tuple[int, float, float]]]:
    curves = []
    for seed in range(seeds):
        env = _env(False, seed)
        ik = exact_decomposition(env.unwrapped.robot.geometry.joint_limits)
        curves.append(_learn_until(ik, env, np.random.default_rng(seed), CHECKPOINTS, seed))
        env.close()
    return curves


def relearning(seeds: int) -> list[dict]:
    rows = []
    for kind, perturbation in PERTURBATIONS.items():
        for noise in (False, True):
            for seed in range(seeds):
                env = _env(noise, seed)
                ik = exact_decomposition(env.unwrapped.robot.geometry.joint_limits)
                rng = np.random.default_rng(seed)
                (_, before_p, before_o), *_ = _learn_until(ik, env, rng, (CHANGE,), seed)
                env.robot.perturb(perturbation)  # the learner is not told
                curve = _learn_until(ik, env, rng, [CHANGE + a for a in AFTER], seed)
                if noise:
                    back = [m for m, p, o in curve if p <= 1.5 * before_p and o <= 1.5 * before_o]
                else:
                    back = [m for m, p, o in curve if p <= TARGET[0] and o <= TARGET[1]]
                rows.append(
                    {
                        "kind": kind,
                        "noise": noise,
                        "seed": seed,
                        "before": (before_p, before_o),
                        "curve": curve,
                        "back_after": (back[0] - CHANGE) if back else None,
                        "changes": list(ik.changes_),
                    }
                )
                env.close()
    return rows


def false_alarms(movements: int) -> list[dict]:
    rows = []
    for noise in (False, True):
        env = _env(noise, 0)
        ik = exact_decomposition(env.unwrapped.robot.geometry.joint_limits)
        rng = np.random.default_rng(0)
        train(ik, env, strategy="fully-overlapped", movements=100, random_state=rng)
        ik.solve_.detector.keep_scores = True
        start = time.perf_counter()
        train(ik, env, strategy="fully-overlapped", movements=movements, random_state=rng)
        seconds = time.perf_counter() - start
        scores = np.asarray(ik.solve_.detector.scores)
        rows.append(
            {
                "noise": noise,
                "movements": movements,
                "false_alarms": len(ik.changes_),
                "max_score": float(scores.max()),
                "p99_score": float(np.percentile(scores, 99)),
                "noise_estimate": np.sqrt(ik.solve_.detector.noise).tolist(),
                "ms_per_movement": 1e3 * seconds / movements,
            }
        )
        env.close()
    return rows


def cost() -> dict:
    env = _env(True, 0)
    ik = exact_decomposition(env.unwrapped.robot.geometry.joint_limits)
    rng = np.random.default_rng(0)
    train(ik, env, strategy="fully-overlapped", movements=200, random_state=rng)
    q = env.unwrapped.robot.workspace.sample(2000, rng)
    pose = env.unwrapped.robot.move(q)
    solve = copy.deepcopy(ik.solve_)  # timed apart from the learner
    start = time.perf_counter()
    solve.learn(q, pose.rotation, pose.position, first=ik.movements_, threshold=8.0)
    update = (time.perf_counter() - start) / len(q)
    start = time.perf_counter()
    train(ik, env, strategy="fully-overlapped", movements=2000, random_state=rng)
    chunked = (time.perf_counter() - start) / 2000
    env.close()
    sizes = {"rotation unknowns": len(solve.rotation.solution), "position unknowns": len(solve.position.solution)}
    return {"update_ms": 1e3 * update, "partial_fit_chunks_of_50_ms": 1e3 * chunked, **sizes}


def _plot(curves, relearn, out: Path) -> None:
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for curve in curves:
        m, p, o = np.asarray(curve).T
        axes[0].plot(m, p, "o-", color="C0", alpha=0.6)
        axes[0].plot(m, o, "s--", color="C1", alpha=0.6)
    axes[0].set(title="fully overlapped, noise-free", xlabel="movements", ylabel="mean error (mm; rad dashed)")
    for column, noise in ((1, False), (2, True)):
        for i, kind in enumerate(PERTURBATIONS):
            rows = [r for r in relearn if r["kind"] == kind and r["noise"] == noise]
            m = [CHANGE] + [c[0] for c in rows[0]["curve"]]
            p = np.mean([[r["before"][0]] + [c[1] for c in r["curve"]] for r in rows], axis=0)
            axes[column].plot(m, p, "o-", color=f"C{i}", label=kind)
        title = "after a change at 100, " + ("0.1 mm / 0.001 rad noise" if noise else "noise-free")
        axes[column].set(title=title, xlabel="movements", ylabel="mean position error (mm)")
        axes[column].axvline(CHANGE, color="k", ls=":", lw=1)
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].axhline(TARGET[0], color="k", ls=":", lw=1)
    axes[1].axhline(TARGET[0], color="k", ls=":", lw=1)
    figure.tight_layout()
    figure.savefig(out / "online.png", dpi=110)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds per setting (default: %(default)s)")
    parser.add_argument("--quiet-movements", type=int, default=20_000, help="false-alarm run (default: %(default)s)")
    parser.add_argument("--out", type=Path, default=Path("docs/results/online"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    results = {"cost": cost(), "convergence": convergence(args.seeds), "relearning": relearning(args.seeds)}
    results["false_alarms"] = false_alarms(args.quiet_movements)
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    lines = [f"# On-line learning by the joint solve ({WORKSPACE}, {args.seeds} seeds)", "", "## Convergence", ""]
    lines += ["| movements | pos mean (mm) | ori mean (rad) |", "|---|---|---|"]
    for i, m in enumerate(CHECKPOINTS):
        p = np.mean([c[i][1] for c in results["convergence"]])
        o = np.mean([c[i][2] for c in results["convergence"]])
        lines.append(f"| {m} | {p:.2e} | {o:.2e} |")
    lines += ["", "## Relearning after a change at movement 100", ""]
    lines += ["| perturbation | noise | before (mm / rad) | back after (movements, per seed) | detected at |"]
    lines += ["|---|---|---|---|---|"]
    for r in results["relearning"]:
        before = f"{r['before'][0]:.2e} / {r['before'][1]:.2e}"
        noise = "0.1 mm / 0.001 rad" if r["noise"] else "none"
        lines.append(f"| {r['kind']} | {noise} | {before} | {r['back_after']} | {r['changes']} |")
    lines += ["", "## False alarms on a robot that does not change", ""]
    lines += [
        "| noise | movements | false alarms | max score (sd) | 99% score | noise estimate (m, rad) | ms/movement |"
    ]
    lines += ["|---|---|---|---|---|---|---|"]
    for r in results["false_alarms"]:
        estimate = ", ".join(f"{v:.2e}" for v in r["noise_estimate"])
        lines.append(
            f"| {'0.1 mm / 0.001 rad' if r['noise'] else 'none'} | {r['movements']} | {r['false_alarms']} | "
            f"{r['max_score']:.2f} | {r['p99_score']:.2f} | {estimate} | {r['ms_per_movement']:.2f} |"
        )
    c = results["cost"]
    lines += ["", "## Cost", ""]
    lines += [
        f"Joint solve update: {c['update_ms']:.3f} ms per movement ({c['rotation unknowns']} rotation and "
        f"{c['position unknowns']} position unknowns); `train` continuing in chunks of 50 (env, solve, refitting "
        f"tau's and phi_0's inversions): {c['partial_fit_chunks_of_50_ms']:.3f} ms per movement.",
        "",
    ]
    (args.out / "results.md").write_text("\n".join(lines))
    _plot(results["convergence"], results["relearning"], args.out)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
