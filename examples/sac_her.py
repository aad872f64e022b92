"""SAC with hindsight experience replay on PumaIK-v0, answering IK queries through PolicyIK.

Run: ``python examples/sac_her.py [--steps N]`` (needs the ``rl`` extra: stable-baselines3 and
torch). Every env step is one counted movement. A HER model needs its env to load: pass ``env=``
to ``SAC.load``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import gymnasium as gym
from stable_baselines3 import SAC

import ik_env
from decomposition import evaluate
from learners import PolicyIK
from learners.rl import make_agent


def main(argv: list[str] | None = None) -> float:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    args = parser.parse_args(argv)
    gym.register_envs(ik_env)
    env = gym.make("PumaIK-v0", workspace="paper-nn")
    env.reset(seed=0)
    model = make_agent("sac-her", env, seed=0, hyperparams={"learning_starts": min(1000, args.steps // 2)})
    model.learn(total_timesteps=args.steps)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "sac_her"
        model.save(path)
        model = SAC.load(path, env=env)  # HER's replay buffer needs the env
    probe = gym.make("PumaIK-v0", workspace="paper-nn")  # builds query observations; never moves
    result = evaluate(PolicyIK(model, probe), probe, n_queries=100, random_state=1)
    print(f"SAC + HER after {args.steps} movements: {result}")
    env.close()
    probe.close()
    return result.position_mean


if __name__ == "__main__":
    main()
