"""Latency of one IK answer inside a control loop: the learners against roboticstoolbox, one process.

Run: ``python benchmarks/bench_latency.py [--queries N] [--steps N] [--no-first-call |
--first-call-only]``. Every learner is trained on the ``paper-psom`` workspace and asked the same
queries (poses of joints drawn uniformly in it): one query at a time (``predict`` on a (1, 12)
array; the 50th, 95th and 99th percentiles and the largest wall-clock time, and the median and 99th
percentile of the thread's CPU time: on a shared machine a wall-clock tail is mostly preemption),
then all at once (the time per query of the batch, best of three), with the precision the answers
reach on the analytic PUMA 560 (mean and largest position error in mm, mean orientation error in
rad). The exact and the 1-NN decompositions are timed again by their numpy path
(``decomposition._compiled.ENABLED`` off), and ``AdaptiveIK`` by its own
(``learners._calibrated_fast.ENABLED`` off), in the same run, and both ``AdaptiveIK`` and its
``CalibratedIK`` on poses out of reach (moved 2.5 m from the origin). Then the control loops:
following a slow path with the previous answer as ``q_hint``, and the env's ``reach`` mode with the
exact learner answering each step (steps a second, env included). Last, the first call of a session:
the exact decomposition's and ``AdaptiveIK``'s first ``predict`` in a fresh interpreter, once with
an empty numba cache (the kernels compile) and once with the cache that run left (they load);
``--first-call-only`` runs that part alone.

roboticstoolbox-python (the optional extra ``.[bench]``) answers its own PUMA 560, whose joint
convention differs from the project's (theta_2 + 180 deg, theta_3 - 180 deg, base and tool turned
about z; ``docs/env.md``): it is asked poses its model reaches from the same workspace box moved
into its convention, not the same joint vectors. ``ikine_a`` is its closed form; ``ets().ikine_LM``
its C++ Levenberg-Marquardt, started 0.1 rad from the answer. Without the package those rows and
the ratio to ``ikine_a`` are skipped with a message.

Targets (issue 23): the exact decomposition and ``AdaptiveIK`` at most 50 us a single query
(median), 200 us at the 99th percentile and 0.2x roboticstoolbox's ``ikine_a`` in the same run,
10 us a query batched, keeping the 1e-4 mm class precision; 1-NN decomposed at most 30 us; every
recommended set-up at most 1 ms at the 99th percentile; the ``reach`` loop with the exact learner
at least 5000 steps a second. The machine is shared: the figures move with its load.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition import DecomposedIK, DirectIK, _compiled, train
from ik_env import PUMA560, PumaIKEnv, forward_kinematics, geodesic_angle
from learners import AdaptiveIK, LocalPSOM, _calibrated_fast, exact_decomposition, exact_direct, residual_decomposition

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
        "residual decomposition": (residual_decomposition(limits), "partially-overlapped", 64, {}),
        "AdaptiveIK": (AdaptiveIK(PUMA560), "standard", 64, {}),
        "exact direct": (exact_direct(limits), "standard", 1000, {}),
        "DirectIK 1-NN": (DirectIK(), "standard", 4000, {}),
    }
    trained = {}
    for name, (ik, strategy, movements, options) in plans.items():
        env.reset(seed=0)
        trained[name] = (train(ik, env, strategy=strategy, movements=movements, random_state=0, **options), movements)
    return trained


def _single(answer: Callable[[int], object], n: int) -> NDArray:
    """Each of n single answers' wall-clock and thread CPU seconds, shape (n, 2).

    On a shared machine a wall-clock tail is mostly the query's thread waiting for a core (a
    preemption costs milliseconds); its CPU time is what the query itself took.
    """
    for i in range(min(5, n)):  # warm-up: kernels are built on the first query
        answer(i)
    seconds = np.empty((n, 2))
    for i in range(n):
        cpu, start = time.thread_time(), time.perf_counter()
        answer(i)
        seconds[i] = time.perf_counter() - start, time.thread_time() - cpu
    return seconds


def _precision(joints: NDArray, poses: NDArray) -> tuple[float, float, float]:
    reached = forward_kinematics(PUMA560, joints)
    position = 1e3 * np.linalg.norm(reached.position - poses[:, :3], axis=1)
    orientation = geodesic_angle(reached.rotation, poses[:, 3:].reshape(-1, 3, 3))
    return float(position.mean()), float(position.max()), float(orientation.mean())


def _row(name: str, single: NDArray, batched: float | None, precision: tuple[float, float, float], note: str) -> str:
    batch = "n/a" if batched is None else f"{1e6 * batched:.1f}"
    p_mean, p_max, o_mean = precision
    p50, p95, p99, top = 1e6 * np.percentile(single[:, 0], [50, 95, 99, 100])
    cpu50, cpu99 = 1e6 * np.percentile(single[:, 1], [50, 99])
    return (
        f"| {name} | {p50:.0f} | {p95:.0f} | {p99:.0f} | {top:.0f} | {cpu50:.0f} | {cpu99:.0f} | {batch} | "
        f"{p_mean:.2g} | {p_max:.2g} | {o_mean:.2g} | {note} |"
    )


def _roboticstoolbox(workspace_joints: NDArray, rng: np.random.Generator) -> tuple[list[str], float | None]:
    """roboticstoolbox's rows, and the median seconds of its ``ikine_a`` (None without the package)."""
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("roboticstoolbox-python is not installed (pip install '.[bench]'): its rows are skipped")
        return [], None
    robot = rtb.models.DH.Puma560()
    ets = robot.ets()
    q_rtb = workspace_joints + _TO_RTB
    targets = [robot.fkine(q) for q in q_rtb]
    rows = []

    def error(q: NDArray, target: Any) -> tuple[float, float]:
        reached = robot.fkine(q)
        return 1e3 * float(np.linalg.norm(reached.t - target.t)), float(geodesic_angle(reached.R, target.R)[0])

    medians = []

    def timed_row(name: str, solve: Callable[[int], Any], note: str) -> str:
        solutions = []
        single = _single(lambda i: solutions.append(solve(i)), len(targets))
        medians.append(float(np.median(single[:, 0])))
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
    return rows, medians[0]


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


