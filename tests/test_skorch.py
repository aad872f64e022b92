"""Torch regressors through skorch: the float32 recipe of docs/decomposition.md fits every
component, and without it torch refuses the decomposition's float64 inputs."""

from functools import partial

import numpy as np
import pytest
from sklearn.dummy import DummyRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from decomposition import DecomposedIK, evaluate, train
from ik_env import PumaIKEnv

torch = pytest.importorskip("torch", reason="torch is not installed (the rl extra)")
skorch = pytest.importorskip("skorch", reason="skorch is not installed (pip install skorch)")

to_float32 = partial(np.asarray, dtype=np.float32)
# Networks this small gain nothing from torch's threads, which contend with the other tests for the cores.
torch.set_num_threads(1)


class MLP(torch.nn.Module):
    def __init__(self, n_in=3, n_out=3, hidden=64):
        super().__init__()
        self.layers = torch.nn.Sequential(
            torch.nn.Linear(n_in, hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, n_out)
        )

    def forward(self, X):
        return self.layers(X)


def _net(n_in, n_out):
    return skorch.NeuralNetRegressor(
        MLP,
        module__n_in=n_in,
        module__n_out=n_out,
        optimizer=torch.optim.Adam,
        lr=0.01,
        max_epochs=150,
        batch_size=64,
        train_split=None,
        verbose=0,
    )


def float32_net(n_in, n_out):
    """The recipe: the inputs to float32 on the way in (skorch's module weights are float32)."""
    return make_pipeline(FunctionTransformer(to_float32), _net(n_in, n_out))


def _learner(make):
    # tau: X* (3) -> theta (3); Omega_0: theta (3) -> rotation (9); phi_0: five elements -> nu (3);
    # phi_0^-1: nu (3) -> rotation (9).
    return DecomposedIK(make(3, 3), omega0=make(3, 9), phi0=make(5, 3), phi0_inverse=make(3, 9))


def test_the_float32_recipe_fits_every_component_and_learns():
    torch.manual_seed(0)
    env = PumaIKEnv("paper-nn")
    env.reset(seed=0)
    ik = train(_learner(float32_net), env, strategy="partially-overlapped", movements=300, random_state=0)
    result = evaluate(ik, env, n_queries=100, random_state=1)
    queries = env.robot.true_pose(env.robot.workspace.sample(5, np.random.default_rng(2))).to_array()
    assert ik.predict(queries).dtype == np.float64  # the answers come back in the decomposition's float64
    env.reset(seed=0)
    mean = train(DecomposedIK(DummyRegressor()), env, strategy="partially-overlapped", movements=300, random_state=0)
    baseline = evaluate(mean, env, n_queries=100, random_state=1)
    env.close()
    assert np.isfinite(result.position_mean) and result.position_mean < 0.5 * baseline.position_mean, (
        result.position_mean,
        baseline.position_mean,
    )


def test_without_the_recipe_torch_refuses_the_float64_inputs():
    torch.manual_seed(0)
    env = PumaIKEnv("paper-nn")
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match=r"same dtype, but got Double and Float"):
        train(_learner(_net), env, strategy="partially-overlapped", movements=50, random_state=0)
    env.close()
