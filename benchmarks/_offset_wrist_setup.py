"""What every part of ``bench_offset_wrist.py`` shares: the seeded change, the env and the measurement."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np

import ik_env
from decomposition import SelfCheckWarning

gym.register_envs(ik_env)

TARGET = (0.01, 1e-4)  # mm, rad
WRONG = (1.0, 0.01)  # mm, rad: an answer further off than either is wrong


def change(seed: int) -> ik_env.Perturbation:
    """The random geometric change of seed ``seed``."""
    rng = np.random.default_rng(seed)
    return ik_env.Perturbation(
        joint_offset=rng.normal(0.0, 0.01, 6),
        origin_translation=rng.normal(0.0, 0.002, (6, 3)),
        origin_rotation=rng.normal(0.0, 0.003, (6, 3)),
        tool_translation=[0.01, 0.0, 0.05],
    )


def make_env(arm: str, seed: int, position_noise: float = 0.0, orientation_noise: float = 0.0) -> gym.Env:
    """``ArmIK-v0`` on ``arm``'s reference box, its robot changed by ``change(seed)``; noise sd in m and rad."""
    env = gym.make(
        "ArmIK-v0",
        robot=arm,
        workspace="reference",
        position_noise=position_noise,
        orientation_noise=orientation_noise,
    )
    env.reset(seed=seed)
    env.unwrapped.robot.perturb(change(seed))
    return env


def measure(ik, env, n_queries: int, seed: int) -> dict[str, float]:
    """Errors on the true robot (noise-free) and how the self-check holds against them."""
    robot = env.unwrapped.robot
    queries = robot.true_pose(robot.workspace.sample(n_queries, np.random.default_rng(50_000 + seed)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SelfCheckWarning)
        try:
            answers, residual = ik.predict(queries.to_array(), return_residual=True)
        except TypeError:
            answers, residual = ik.predict(queries.to_array()), np.full(n_queries, np.nan)
    reached = robot.true_pose(answers)
    position = 1000.0 * np.linalg.norm(reached.position - queries.position, axis=1)
    orientation = ik_env.geodesic_angle(reached.rotation, queries.rotation)
    wrong = (position > WRONG[0]) | (orientation > WRONG[1])
    checked = np.isfinite(residual).any()
    return {
        "position_mm": float(position.mean()),
        "position_p95_mm": float(np.percentile(position, 95)),
        "position_max_mm": float(position.max()),
        "orientation_rad": float(orientation.mean()),
        "orientation_p95_rad": float(np.percentile(orientation, 95)),
        "orientation_max_rad": float(orientation.max()),
        "self_check_median_mm": float(1000.0 * np.nanmedian(residual)) if checked else None,
        "self_check_max_mm": float(1000.0 * np.nanmax(residual)) if checked else None,
        "silent_wrong": int(np.sum(wrong & (residual <= 1e-3))),
        "wrong": int(wrong.sum()),
    }
