"""The learners' scikit-learn contract: the common checks, parameter validation, pickling."""

import pickle
import re

import numpy as np
import pytest
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import make_pipeline
from sklearn.utils.estimator_checks import parametrize_with_checks

from learners import PSOM, InverseByForward, KinematicBasis, LocalPSOM

# The common checks fit on random data (or on iris, blobs, a few integer columns); a PSOM needs
# samples on a full regular product grid of X or y, which none of those data are, so its fit
# rejects them with a ValueError saying what it found. These are the checks that fit on such data;
# the main properties they guard are tested below on grid data (test_psom_contract_on_grid_data,
# test_fitted_learners_round_trip_through_pickle) and in test_psom.py.
_OFF_GRID = "the check's data lie on no regular product grid of X or y, and PSOM.fit rejects them"
_PSOM_FAILS = {
    name: _OFF_GRID
    for name in [
        "check_fit_score_takes_y",
        "check_estimators_overwrite_params",
        "check_dont_overwrite_parameters",
        "check_estimators_fit_returns_self",
        "check_readonly_memmap_input",
        "check_n_features_in_after_fitting",
        "check_positive_only_tag_during_fit",
        "check_estimators_dtypes",
        "check_dtype_object",
        "check_pipeline_consistency",
        "check_estimators_nan_inf",
        "check_estimators_pickle",
        "check_f_contiguous_array_estimator",
        "check_regressors_train",
        "check_regressor_data_not_an_array",
        "check_estimators_partial_fit_n_features",
        "check_regressor_multioutput",
        "check_regressors_no_decision_function",
        "check_supervised_y_2d",
        "check_regressors_int",
        "check_methods_sample_order_invariance",
        "check_methods_subset_invariance",
        "check_dict_unchanged",
        "check_fit_idempotent",
        "check_fit_check_is_fitted",
        "check_n_features_in",
        "check_fit2d_predict1d",
    ]
}
_PSOM_FAILS["check_fit2d_1feature"] = (
    "the check's one random column is unevenly spaced and its y no grid, so fit's error names the grid, "
    "not the single feature (a 1-D grid is fine)"
)
_PSOM_FAILS["check_non_transformer_estimators_n_iter"] = (
    "iris lies on no grid, so fit rejects it; and max_iter bounds the searches of predict, fit iterates "
    "nothing, so there is no n_iter_"
)
_NO_N_ITER = "max_iter bounds the Levenberg-Marquardt searches of predict; fit iterates nothing, so there is no n_iter_"


def _expected_failures(estimator):
    if isinstance(estimator, PSOM):
        return _PSOM_FAILS
    if isinstance(estimator, InverseByForward):
        return {"check_non_transformer_estimators_n_iter": _NO_N_ITER}
    return {}


@parametrize_with_checks(
    [PSOM(), LocalPSOM(), KinematicBasis(), InverseByForward()],
    expected_failed_checks=_expected_failures,
    xfail_strict=True,  # a listed check that passes fails the test: the reasons stay true
)
def test_sklearn_checks(estimator, check):
    check(estimator)


AXES = [np.linspace(-1.0, 1.0, 4), np.linspace(0.0, 2.0, 5)]
GRID = np.stack(np.meshgrid(*AXES, indexing="ij"), axis=-1).reshape(-1, 2)


def _planar_arm(y):
    return np.stack(
        [np.cos(y[:, 0]) + 0.5 * np.cos(y[:, 0] + y[:, 1]), np.sin(y[:, 0]) + 0.5 * np.sin(y[:, 0] + y[:, 1])], 1
    )


def _data(name):
    """Samples each learner accepts: a grid for the PSOMs, angles for the basis, an arm otherwise."""
    if name == "KinematicBasis":
        return GRID, None
    return _planar_arm(GRID), GRID  # y on the grid: an inverse PSOM, or InverseByForward's y


