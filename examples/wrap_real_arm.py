"""Wrap a real arm's driver in the ``ik_env.Robot`` protocol and train any learner on it.

Run: ``python examples/wrap_real_arm.py``. The "driver" here is a stand-in that measures the
analytic PUMA 560 with a small encoder error it does not reveal; replace ``FakeDriver`` by your
arm's driver (command joints, wait, read the tracker) and nothing else changes.
"""

from __future__ import annotations

import argparse

import numpy as np

import ik_env
from decomposition import DecomposedIK, evaluate, train


class FakeDriver:
    """Goes to joints and measures the flange: (position m, rotation 3x3)."""

    def __init__(self) -> None:
        self._true = ik_env.PUMA560.perturbed(ik_env.Perturbation(joint_offset=[0.01, -0.02, 0.01, 0.0, 0.02, 0.0]))

    def go_to_and_measure(self, joints):
        pose = ik_env.forward_kinematics(self._true, joints)
        return pose.position[0], pose.rotation[0]


class MyArm:
    """The five members of ik_env.Robot around a driver."""

    def __init__(self, driver: FakeDriver) -> None:
        self.driver, self.movements = driver, 0
        self.workspace = ik_env.make_workspace("paper-nn", ik_env.PUMA560)
        self.geometry = ik_env.PUMA560  # the nominal model: a real arm does not know its true one

    def move(self, joints, rng=None) -> ik_env.Pose:
        q = ik_env.as_joints(joints, "joints")
        measured = [self.driver.go_to_and_measure(row) for row in q]
        self.movements += len(q)
        return ik_env.Pose(np.array([p for p, _ in measured]), np.array([r for _, r in measured]))

    def true_pose(self, joints) -> ik_env.Pose:
        return self.move(joints)  # a real arm can only measure

    def perturb(self, perturbation) -> None:
        raise NotImplementedError("a real arm changes by itself")


def main(argv: list[str] | None = None) -> float:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=400)
    args = parser.parse_args(argv)
    arm = MyArm(FakeDriver())
    assert isinstance(arm, ik_env.Robot)
    ik = train(DecomposedIK(), arm, strategy="partially-overlapped", movements=args.movements, random_state=0)
    spent = arm.movements
    result = evaluate(ik, arm, n_queries=100, random_state=1)
    print(f"trained on {spent} movements of the wrapped arm; answers measured on it: {result}")
    return result.position_mean


if __name__ == "__main__":
    main()
