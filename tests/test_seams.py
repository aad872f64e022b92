"""The seams between strategies, estimators and robots: public methods only, sklearn parts, any robot."""

import ast
import pathlib
import re

import numpy as np
import pytest
from oracles import NumpyPuma, PlainNearest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.neighbors import KNeighborsRegressor
from sklearn.svm import SVR
from sklearn.utils.validation import check_is_fitted

from decomposition import STRATEGIES, DecomposedIK, DirectIK, evaluate, train
from ik_env import PUMA560, PumaIKEnv, forward_kinematics, make_workspace

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_no_driver_reaches_into_an_estimator():
    """Strategies, train, evaluation and the experiments use the estimators' public methods only."""
    offending = []
    for folder in ("decomposition", "comparison"):
        for path in (ROOT / folder).rglob("*.py"):
            for number, line in enumerate(path.read_text().splitlines(), 1):
                if re.search(r"\bik\._|hasattr\(ik, [\"']_", line):
                    offending.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert offending == []


def test_decomposition_modules_and_the_calibration_stay_small():
    paths = [*(ROOT / "decomposition").glob("*.py"), ROOT / "learners" / "calibration.py"]
    sizes = {str(p.relative_to(ROOT)): len(p.read_text().splitlines()) for p in paths}
    assert max(sizes.values()) <= 400, sizes


@pytest.mark.parametrize("package", ["ik_env", "learners", "comparison"])
def test_the_other_core_modules_stay_small(package):
    sizes = {str(p.relative_to(ROOT)): len(p.read_text().splitlines()) for p in (ROOT / package).rglob("*.py")}
    assert {name: size for name, size in sizes.items() if size > 400} == {}


_PROJECT = ("ik_env", "decomposition", "learners", "comparison")


def _type_checking_imports(tree: ast.Module) -> list[str]:
    """The project modules imported under ``if TYPE_CHECKING:`` (an import circle kept out of sight)."""
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            for inner in ast.walk(node):
                module = inner.module if isinstance(inner, ast.ImportFrom) else None
                if isinstance(inner, ast.Import):
                    module = inner.names[0].name
                if module and module.split(".")[0] in _PROJECT:
                    names.append(module)
    return names


def test_no_module_is_a_mixin_of_a_concrete_class():
    """No ``self: SomeClass`` annotations and no TYPE_CHECKING imports of the project's modules (import circles)."""
    offending = []
    for folder in _PROJECT:
        for path in (ROOT / folder).rglob("*.py"):
            text = path.read_text()
            offending += [f"{path.name}: self-typed" for _ in re.finditer(r"(?<!lambda )\bself: [A-Z]", text)]
            offending += [f"{path.name}: TYPE_CHECKING import of {m}" for m in _type_checking_imports(ast.parse(text))]
    assert offending == []


