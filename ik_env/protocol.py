"""The ``Robot`` protocol: what learning strategies, evaluation and learners need of an arm.

A strategy commands joints and observes poses; evaluation executes answers on the true arm;
nothing else is asked. ``SimulatedRobot`` (the PyBullet arm inside the envs) implements
it, and so can a few lines around a real arm's driver::

    class MyArm:
        def __init__(self, driver, workspace, geometry):
            self.driver, self.workspace, self.geometry = driver, workspace, geometry
            self.movements = 0

        def move(self, joints, rng=None):
            q = ik_env.as_joints(joints, "joints")
            poses = [self.driver.go_to_and_measure(row) for row in q]  # (position m, rotation 3x3)
            self.movements += len(q)
            return ik_env.Pose(np.array([p for p, _ in poses]), np.array([r for _, r in poses]))

        def true_pose(self, joints):
            return self.move(joints)  # a real arm measures; counting it is the wrapper's choice

        def perturb(self, perturbation):
            raise NotImplementedError("a real arm changes by itself")
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ik_env.geometry import ArmGeometry
from ik_env.kinematics import Pose
from ik_env.perturbation import Perturbation
from ik_env.workspace import Workspace

__all__ = ["Robot", "as_robot"]

_MEMBERS = ("move", "true_pose", "perturb", "workspace", "movements", "geometry")


@runtime_checkable
class Robot(Protocol):
    """A 6R arm that learners can command: counted movements in, observed poses out.

    Attributes
    ----------
    workspace : Workspace
        The joint box (rad) that strategies and evaluation sample from.
    movements : int
        Movements executed so far (each row of a :meth:`move` is one).
    geometry : ArmGeometry
        The arm's kinematic description (a ``DHGeometry`` or any other arm description): the
        true, current one for a simulated arm, the nominal one for a real arm. Strategies use
        it only where a learner asks for the nominal model (``cross_point="nominal"``).

    Optional attributes that strategies use when present: ``nominal_geometry`` (the geometry
    as built; default ``geometry``) and ``cross_point_sensor`` (bool; whether :meth:`move`
    reports ``Pose.cross_point``; default False).
    """

    workspace: Workspace
    movements: int
    geometry: ArmGeometry

    def move(self, joints: ArrayLike, rng: np.random.Generator | None = None) -> Pose:
        """Execute each row of ``joints`` (6,) or (n, 6) rad, one movement each, and observe the poses."""
        ...

    def true_pose(self, joints: ArrayLike) -> Pose:
        """The pose (n, ...) that ``joints`` (n, 6) rad reach, for evaluation."""
        ...

    def perturb(self, perturbation: Perturbation) -> None:
        """Change the arm's geometry by ``perturbation`` now."""
        ...


def as_robot(robot_or_env: Any) -> Robot:
    """The robot behind ``robot_or_env``: a Gymnasium env's ``unwrapped.robot``, or the object itself.

    Parameters
    ----------
    robot_or_env : Robot or gymnasium.Env
        An object implementing :class:`Robot`, or an env (wrapped or not) whose ``unwrapped``
        has a ``robot`` attribute implementing it.

    Returns
    -------
    Robot

    Raises
    ------
    TypeError
        Naming the members the object lacks.
    """
    candidate = robot_or_env
    unwrapped = getattr(robot_or_env, "unwrapped", None)
    if unwrapped is not None and isinstance(getattr(unwrapped, "robot", None), Robot):
        candidate = unwrapped.robot
    if isinstance(candidate, Robot):
        return candidate
    missing = [name for name in _MEMBERS if not hasattr(candidate, name)]
    raise TypeError(
        f"expected an ik_env.Robot (move, true_pose, perturb, workspace, movements, geometry) or an env with one "
        f"as env.unwrapped.robot; {type(robot_or_env).__name__} lacks {missing}"
    )