_BAD = [
    (PSOM, "grid", "rows"),
    (PSOM, "grid", None),
    (PSOM, "n_local", 1),
    (PSOM, "n_local", 2.5),
    (PSOM, "n_local", True),
    (PSOM, "max_iter", 0),
    (PSOM, "max_iter", 10.0),
    (PSOM, "max_iter", True),
    (PSOM, "tol", 0.0),
    (PSOM, "tol", -1e-3),
    (PSOM, "tol", "1e-3"),
    (PSOM, "n_restarts", -1),
    (PSOM, "n_restarts", 1.0),
    (PSOM, "n_restarts", True),
    (PSOM, "learning_rate", 0.0),
    (PSOM, "learning_rate", 1.5),
    (PSOM, "learning_rate", True),
    (LocalPSOM, "n_local", 1),
    (LocalPSOM, "n_local", False),
    (LocalPSOM, "max_iter", -3),
    (LocalPSOM, "tol", float("nan")),
    (LocalPSOM, "n_restarts", None),
    (LocalPSOM, "learning_rate", 2),
    (LocalPSOM, "grid", "X"),
    (InverseByForward, "forward_estimator", object()),
    (InverseByForward, "forward_estimator", "ridge"),
    (InverseByForward, "n_starts", 0),
    (InverseByForward, "n_starts", True),
    (InverseByForward, "n_starts", 2.0),
    (InverseByForward, "bounded", "yes"),
    (InverseByForward, "bounded", 1),
    (InverseByForward, "margin", -0.1),
    (InverseByForward, "margin", True),
    (InverseByForward, "max_iter", 0),
    (InverseByForward, "max_iter", False),
    (InverseByForward, "tol", 0),
    (KinematicBasis, "degree", 0),
    (KinematicBasis, "degree", 1.5),
    (KinematicBasis, "degree", True),
]


# Ids without memory addresses: every process (pytest-xdist's workers) must collect the same names.
_IDS = [f"{c.__name__}-{n}-{type(v).__name__ + '()' if type(v) is object else repr(v)}" for c, n, v in _BAD]


@pytest.mark.parametrize(("cls", "name", "value"), _BAD, ids=_IDS)
def test_a_bad_parameter_is_rejected_at_fit_naming_it_and_its_value(cls, name, value):
    X, y = _data(cls.__name__)
    estimator = cls(**{name: value})
    message = rf"The '{name}' parameter of {cls.__name__} must be .* Got {re.escape(repr(value))} instead"
    with pytest.raises(ValueError, match=message):
        estimator.fit(X, y)
    assert not hasattr(estimator, "n_features_in_")  # rejected before it looked at the data


@pytest.mark.parametrize(
    "estimator",
    [
        PSOM(n_local=None, n_restarts=0, learning_rate=1.0, max_iter=np.int64(1), tol=1e-3),
        LocalPSOM(n_local=np.int64(2), grid="output"),
        InverseByForward(make_pipeline(KinematicBasis(), LinearRegression()), n_starts=1, bounded=False, margin=0),
        InverseByForward(bounded=np.True_),
        KinematicBasis(degree=np.int64(2)),
    ],
    ids=repr,
)
def test_values_at_the_edges_of_the_ranges_are_accepted(estimator):
    X, y = _data(type(estimator).__name__)
    assert estimator.fit(X, y) is estimator


def test_psom_partial_fit_from_scratch_validates_the_parameters():
    with pytest.raises(ValueError, match="The 'learning_rate' parameter of PSOM"):
        PSOM(learning_rate=0).partial_fit(*_data("PSOM"))


@pytest.mark.parametrize(
    "make",
    [
        lambda: InverseByForward(),  # the basis pipeline's Jacobian
        lambda: InverseByForward(PSOM()),  # a forward PSOM's jacobian method
        lambda: PSOM(),  # an inverse search (grid on y)
        lambda: LocalPSOM(3),
    ],
    ids=["InverseByForward", "InverseByForward-PSOM", "PSOM", "LocalPSOM"],
)
def test_fitted_learners_round_trip_through_pickle(make, rng):
    X, y = _data("InverseByForward")
    fitted = make().fit(X, y)
    queries = _planar_arm(rng.uniform([-0.9, 0.1], [0.9, 1.9], size=(30, 2)))
    restored = pickle.loads(pickle.dumps(fitted))
    np.testing.assert_array_equal(restored.predict(queries), fitted.predict(queries))


@pytest.mark.parametrize("make", [PSOM, lambda: LocalPSOM(3)], ids=["PSOM", "LocalPSOM"])
@pytest.mark.parametrize("side", ["input", "output"])
def test_psom_contract_on_grid_data(make, side, rng):
    """What the common checks guard, on data a PSOM accepts: a forward map and an inverse one."""
    X, y = (GRID, _planar_arm(GRID)) if side == "input" else (_planar_arm(GRID), GRID)
    psom = make()
    assert psom.fit(X, y) is psom and psom.grid_on_ == side and psom.n_features_in_ == 2
    queries = X[rng.permutation(len(X))[:12]] + rng.normal(0, 0.01, size=(12, 2))
    predicted = psom.predict(queries)
    assert predicted.shape == (12, 2) and predicted.dtype == np.float64
    order = rng.permutation(12)
    np.testing.assert_array_equal(psom.predict(queries[order]), predicted[order])
    np.testing.assert_array_equal(make().fit(X, y).predict(queries), predicted)  # fit is idempotent
    with pytest.raises(ValueError, match="expecting 2 features"):
        psom.predict(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="NaN"):
        psom.predict(np.full((3, 2), np.nan))