def _private_imports(tree: ast.Module, package: str) -> list[str]:
    """Private modules or names of another project package that a module imports."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] in _PROJECT:
            if node.module.split(".")[0] == package:
                continue
            parts = node.module.split(".")[1:]
            names = [alias.name for alias in node.names]
            if any(part.startswith("_") for part in parts) or any(name.startswith("_") for name in names):
                found.append(f"{node.module}: {names}")
    return found


def test_no_package_imports_another_s_private_names():
    offending = []
    for package in _PROJECT:
        for path in (ROOT / package).rglob("*.py"):
            offending += [f"{path.name}: {i}" for i in _private_imports(ast.parse(path.read_text()), package)]
    assert offending == []
    found = _private_imports(ast.parse("from decomposition._base import x\n"), "learners")
    assert found == ["decomposition._base: ['x']"]


def test_the_mixin_check_finds_what_it_looks_for():
    tree = ast.parse(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    x = 1\n    from decomposition.decomposed import D\n"
    )
    assert _type_checking_imports(tree) == ["decomposition.decomposed"]
    assert _type_checking_imports(ast.parse("if TYPE_CHECKING:\n    import numpy\n")) == []


@pytest.fixture(scope="module")
def samples():
    workspace = make_workspace("paper-nn", PUMA560)
    q = workspace.sample(400, np.random.default_rng(0))
    return forward_kinematics(PUMA560, q).to_array(), q


@pytest.mark.parametrize("regressor", [KNeighborsRegressor(n_neighbors=2), PlainNearest()])
@pytest.mark.parametrize("normalize", [True, False])
def test_fitted_components_are_clonable_estimators_that_answer_on_their_inputs(samples, regressor, normalize):
    X, q = samples
    ik = DecomposedIK(regressor, normalize=normalize).fit(X, q)
    theta, nu = q[:, :3], q[:, 3:]
    for component, inputs, width in (
        (ik.tau_, X[:, :3] - X[:, 3:].reshape(-1, 3, 3) @ ik.tool_offset_, 3),
        (ik.omega0_, theta, 9),
        (ik.phi0_inverse_, nu, 9),
    ):
        assert component.predict(inputs).shape == (len(X), width)
        refitted = clone(component).fit(inputs, component.predict(inputs))
        assert refitted.predict(inputs[:5]).shape == (5, width)
    direct = DirectIK(regressor, normalize=normalize).fit(X, q)
    assert clone(direct.model_) is not direct.model_
    assert direct.model_.predict(np.hstack([X[:, :3], X[:, [5, 8, 9, 10, 11]]])).shape == (len(X), 6)


_BAD_PARAMETERS = [
    (cls, name, value)
    for cls in (DecomposedIK, DirectIK)
    for name, value in (
        ("memory", 0),
        ("memory", 2.5),
        ("memory", True),
        ("refit_every", 0.0),
        ("refit_every", float("inf")),
        ("refit_every", float("nan")),
        ("forget_radius", -0.1),
        ("forget_radius", float("inf")),
        ("normalize", "yes"),
        ("normalize", 1),
        ("orientation", "euler"),
        ("estimator", 3),
    )
] + [
    (DecomposedIK, name, value)
    for name, value in (
        ("max_rounds", 0),
        ("neighbours", 0),
        ("neighbours", True),
        ("learn_omega0", "no"),
        ("cross_point", "guessed"),
        ("nominal_geometry", "puma"),
        ("tau", object()),
        ("theta0", "centre"),
    )
]


@pytest.mark.parametrize(("cls", "name", "value"), _BAD_PARAMETERS)
def test_every_bad_parameter_is_a_value_error_naming_it_at_fit(samples, cls, name, value):
    X, q = samples
    ik = cls(**{name: value})  # stored as given
    with pytest.raises(ValueError, match=f"'?{name}'?"):
        ik.fit(X, q)


def test_a_single_output_regressor_is_rejected_with_the_fix(samples):
    X, q = samples
    with pytest.raises(
        ValueError, match=r"omega0: SVR predicts one output and this component has 9.*MultiOutputRegressor\(SVR"
    ):
        DecomposedIK(SVR(), cross_point="nominal").fit(X, q)
    with pytest.raises(ValueError, match=r"estimator: SVR predicts one output"):
        DirectIK(SVR()).fit(X, q)


class _Counting(KNeighborsRegressor):
    """A 1-NN that counts partial_fit calls (and so learns incrementally)."""

    calls = 0

    def partial_fit(self, X, y):
        type(self).calls += 1
        return self.fit(X, y)


def test_a_regressors_own_partial_fit_is_used_on_line(samples):
    X, q = samples
    _Counting.calls = 0
    ik = DecomposedIK(_Counting(n_neighbors=1)).fit(X[:300], q[:300])
    assert ik.memory_ is None  # incremental: no records kept
    ik.partial_fit(X[300:], q[300:])
    assert _Counting.calls == 4  # one update of each component
    assert ik.movements_ == 400
    _Counting.calls = 0
    direct = DirectIK(_Counting(n_neighbors=1)).fit(X[:300], q[:300]).partial_fit(X[300:], q[300:])
    assert _Counting.calls == 1 and direct.memory_ is None


def test_movements_tell_what_the_current_fit_used(samples):
    X, q = samples
    env = PumaIKEnv("paper-nn")
    env.reset(seed=0)
    ik = train(DecomposedIK(), env, strategy="partially-overlapped", movements=100, random_state=0)
    assert ik.movements_ == 100
    ik.fit(X[:70], q[:70])
    assert ik.movements_ == 70
    ik.partial_fit(X[70:90], q[70:90])
    assert ik.movements_ == 90
    env.close()


@pytest.mark.parametrize("cls", [DecomposedIK, DirectIK])
def test_a_new_regressor_set_between_on_line_updates_is_used_at_the_next_refit(samples, cls):
    X, q = samples
    ik = cls(KNeighborsRegressor(n_neighbors=1), refit_every=0.01).fit(X[:300], q[:300])
    ik.set_params(estimator=KNeighborsRegressor(n_neighbors=3))
    ik.partial_fit(X[300:], q[300:])
    fitted = ik.tau_ if cls is DecomposedIK else ik.model_
    assert fitted.regressor_[-1].n_neighbors == 3


class _Failing(KNeighborsRegressor):
    def fit(self, X, y):
        raise RuntimeError("out of memory")


def test_a_failed_fit_leaves_the_learner_as_it_was(samples):
    X, q = samples
    fresh = DecomposedIK(phi0=_Failing())
    with pytest.raises(RuntimeError, match="out of memory"):
        fresh.fit(X, q)
    with pytest.raises(NotFittedError):
        check_is_fitted(fresh)
    ik = DecomposedIK().fit(X[:200], q[:200])
    before = {name: getattr(ik, name) for name in ("tau_", "omega0_", "phi0_", "phi0_inverse_", "memory_")}
    ik.set_params(phi0=_Failing(), refit_every=0.01)
    with pytest.raises(RuntimeError, match="out of memory"):
        ik.partial_fit(X[200:], q[200:])
    assert all(getattr(ik, name) is value for name, value in before.items())
    assert len(ik.memory_) == 200 and ik.movements_ == 200


class _Flat(KNeighborsRegressor):
    """Returns (n,) for any number of outputs: a broken regressor."""

    def predict(self, X):
        return super().predict(X)[:, 0]


def test_a_component_answering_the_wrong_shape_is_named_at_fit(samples):
    X, q = samples
    for normalize in (False, True):  # standardised: the regressor inside the pipeline is asked
        with pytest.raises(ValueError, match=r"tau must predict shape \(1, 3\) for 1 input, got shape \(1,\)"):
            DecomposedIK(tau=_Flat(), normalize=normalize).fit(X, q)


@pytest.mark.parametrize("strategy", list(STRATEGIES))
def test_any_robot_trains_and_evaluates_like_the_simulated_one(strategy):
    robot, env = NumpyPuma(), PumaIKEnv("paper-nn")
    env.reset(seed=0)
    results = []
    for arm in (robot, env):
        ik = DirectIK() if strategy == "standard" else DecomposedIK()
        train(ik, arm, strategy=strategy, movements=300, random_state=0)
        results.append(evaluate(ik, arm, n_queries=100, random_state=1))
    assert robot.movements == env.robot.movements == 300
    # PyBullet carries float32 geometry (4e-8 m); the learned answers agree to far below that scale.
    np.testing.assert_allclose(results[0].position_mm, results[1].position_mm, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(results[0].orientation_rad, results[1].orientation_rad, rtol=1e-3, atol=1e-5)
    env.close()
