"""Cost of a movement through ``move`` against a bare PyBullet loop, and memory over perturbations.

Run: ``python benchmarks/bench_env.py [--movements N] [--perturbations N]``.

The bare loop is what any PyBullet user would write to pose an arm and read its flange:
``resetJointState`` on each of the six joints, then ``getLinkState(..., computeForwardKinematics=1)``
on the same URDF the env loads. Targets: one movement through ``move`` at
most 2x the bare loop, a batched ``move`` at least as fast as it, and flat memory over 2000
perturbations that rebuild the body. Timings are the best of several repeats, to keep the
shared machine's noise out; all runs happen in this one process.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np
import pybullet
from _timing import best_seconds

from ik_env import PUMA560, Perturbation, PumaIKEnv
from ik_env.urdf import urdf_text


def _rss_mb() -> float:
    with open("/proc/self/statm") as file:
        return int(file.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def bare_loop_seconds(q: np.ndarray, repeats: int) -> float:
    client = pybullet.connect(pybullet.DIRECT)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as file:
        file.write(urdf_text(PUMA560))
    body = pybullet.loadURDF(file.name, useFixedBase=True, physicsClientId=client)
    os.remove(file.name)
    revolute = [
        i
        for i in range(pybullet.getNumJoints(body, physicsClientId=client))
        if pybullet.getJointInfo(body, i, physicsClientId=client)[2] == pybullet.JOINT_REVOLUTE
    ]
    flange = pybullet.getNumJoints(body, physicsClientId=client) - 1
    rows = q.tolist()

    def loop():
        for row in rows:
            for joint, value in zip(revolute, row, strict=True):
                pybullet.resetJointState(body, joint, value, physicsClientId=client)
            pybullet.getLinkState(body, flange, computeForwardKinematics=1, physicsClientId=client)

    seconds = best_seconds(loop, repeats)
    pybullet.disconnect(physicsClientId=client)
    return seconds


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=5000)
    parser.add_argument("--perturbations", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)

    env = PumaIKEnv("paper-psom")
    env.reset(seed=0)
    q = env.robot.workspace.sample(args.movements, np.random.default_rng(0))

    bare = bare_loop_seconds(q, args.repeats)
    single = best_seconds(lambda: [env.robot.move(row) for row in q], args.repeats)
    batched = best_seconds(lambda: env.robot.move(q), args.repeats)
    n = args.movements
    print(f"movements per run: {n}, best of {args.repeats}")
    print(f"bare PyBullet loop     {1e6 * bare / n:7.2f} us/movement")
    print(f"move, one at a time    {1e6 * single / n:7.2f} us/movement  ratio {single / bare:.2f} (target <= 2)")
    print(f"move, batched          {1e6 * batched / n:7.2f} us/movement  ratio {batched / bare:.2f} (target <= 1)")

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
