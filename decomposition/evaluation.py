"""The paper's measurement protocol, on uncounted true poses.

A query is the pose of a joint vector drawn uniformly in the workspace (so it is reachable);
the learner's answer is executed on the true robot and its position error (mm) and geodesic
orientation error (rad) against the query are reported, mean and standard deviation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ik_env import as_generator, as_robot, geodesic_angle, project_to_so3

__all__ = ["Evaluation", "check_omega0", "evaluate"]


@dataclass(frozen=True)
class Evaluation:
    """Errors of a learner's answers, executed on the true robot.

    Attributes
    ----------
    position_mm : ndarray, shape (n_queries,)
        |X(q) - X_query| in mm for each query.
    orientation_rad : ndarray, shape (n_queries,)
        Geodesic angle between R(q) and R_query, rad.
    movements : int
        Movements the learner had spent (``ik.movements_``, or -1 when unknown).
    outside_limits : ndarray of bool, shape (n_queries,), optional
        Answers with a joint outside the robot's joint limits: the robot would refuse them,
        so their errors are what the answer would reach, not what the robot does.
    tolerance_mm, tolerance_rad : float
        An answer succeeds when within both (``success``, ``success_rate``).
    """

    position_mm: NDArray[np.float64]
    orientation_rad: NDArray[np.float64]
    movements: int = -1
    outside_limits: NDArray[np.bool_] | None = None
    tolerance_mm: float = 1.0
    tolerance_rad: float = 0.01

    @property
    def success(self) -> NDArray[np.bool_]:
        """Answers (n_queries,) within ``tolerance_mm`` and ``tolerance_rad`` of their query, and inside the limits."""
        within = (self.position_mm <= self.tolerance_mm) & (self.orientation_rad <= self.tolerance_rad)
        return within if self.outside_limits is None else within & ~self.outside_limits

    @property
    def success_rate(self) -> float:
        """The fraction of answers that succeed (``success``)."""
        return float(self.success.mean())

    @property
    def n_outside_limits(self) -> int:
        """How many answers the robot would refuse (a joint outside its limits)."""
        return 0 if self.outside_limits is None else int(self.outside_limits.sum())

    @property
    def position_mean(self) -> float:
        return float(self.position_mm.mean())

    @property
    def position_sd(self) -> float:
        return float(self.position_mm.std())

    @property
    def orientation_mean(self) -> float:
        return float(self.orientation_rad.mean())

    @property
    def orientation_sd(self) -> float:
        return float(self.orientation_rad.std())

    def as_dict(self) -> dict[str, float]:
        """Mean and standard deviation of both errors (mm, rad), the paper's figures.

        Returns
        -------
        dict of str to float
            ``movements``; ``position_mean_mm``, ``position_sd_mm``; ``orientation_mean_rad``,
            ``orientation_sd_rad``; ``outside_limits`` (a count); ``success_rate`` (a fraction);
            ``tolerance_mm``, ``tolerance_rad``.
        """
        return {
            "movements": self.movements,
            "position_mean_mm": self.position_mean,
            "position_sd_mm": self.position_sd,
            "orientation_mean_rad": self.orientation_mean,
            "orientation_sd_rad": self.orientation_sd,
            "outside_limits": self.n_outside_limits,
            "success_rate": self.success_rate,
            "tolerance_mm": self.tolerance_mm,
            "tolerance_rad": self.tolerance_rad,
        }

    def __str__(self) -> str:
        text = (
            f"position {self.position_mean:.3f} +- {self.position_sd:.3f} mm, "
            f"orientation {self.orientation_mean:.4f} +- {self.orientation_sd:.4f} rad; "
            f"{100 * self.success_rate:.1f}% within {self.tolerance_mm:g} mm and {self.tolerance_rad:g} rad"
        )
        if self.n_outside_limits:
            text += f"; {self.n_outside_limits} of {len(self.position_mm)} answers outside the joint limits"
        return text


def evaluate(
    ik: Any,
    robot: Any,
    *,
    n_queries: int = 200,
    random_state: int | np.random.Generator | None = None,
    tolerance_mm: float = 1.0,
    tolerance_rad: float = 0.01,
) -> Evaluation:
    """Query ``ik`` with reachable poses and measure its answers on the true robot.

    A query is the pose of a joint vector drawn uniformly in the workspace; the answer is
    executed with ``robot.true_pose`` (noise-free for the simulated robot, not counted as movements).
    Answers with a joint outside the robot's joint limits, which the robot would refuse, are
    counted in ``Evaluation.outside_limits``.

    On a robot that carries a payload (``payload_range``), each query carries one drawn from
    that range: the query pose, and the pose the answer reaches, are the robot's under it, and
    a learner that takes the payload (``payload_input_`` true, as ``learners.AdaptiveIK``) is
    told it; any other answers blind.

    Parameters
    ----------
    ik : object with ``predict(X (n, 12)) -> (n, 6)``
    robot : ik_env.Robot or gymnasium.Env
        A ``PumaIK`` env or any object implementing the ``ik_env.Robot`` protocol.
    n_queries : int
        The paper uses 200 (nearest neighbour) and 400 (PSOM).
    random_state : int, Generator or None
    tolerance_mm, tolerance_rad : float > 0
        The success tolerance (``Evaluation.success_rate``): within 1 mm and 0.01 rad by default.

    Returns
    -------
    Evaluation
    """
    if not callable(getattr(ik, "predict", None)):
        raise TypeError(f"ik must be a fitted learner with predict(X (n, 12)) -> joints (n, 6), got {ik!r}")
    for name, value in (("tolerance_mm", tolerance_mm), ("tolerance_rad", tolerance_rad)):
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating) or not value > 0:
            raise ValueError(f"{name} must be a number > 0, got {value!r}")
    if isinstance(n_queries, bool) or not isinstance(n_queries, int | np.integer) or n_queries < 1:
        raise ValueError(f"n_queries must be a positive int, got {n_queries!r}")
    robot = as_robot(robot)
    rng = as_generator(random_state, "random_state")
    joints = robot.workspace.sample(int(n_queries), rng)
    payload_range = getattr(robot, "payload_range", None)
    if payload_range is None:
        queries = robot.true_pose(joints)
        answers = np.asarray(ik.predict(queries.to_array()), dtype=np.float64)
    else:
        carried = rng.uniform(payload_range[0], payload_range[1], int(n_queries))
        queries = robot.true_pose(joints, payload=carried)
        told = {"payload": carried} if getattr(ik, "payload_input_", False) else {}
        answers = np.asarray(ik.predict(queries.to_array(), **told), dtype=np.float64)
    if answers.shape != (n_queries, 6) or not np.all(np.isfinite(answers)):
        raise ValueError(f"ik.predict must return finite joints of shape ({n_queries}, 6), got {answers.shape}")
    reached = robot.true_pose(answers) if payload_range is None else robot.true_pose(answers, payload=carried)
    limits = robot.geometry.joint_limits
    return Evaluation(
        1000.0 * np.linalg.norm(reached.position - queries.position, axis=1),
        geodesic_angle(reached.rotation, queries.rotation),
        int(getattr(ik, "movements_", -1)),
        ~np.all((answers >= limits[:, 0]) & (answers <= limits[:, 1]), axis=1),
        float(tolerance_mm),
        float(tolerance_rad),
    )


def check_omega0(
    ik: Any, robot: Any, *, n_checks: int = 5, random_state: int | np.random.Generator | None = None
) -> float:
    """Measure Omega_0 on the robot, spending ``n_checks + 1`` movements.

    With nu held at nu', Omega_0(theta) Omega(theta, nu') must equal Omega(theta_0, nu'); this
    checks that at ``n_checks`` random theta without involving phi_0. After damage to the last
    links only, a small value says Omega_0 is still right and its learning can be suspended
    (``ik.set_params(learn_omega0=False)``, paper Sec. III-C).

    Parameters
    ----------
    ik : DecomposedIK
        Fitted.
    robot : ik_env.Robot or gymnasium.Env
    n_checks : int
    random_state : int, Generator or None

    Returns
    -------
    float
        Mean angle (rad) between Omega_0(theta) Omega(theta, nu') and Omega(theta_0, nu').
    """
    if getattr(ik, "payload_input_", False):
        raise ValueError(
            "check_omega0 checks an Omega_0 of theta alone, got one that takes the payload (payload_input=True)"
        )
    robot = as_robot(robot)
    rng = as_generator(random_state, "random_state")
    theta = robot.workspace.sample(n_checks, rng)[:, :3]
    q = np.vstack([np.hstack([ik.theta0_, ik.nu_ref_]), np.hstack([theta, np.broadcast_to(ik.nu_ref_, (n_checks, 3))])])
    pose = robot.move(q)

    omega0 = project_to_so3(np.asarray(ik.omega0_.predict(theta), dtype=np.float64).reshape(n_checks, 3, 3))
    return float(
        np.mean(geodesic_angle(omega0 @ pose.rotation[1:], np.broadcast_to(pose.rotation[0], (n_checks, 3, 3))))
    )
