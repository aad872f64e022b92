"""Stable-baselines3 baselines: each agent trains briefly on the env; PolicyIK answers like a learner."""

import subprocess
import sys
import tempfile
import tomllib
from argparse import Namespace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import learners.rl
from decomposition import evaluate
from learners.policy import PolicyIK
from learners.rl import ALGORITHMS, hyperparameters, make_agent


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_each_agent_trains_and_answers_queries(algorithm, tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3's default logger makes its folder
    env = gym.make("PumaIK-v0", workspace="paper-nn")
    env.reset(seed=0)
    quick = {"n_steps": 64, "batch_size": 32} if algorithm == "ppo" else {"learning_starts": 50, "batch_size": 32}
    model = make_agent(algorithm, env, seed=0, hyperparams=quick)
    model.learn(total_timesteps=200)
    assert env.unwrapped.robot.movements >= 200  # every step is one counted movement
    assert list(tmp_path.glob("SB3-*")) == []  # training logged nowhere: no SB3-<date> folder left behind
    probe = gym.make("PumaIK-v0", workspace="paper-nn")
    ik = PolicyIK(model, probe)
    poses = probe.unwrapped.robot.true_pose(
        probe.unwrapped.robot.workspace.sample(7, np.random.default_rng(0))
    ).to_array()
    joints = ik.predict(poses)
    assert joints.shape == (7, 6) and np.all(np.isfinite(joints))
    assert probe.unwrapped.robot.movements == 0  # answering moves nothing
    assert np.isfinite(evaluate(ik, probe, n_queries=20, random_state=1).position_mean)
    env.close()
    probe.close()


def test_hyperparameters_are_plain_data_per_env_and_workspace():
    for algorithm in ALGORITHMS:
        settings = hyperparameters(algorithm, "PumaIK-v0", "paper-nn")
        assert all(isinstance(v, int | float | str | list) for v in settings.values())
    assert hyperparameters("sac", "PumaIKReach-v0", "full") == hyperparameters("sac", "NoSuchEnv", "x")  # defaults
    with pytest.raises(ValueError, match="algorithm must be one of"):
        hyperparameters("dqn")


def test_no_env_entry_restates_the_default():
    for path in sorted(Path(learners.rl.__file__).with_name("hyperparams").glob("*.toml")):
        with path.open("rb") as file:
            table = tomllib.load(file)
        default = table.pop("default")
        for env_id, workspaces in table.items():
            for workspace, entry in workspaces.items():
                restated = {k for k, v in entry.items() if default.get(k) == v}
                assert not restated, f"{path.name} [{env_id!r}.{workspace}] restates [default]: {restated}"


def test_the_rl_experiment_runs_every_algorithm_and_imports_no_torch():
    from comparison.experiments import rl

    agents = [s["procedure"] for s in rl.specs(Namespace(quick=True, seeds=1)) if "checkpoints" in s]
    assert agents == list(ALGORITHMS)
    code = "import sys, comparison.cli, learners.rl; sys.exit('torch' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def test_policy_ik_rejects_what_is_not_a_policy_or_env():
    env = gym.make("PumaIK-v0")
    with pytest.raises(TypeError, match="model must have predict"):
        PolicyIK(object(), env)
    with pytest.raises(TypeError, match="PumaIK env"):
        PolicyIK(make_agent("ppo", env, seed=0, hyperparams={"n_steps": 64}), gym.make("Pendulum-v1"))
    with pytest.raises(ValueError, match=r"desired_goals must be finite with shape \(n, 12\)"):
        env.unwrapped.goal_observations(np.zeros((3, 11)))
    env.close()
