"""Stable-baselines3 agents on the PumaIK envs: SAC, TD3, PPO and SAC with HER.

Hyperparameters are plain data in ``learners/hyperparams/<algorithm>.toml``, keyed by env id
and workspace, each file saying why. Every env step is one movement of the robot, counted like
the supervised learners' movements. stable-baselines3 (and torch) are imported when an agent is
made, so importing this module, as the ``rl`` experiment does for `ALGORITHMS`, stays cheap.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ALGORITHMS", "hyperparameters", "make_agent"]

ALGORITHMS = ("sac", "td3", "ppo", "sac-her")
_FOLDER = Path(__file__).parent / "hyperparams"


def hyperparameters(algorithm: str, env_id: str = "PumaIK-v0", workspace: str = "paper-nn") -> dict[str, Any]:
    """The settings for ``algorithm`` on ``env_id`` and ``workspace``.

    Parameters
    ----------
    algorithm : {"sac", "td3", "ppo", "sac-her"}
    env_id : str
    workspace : str

    Returns
    -------
    dict
        The file's ``[default]`` table, updated with its ``["env_id".workspace]`` table if any.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {list(ALGORITHMS)}, got {algorithm!r}")
    with (_FOLDER / f"{algorithm.replace('-', '_')}.toml").open("rb") as file:
        table = tomllib.load(file)
    return {**table.get("default", {}), **table.get(env_id, {}).get(workspace, {})}


def make_agent(algorithm: str, env: Any, *, seed: int, hyperparams: dict[str, Any] | None = None) -> Any:
    """A fresh stable-baselines3 model for ``env`` (a ``gym.make``'d PumaIK env).

    Parameters
    ----------
    algorithm : {"sac", "td3", "ppo", "sac-her"}
    env : gymnasium.Env
    seed : int
    hyperparams : dict, optional
        Overrides of the file's values.
    """
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.her.her_replay_buffer import HerReplayBuffer

    spec = getattr(env, "spec", None)
    settings = hyperparameters(algorithm, spec.id if spec else "PumaIK-v0", env.unwrapped.robot.workspace.name)
    settings.update(hyperparams or {})
    kwargs: dict[str, Any] = {"policy_kwargs": {"net_arch": list(settings.pop("net_arch", [256, 256]))}}
    sigma = settings.pop("action_noise_sigma", None)
    if sigma is not None:
        kwargs["action_noise"] = NormalActionNoise(np.zeros(6), np.full(6, float(sigma)))
    if algorithm == "sac-her":
        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {
            "n_sampled_goal": settings.pop("n_sampled_goal"),
            "goal_selection_strategy": settings.pop("goal_selection_strategy"),
        }
    # One thread a run: runs go in parallel processes, and small networks gain nothing from more.
    torch.set_num_threads(1)
    cls = {"sac": sb3.SAC, "sac-her": sb3.SAC, "td3": sb3.TD3, "ppo": sb3.PPO}[algorithm]
    model = cls("MultiInputPolicy", env, seed=seed, device="cpu", verbose=0, **settings, **kwargs)
    # A logger that writes nowhere: left to itself, every learn() makes an empty SB3-<date> folder in
    # the temporary directory (stable_baselines3.common.logger.configure), thousands over a study.
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model