def reach_loop(ik: Any, steps: int) -> tuple[float, float, NDArray, NDArray]:
    """Steps a second of ``reach`` episodes answered by ``ik`` each step, the fraction of successes, and
    the seconds of each step spent in ``ik.predict`` and in the env (its step and any reset it ends with)."""
    env = PumaIKEnv("paper-psom", mode="reach")
    observation, _ = env.reset(seed=1)
    previous, successes, episodes = None, 0, 0
    clock = time.perf_counter
    marks = np.empty((steps, 3))
    start = clock()
    for k in range(steps):
        marks[k, 0] = clock()
        goal = observation["desired_goal"].astype(np.float64)[None]
        previous = ik.predict(goal, q_hint=previous)
        marks[k, 1] = clock()
        observation, _, terminated, truncated, info = env.step(env.robot.workspace.to_action(previous[0]))
        if terminated or truncated:
            successes += bool(info["is_success"])
            episodes += 1
            observation, _ = env.reset()
            previous = None  # a new target: no hint
        marks[k, 2] = clock()
    seconds = clock() - start
    env.close()
    return steps / seconds, successes / max(episodes, 1), marks[:, 1] - marks[:, 0], marks[:, 2] - marks[:, 1]


def reach_split(learner: NDArray, env: NDArray) -> str:
    """The reach loop's step split into the learner's and the env's parts (us, mean and median)."""
    return (
        f"a step: learner's predict {1e6 * learner.mean():.0f} us mean ({1e6 * np.median(learner):.0f} median), "
        f"the env's step and reset {1e6 * env.mean():.0f} us mean ({1e6 * np.median(env):.0f} median)"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=200)
    parser.add_argument("--steps", type=int, default=2000, help="steps of the reach loop")
    parser.add_argument("--no-first-call", action="store_true", help="skip the first-call (compile) timing")
    parser.add_argument("--first-call-only", action="store_true", help="only the first-call (compile) timing")
    args = parser.parse_args(argv)
    if args.first_call_only:
        _first_calls()
        return
    env = PumaIKEnv("paper-psom")
    learners = _learners(env)
    rng = np.random.default_rng(1)
    joints = env.robot.workspace.sample(args.queries, rng)
    poses = forward_kinematics(PUMA560, joints).to_array()
    env.close()
    print(f"{args.queries} queries on paper-psom, one process; single-query times and batched time per query in us\n")
    print(
        "| learner | single p50 | p95 | p99 | max | CPU p50 | CPU p99 | batched (us/query) | pos mean (mm) "
        "| pos max (mm) | ori mean (rad) | trained on |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    medians = {}
    for name, (ik, movements) in learners.items():
        single = _single(lambda i, ik=ik: ik.predict(poses[i : i + 1]), len(poses))
        batched = min(_timed(lambda ik=ik: ik.predict(poses)) for _ in range(3)) / len(poses)
        medians[name] = float(np.median(single[:, 0]))
        print(_row(name, single, batched, _precision(ik.predict(poses), poses), f"{movements} movements"))
    # The same learners by their numpy path.
    compiled, _compiled.ENABLED, _calibrated_fast.ENABLED = _compiled.ENABLED, False, False
    for name in ("1-NN decomposed", "exact decomposition", "AdaptiveIK"):
        ik, movements = learners[name]
        single = _single(lambda i, ik=ik: ik.predict(poses[i : i + 1]), len(poses))
        batched = min(_timed(lambda ik=ik: ik.predict(poses)) for _ in range(3)) / len(poses)
        precision = _precision(ik.predict(poses), poses)
        print(_row(f"{name} (numpy path)", single, batched, precision, f"{movements} movements"))
    _compiled.ENABLED = _calibrated_fast.ENABLED = compiled
    print(_policy_row(poses))
    rows, closed_form = _roboticstoolbox(joints, np.random.default_rng(2))
    for row in rows:
        print(row)
    if closed_form is not None:
        for name in ("exact decomposition", "AdaptiveIK"):
            print(f"- {name} single median / roboticstoolbox ikine_a median: {medians[name] / closed_form:.2f}")
    print(_out_of_reach(learners["AdaptiveIK"][0], poses[:20]))
    print("\nControl loops (the exact decomposition)")
    exact = learners["exact decomposition"][0]
    seconds, (p_mean, p_max, o_mean) = _tracking(exact, PumaIKEnv("paper-psom"), 500, np.random.default_rng(3))
    p50, p95, p99, top = 1e6 * np.percentile(seconds, [50, 95, 99, 100])
    print(
        f"- following a path with q_hint: p50 {p50:.0f} us, p95 {p95:.0f} us, p99 {p99:.0f} us, max {top:.0f} us; "
        f"{p_mean:.2g} mm mean, {p_max:.2g} mm max, {o_mean:.2g} rad"
    )
    rate, success, learner, stepping = reach_loop(exact, args.steps)
    print(f"- reach mode (ArmIKReach-v0's loop, PyBullet included): {rate:.0f} steps/s, {100 * success:.0f}% success")
    print(f"  {reach_split(learner, stepping)}")
    if not args.no_first_call:
        _first_calls()


def _out_of_reach(ik: Any, poses: NDArray) -> str:
    """Median single-query times of poses moved 2.5 m from the world origin (beyond the PUMA's reach).

    ``AdaptiveIK`` and its ``CalibratedIK``, compiled and by their numpy path; each answer misses its
    pose, as its self-check says (the warnings are silenced).
    """
    far = poses.copy()
    far[:, :3] *= 2.5 / np.linalg.norm(far[:, :3], axis=1, keepdims=True)
    times = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for compiled in (True, False):
            _calibrated_fast.ENABLED = compiled
            for name, learner in (("AdaptiveIK", ik), ("its CalibratedIK", ik.calibration_)):
                times[name, compiled] = np.median(
                    [_timed(lambda i=i, a=learner: a.predict(far[i : i + 1])) for i in range(len(far))]
                )
        _calibrated_fast.ENABLED = True
        residual = ik.predict(far, return_residual=True)[1]
    parts = [
        f"{name} {1e3 * times[name, True]:.1f} ms (numpy path {1e3 * times[name, False]:.0f} ms)"
        for name in ("AdaptiveIK", "its CalibratedIK")
    ]
    reach = f"- {len(far)} poses out of reach (2.5 m from the origin), median single query: {', '.join(parts)}"
    return f"{reach}; self-check at least {1e3 * residual.min():.0f} mm"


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


# A fresh interpreter trains a learner, then times its first predict (kernels compiled or loaded).
_FIRST_CALL = """
import time
import numpy as np
from decomposition import train
from ik_env import PUMA560, PumaIKEnv, forward_kinematics
from learners import AdaptiveIK, exact_decomposition
env = PumaIKEnv("paper-psom")
env.reset(seed=0)
learner, strategy = {LEARNER}
ik = train(learner, env, strategy=strategy, movements=64, random_state=0)
pose = forward_kinematics(PUMA560, env.robot.workspace.sample(1, np.random.default_rng(1))).to_array()
start = time.perf_counter()
ik.predict(pose)
first = time.perf_counter() - start
start = time.perf_counter()
ik.predict(pose)
print(first, time.perf_counter() - start)
"""


_FIRST_LEARNERS = {
    "exact decomposition": '(exact_decomposition(PUMA560.joint_limits), "partially-overlapped")',
    "AdaptiveIK": '(AdaptiveIK(PUMA560), "standard")',
}


def _first_calls() -> None:
    """The first predict of a session: with an empty numba cache (compiling) and with the cache it left."""
    for name, learner in _FIRST_LEARNERS.items():
        print(f"\nFirst call of a session ({name}, fresh interpreter; numba's cache in a new directory)")
        with tempfile.TemporaryDirectory() as cache:
            environment = {**os.environ, "NUMBA_CACHE_DIR": cache}
            script = _FIRST_CALL.replace("{LEARNER}", learner)
            for label in ("empty cache (compiles)", "cache left by the run before (loads)"):
                done = subprocess.run(
                    [sys.executable, "-c", script], env=environment, capture_output=True, text=True, check=True
                )
                first, second = map(float, done.stdout.split()[-2:])
                print(f"- {label}: first predict {first:.2f} s, the next {1e6 * second:.0f} us")


def _timed(function: Callable[[], object]) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
