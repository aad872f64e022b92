"""The examples/ scripts run, with reduced budgets, and show what they say they show."""

import importlib.util
import pathlib

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def _example(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_is_tested_here():
    tested = {"plug_in_regressor", "perturb_and_recover", "sac_her", "wrap_real_arm", "tune_with_gridsearch"}
    assert {path.stem for path in EXAMPLES.glob("*.py")} == tested


def test_plug_in_regressor_decomposed_beats_standard():
    results = _example("plug_in_regressor").main(["--movements", "300"])
    for label in ("mean of 2 neighbours", "extra trees"):
        assert results[f"{label}, decomposed"] < results[f"{label}, standard"]


def test_perturb_and_recover_relearns_after_the_change():
    curve = _example("perturb_and_recover").main(["--before", "300", "--after", "600", "--every", "150"])
    at_change = next(position for movements, position, _ in curve if movements >= 300)
    assert curve[-1][1] < at_change  # position error falls again after the robot changed


def test_wrap_real_arm_trains_any_learner_on_the_protocol():
    assert _example("wrap_real_arm").main(["--movements", "300"]) < 40.0  # mm


def test_tune_with_gridsearch_tunes_every_component():
    best = _example("tune_with_gridsearch").main(["--movements", "600"])
    assert set(best) == {"estimator__n_neighbors", "tau__n_neighbors", "tau__weights"}


def test_sac_her_trains_saves_loads_and_answers():
    pytest.importorskip("stable_baselines3", reason="the rl extra is not installed")
    assert _example("sac_her").main(["--steps", "128"]) > 0.0  # answered and measured (mm)
