"""Latency of one IK answer inside a control loop: the learners against roboticstoolbox, one process.

Run: ``python benchmarks/bench_latency.py [--queries N] [--steps N]``. Every learner is trained on
the ``paper-psom`` workspace and asked the same queries (poses of joints drawn uniformly in it):
one query at a time (``predict`` on a (1, 12) array; median and 95th percentile), then all at
once (the time per query of the batch, best of three), with the precision the answers reach on
the analytic PUMA 560 (mean and largest position error in mm, mean orientation error in rad).
Then the control loops: following a slow path with the previous answer as ``q_hint``, and the
env's ``reach`` mode with the exact learner answering each step (steps a second, env included).

roboticstoolbox-python (the optional extra ``.[bench]``) answers its own PUMA 560, whose joint
convention differs from the project's (theta_2 + 180 deg, theta_3 - 180 deg, base and tool turned
about z; ``docs/env.md``): it is asked poses its model reaches from the same workspace box moved
into its convention, not the same joint vectors. ``ikine_a`` is its closed form; ``ets().ikine_LM``
its C++ Levenberg-Marquardt, started 0.1 rad from the answer. Without the package those rows are
skipped with a message.

Targets (issue 16): the exact decomposition at most 0.2 ms a single query (median) and 20 us a
query batched, keeping its 1e-4 mm class precision; every learner of the recommended set-ups at
most 1 ms a single query, 1-NN decomposed at most 0.1 ms; the ``reach`` loop with the exact
learner at least 1000 steps a second. The machine is shared: the figures move with its load.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition import DecomposedIK, DirectIK, train
from ik_env import PUMA560, PumaIKEnv, forward_kinematics, geodesic_angle
from learners import LocalPSOM, exact_decomposition, exact_direct

# Roboticstoolbox's joint vector for the project's: theta_2 + pi, theta_3 - pi (docs/env.md).
_TO_RTB = np.array([0.0, np.pi, -np.pi, 0.0, 0.0, 0.0])


def _learners(env: PumaIKEnv) -> dict[str, tuple[Any, str]]:
    """Each learner trained on ``env``, with its budget as a label."""
    limits = PUMA560.joint_limits
    plans = {
        "1-NN decomposed": (DecomposedIK(), "partially-overlapped", 4000, {}),
        "local PSOM decomposed": (
            DecomposedIK(LocalPSOM(n_local=4)),
            "partially-overlapped",
            1024,
            {"sampling": "grid"},
        ),
        "exact decomposition": (exact_decomposition(limits), "partially-overlapped", 64, {}),
        "exact direct": (exact_direct(limits), "standard", 1000, {}),
        "DirectIK 1-NN": (DirectIK(), "standard", 4000, {}),
    }
    trained = {}
    for name, (ik, strategy, movements, options) in plans.items():
        env.reset(seed=0)
        trained[name] = (train(ik, env, strategy=strategy, movements=movements, random_state=0, **options), movements)
    return trained


def _single(answer: Callable[[int], object], n: int) -> NDArray:
    for i in range(min(5, n)):  # warm-up: kernels are built on the first query
        answer(i)
    seconds = np.empty(n)
    for i in range(n):
        start = time.perf_counter()
        answer(i)
        seconds[i] = time.perf_counter() - start
    return seconds


def _precision(joints: NDArray, poses: NDArray) -> tuple[float, float, float]:
    reached = forward_kinematics(PUMA560, joints)
    position = 1e3 * np.linalg.norm(reached.position - poses[:, :3], axis=1)
    orientation = geodesic_angle(reached.rotation, poses[:, 3:].reshape(-1, 3, 3))
    return float(position.mean()), float(position.max()), float(orientation.mean())


def _row(name: str, single: NDArray, batched: float | None, precision: tuple[float, float, float], note: str) -> str:
    batch = "n/a" if batched is None else f"{1e6 * batched:.1f}"
    p_mean, p_max, o_mean = precision
    return (
        f"| {name} | {1e3 * np.median(single):.3f} | {1e3 * np.percentile(single, 95):.3f} | {batch} | "
        f"{p_mean:.2g} | {p_max:.2g} | {o_mean:.2g} | {note} |"
    )


def _roboticstoolbox(workspace_joints: NDArray, rng: np.random.Generator) -> list[str]:
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("roboticstoolbox-python is not installed (pip install '.[bench]'): its rows are skipped")
        return []
    robot = rtb.models.DH.Puma560()
    ets = robot.ets()
    q_rtb = workspace_joints + _TO_RTB
    targets = [robot.fkine(q) for q in q_rtb]
    rows = []

    def error(q: NDArray, target: Any) -> tuple[float, float]:
        reached = robot.fkine(q)
        return 1e3 * float(np.linalg.norm(reached.t - target.t)), float(geodesic_angle(reached.R, target.R)[0])

    def timed_row(name: str, solve: Callable[[int], Any], note: str) -> str:
        solutions = []
        single = _single(lambda i: solutions.append(solve(i)), len(targets))
        found = solutions[-len(targets) :]  # the warm-up's answers come first
        errors = np.array([error(s.q, t) for s, t in zip(found, targets, strict=True) if s.success])
        rate = np.mean([s.success for s in found])
        precision = (errors[:, 0].mean(), errors[:, 0].max(), errors[:, 1].mean())
        return _row(name, single, None, precision, f"succeeds {100 * rate:.0f}%{note}")

    rows.append(timed_row("roboticstoolbox ikine_a (closed form)", lambda i: robot.ikine_a(targets[i]), ""))
    starts = q_rtb + rng.uniform(-0.1, 0.1, size=q_rtb.shape)
    rows.append(
        timed_row(
            "roboticstoolbox ets().ikine_LM (C++)",
            lambda i: ets.ikine_LM(targets[i].A, q0=starts[i]),
            " from 0.1 rad away",
        )
    )
    return rows


def _tracking(ik: Any, env: PumaIKEnv, steps: int, rng: np.random.Generator) -> tuple[NDArray, tuple]:
    """Follow a straight joint path (about 0.005 rad a step) with the previous answer as ``q_hint``."""
    ends = env.robot.workspace.sample(2, rng)
    path = ends[0] + np.linspace(0.0, 1.0, steps)[:, None] * (ends[1] - ends[0])
    poses = forward_kinematics(PUMA560, path).to_array()
    answers = np.empty_like(path)
    previous = ik.predict(poses[:1])
    seconds = np.empty(steps)
    for i in range(steps):
        start = time.perf_counter()
        previous = ik.predict(poses[i : i + 1], q_hint=previous)
        seconds[i] = time.perf_counter() - start
        answers[i] = previous[0]
    return seconds, _precision(answers, poses)


def _reach_loop(ik: Any, steps: int) -> tuple[float, float]:
    """Steps a second of ``reach`` episodes answered by ``ik`` each step, and the fraction of successes."""
    env = PumaIKEnv("paper-psom", mode="reach")
    observation, _ = env.reset(seed=1)
    previous, successes, episodes = None, 0, 0
    start = time.perf_counter()
    for _ in range(steps):
        goal = observation["desired_goal"].astype(np.float64)[None]
        previous = ik.predict(goal, q_hint=previous)
        observation, _, terminated, truncated, info = env.step(env.robot.workspace.to_action(previous[0]))
        if terminated or truncated:
            successes += bool(info["is_success"])
            episodes += 1
            observation, _ = env.reset()
            previous = None  # a new target: no hint
    seconds = time.perf_counter() - start
    env.close()
    return steps / seconds, successes / max(episodes, 1)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=200)
    parser.add_argument("--steps", type=int, default=2000, help="steps of the reach loop")
    args = parser.parse_args(argv)
    env = PumaIKEnv("paper-psom")
    learners = _learners(env)
    rng = np.random.default_rng(1)
    joints = env.robot.workspace.sample(args.queries, rng)
    poses = forward_kinematics(PUMA560, joints).to_array()
    env.close()
    print(f"{args.queries} queries on paper-psom, one process; times in ms (single) and us a query (batched)\n")
    print(
        "| learner | single median (ms) | single p95 (ms) | batched (us/query) | pos mean (mm) | pos max (mm) "
        "| ori mean (rad) | trained on |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, (ik, movements) in learners.items():
        single = _single(lambda i, ik=ik: ik.predict(poses[i : i + 1]), len(poses))
        batched = min(_timed(lambda ik=ik: ik.predict(poses)) for _ in range(3)) / len(poses)
        print(_row(name, single, batched, _precision(ik.predict(poses), poses), f"{movements} movements"))
    print(_policy_row(poses))
    for row in _roboticstoolbox(joints, np.random.default_rng(2)):
        print(row)
    print("\nControl loops (the exact decomposition)")
    exact = learners["exact decomposition"][0]
    seconds, (p_mean, p_max, o_mean) = _tracking(exact, PumaIKEnv("paper-psom"), 500, np.random.default_rng(3))
    print(
        f"- following a path with q_hint: median {1e3 * np.median(seconds):.3f} ms, p95 "
        f"{1e3 * np.percentile(seconds, 95):.3f} ms; {p_mean:.2g} mm mean, {p_max:.2g} mm max, {o_mean:.2g} rad"
    )
    rate, success = _reach_loop(exact, args.steps)
    print(f"- reach mode (ArmIKReach-v0's loop, PyBullet included): {rate:.0f} steps/s, {100 * success:.0f}% success")


def _policy_row(poses: NDArray) -> str:
    """``PolicyIK`` around SAC's policy network, untrained: its latency is the network's, whatever it learned."""
    try:
        from stable_baselines3 import SAC
    except ImportError:
        return "| PolicyIK (SAC) | skipped: stable-baselines3 is not installed (`.[rl]`) | | | | | | |"
    from learners import PolicyIK

    env = PumaIKEnv("paper-psom")
    ik = PolicyIK(SAC("MultiInputPolicy", env, seed=0, device="cpu"), env)
    single = _single(lambda i: ik.predict(poses[i : i + 1]), len(poses))
    batched = min(_timed(lambda: ik.predict(poses)) for _ in range(3)) / len(poses)
    env.close()
    row = _row("PolicyIK (SAC network, untrained)", single, batched, (np.nan,) * 3, "precision: results.md, RL")
    return row.replace("| nan ", "| n/a ")


def _timed(function: Callable[[], object]) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
