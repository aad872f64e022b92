"""Cost of a movement through ``move`` against a bare PyBullet loop, the reach loop, and memory over perturbations.

Run: ``python benchmarks/bench_env.py [--movements N] [--perturbations N] [--steps N]``.

The bare loop is what any PyBullet user would write to pose an arm and read its flange: one
``resetJointStatesMultiDof`` of the six joints, then ``getLinkStates(..., computeForwardKinematics=1)``
of the two links the env reads (the flange and the wrist centre), on the same URDF the env loads.
Targets (issue 23): one movement through ``move`` at most 1.3x the bare loop, a batched ``move``
at least as fast as it, the env's ``reach`` loop with the exact decomposition answering each step
at least 5000 steps a second, and flat memory over 2000 perturbations that rebuild the body.
Timings are the best of several repeats, the bare loop and ``move`` taking turns so that the
shared machine's load falls on both alike; all runs happen in this one process.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable

import numpy as np
import pybullet
from _timing import best_seconds
from bench_latency import reach_loop, reach_split

from decomposition import train
from ik_env import PUMA560, Perturbation, PumaIKEnv
from ik_env.urdf import WRIST_LINK, frame_link_name, urdf_text
from learners import exact_decomposition


def _rss_mb() -> float:
    with open("/proc/self/statm") as file:
        return int(file.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def bare_loop(q: np.ndarray) -> tuple[Callable[[], None], Callable[[], None]]:
    """The bare PyBullet loop over the rows of ``q`` (n, 6) rad, and the function that disconnects it."""
    client = pybullet.connect(pybullet.DIRECT)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as file:
        file.write(urdf_text(PUMA560))
    body = pybullet.loadURDF(file.name, useFixedBase=True, physicsClientId=client)
    os.remove(file.name)
    infos = [
        pybullet.getJointInfo(body, i, physicsClientId=client)
        for i in range(pybullet.getNumJoints(body, physicsClientId=client))
    ]
    revolute = [info[0] for info in infos if info[2] == pybullet.JOINT_REVOLUTE]
    by_link = {info[12].decode(): info[0] for info in infos}
    links = [by_link[frame_link_name(6)], by_link[WRIST_LINK]]
    rows = q.tolist()

    def loop() -> None:
        for row in rows:
            pybullet.resetJointStatesMultiDof(body, revolute, [[x] for x in row], physicsClientId=client)
            pybullet.getLinkStates(body, links, computeForwardKinematics=1, physicsClientId=client)

    return loop, lambda: pybullet.disconnect(physicsClientId=client)


def _taking_turns(functions: list[Callable[[], object]], repeats: int) -> list[float]:
    """Each function's best of ``repeats`` runs, the functions run in turn within each repeat."""
    best = [np.inf] * len(functions)
    for _ in range(repeats):
        for k, function in enumerate(functions):
            best[k] = min(best[k], best_seconds(function, 1))
    return best


def reach_rate(steps: int) -> tuple[float, float, np.ndarray, np.ndarray]:
    """``reach_loop`` with the exact decomposition (64 movements) answering each step: rate, successes, split."""
    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    ik = train(
        exact_decomposition(PUMA560.joint_limits), env, strategy="partially-overlapped", movements=64, random_state=0
    )
    env.close()
    reach_loop(ik, min(200, steps))  # warm-up: the kernels load, PyBullet's first calls
    return reach_loop(ik, steps)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=5000)
    parser.add_argument("--perturbations", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--steps", type=int, default=4000, help="steps of the reach loop")
    args = parser.parse_args(argv)

    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    q = env.robot.workspace.sample(args.movements, np.random.default_rng(0))

    loop, disconnect = bare_loop(q)
    bare, single, batched = _taking_turns(
        [loop, lambda: [env.robot.move(row) for row in q], lambda: env.robot.move(q)], args.repeats
    )
    disconnect()
    n = args.movements
    print(f"movements per run: {n}, best of {args.repeats}")
    print(f"bare PyBullet loop     {1e6 * bare / n:7.2f} us/movement")
    print(f"move, one at a time    {1e6 * single / n:7.2f} us/movement  ratio {single / bare:.2f} (target <= 1.3)")
    print(f"move, batched          {1e6 * batched / n:7.2f} us/movement  ratio {batched / bare:.2f} (target <= 1)")
    rate, success, learner, stepping = reach_rate(args.steps)
    print(f"reach loop, exact decomposition answering each step: {rate:.0f} steps/s, {100 * success:.0f}% success")
    print(f"  {reach_split(learner, stepping)}")

    links = [Perturbation(a=[0, 1e-4, 0, 0, 0, 0]), Perturbation(a=[0, -1e-4, 0, 0, 0, 0])]
    for i in range(100):  # warm-up: allocator pools, PyBullet's first reloads
        env.robot.perturb(links[i % 2])
    start_mb = _rss_mb()
    samples = []
    start = time.perf_counter()
    for i in range(args.perturbations):
        env.robot.perturb(links[i % 2])
        env.robot.move(q[i % n])
        if (i + 1) % (args.perturbations // 4) == 0:
            samples.append(_rss_mb() - start_mb)
    seconds = time.perf_counter() - start
    print(
        f"{args.perturbations} link perturbations (body rebuilt each time): {1e3 * seconds / args.perturbations:.2f} "
        f"ms each; resident memory growth at each quarter: {', '.join(f'{s:+.1f}' for s in samples)} MB"
    )
    env.close()


if __name__ == "__main__":
    main()
