"""``PolicyIK``: a trained stable-baselines3 policy answering IK queries like any other learner."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["PolicyIK"]


class PolicyIK:
    """IK answers from a goal-conditioned policy: the deterministic action for each query pose.

    Parameters
    ----------
    model : stable-baselines3 model (or anything with ``predict(obs, deterministic=True)``)
        Trained on a ``PumaIK`` env's dict observations.
    env : gymnasium.Env
        A ``PumaIK`` env with the workspace the policy was trained on; it builds the observations
        (the robot's current state, each query as the desired goal) and is never moved.

    Attributes
    ----------
    movements_ : int
        The movements the policy was trained with (``model.num_timesteps``), for reports.

    Notes
    -----
    Whatever the query, even one far outside the workspace, the answer lies in the box the policy
    was trained within: actions are clipped to [-1, 1], which maps onto the workspace box.
    A ``PolicyIK`` pickles with its model and env (a copy of the env connects a PyBullet client
    of its own, in the same state), and answers alike after loading.
    """

    def __init__(self, model: Any, env: Any) -> None:
        if not callable(getattr(model, "predict", None)):
            raise TypeError(f"model must have predict(observation, deterministic=...), got {type(model).__name__}")
        if not callable(getattr(env.unwrapped, "goal_observations", None)):
            raise TypeError(f"env must be a PumaIK env, got {type(env.unwrapped).__name__}")
        self.model = model
        self.env = env
        self.movements_: int = int(getattr(model, "num_timesteps", -1))

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Joints (n, 6) rad for query poses X (n, 12)."""
        env = self.env.unwrapped
        observations = env.goal_observations(X)
        actions, _ = self.model.predict(observations, deterministic=True)
        actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(len(observations["desired_goal"]), 6), -1, 1)
        return env.robot.workspace.to_joints(actions)
