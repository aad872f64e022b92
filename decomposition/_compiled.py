"""``DecomposedIK.predict`` by the compiled kernels (``decomposition._kernels``) where they apply.

They apply to a fitted decomposition whose tau and phi_0 offer their search as arrays
(``compiled_search()``: ``learners.InverseByForward`` over a linear map of the kinematic basis)
and whose Omega_0 and phi_0^-1 are such maps (a ``Pipeline`` of a basis whose ``transform`` is
``ik_env.trig_basis`` and a ``LinearRegression`` or ``Ridge``): the exact set-up
(``learners.exact_decomposition``, and ``residual_decomposition`` whose Omega_0 and phi_0^-1 fold the
nominal arm into such maps); and to one whose tau, Omega_0 and phi_0 are 1-nearest-neighbour
tables, standardised or not (``DecomposedIK()``: ``decomposition._nearest_kernels``). Any other
decomposition answers by its numpy path, and so
does every row the kernels hand back: a query outside the training data, one whose search would
need a further start, one whose self-check sends it to the other branches. Answers agree with the
numpy path's to rounding (``tests/test_compiled.py``).

Inputs are refused by the numpy path's own checks: a query the kernels find in any way doubtful
(not a finite float64 (n, 12) array, a hint that ``check_hint`` refuses, a rotation block not
clearly proper) is given whole to the numpy path, which raises or answers it.

The compiled path is on when numba imports and the environment does not set
``PUMA_IK_COMPILED=0``; :data:`ENABLED` switches it in a running process.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.linear_model import LinearRegression, Ridge
from sklearn.pipeline import Pipeline

from decomposition._base import split_poses
from decomposition._branch_search import searched_again, warm
from decomposition._fast import Kernels, _Affine, _Nearest, _Pipeline, _Standardised, kernel
from decomposition.branches import answer, box_starts
from decomposition.residual import Residual
from decomposition.self_check import ORIENTATION_LENGTH, TOLERANCE
from decomposition.validation import ROTATION_TOLERANCE, check_hint, validated_rows
from ik_env import trig_basis

__all__ = ["ENABLED", "compiled_answer", "compiled_solvers", "kernels", "numpy_answer"]

Clip = Callable[[NDArray[np.float64], NDArray[np.bool_], slice], NDArray[np.float64]]

ENABLED = os.environ.get("PUMA_IK_COMPILED", "1") != "0"
"""Whether ``DecomposedIK.predict`` may use the compiled kernels (numba must import too)."""

# Three arm configurations at which a basis step must equal ik_env.trig_basis bit for bit.
# The nearest-neighbour kernels search by brute force: beyond a few rows, cKDTree's batched queries
# (the numpy path) cost less (a 200-pose batch on 4000 samples: 62 us a query against 12).
_NEAREST_ROWS = 8
_PROBE = np.array([[0.3, -1.1, 2.0], [-2.5, 0.7, -0.2], [1.9, 2.8, -3.0]])
_loaded: list[Any] = []  # the operation's module (or None without numba), the nearest-neighbour operation
_NO_HINT = np.zeros((1, 6))  # the operation reads a hint only with has_hint: one row stands for all


def kernels() -> ModuleType | None:
    """``decomposition._kernels`` once numba compiled it (imported on first use), or None without numba.

    Returns
    -------
    module or None
    """
    if not _loaded:
        from decomposition import _kernels
        from decomposition._nearest_kernels import nearest_operation

        # The nearest-neighbour operation is kept too, so that a query runs no import statement (1 us).
        _loaded.extend([_kernels if _kernels.AVAILABLE else None, nearest_operation])
    return _loaded[0]


def _linear_map(component: Any, read: list) -> tuple[NDArray, NDArray, int] | None:
    """(coef, intercept, degree) of a basis pipeline over three joints answering 9 elements, else None."""
    if type(component) is not Pipeline or len(component.steps) != 2:
        return None
    basis, linear = component.steps[0][1], component.steps[1][1]
    degree = getattr(basis, "degree", None)
    if (
        type(linear) not in (LinearRegression, Ridge)
        or isinstance(degree, bool)
        or not isinstance(degree, int)
        or getattr(basis, "n_features_in_", None) != 3
        or not callable(getattr(basis, "transform", None))
    ):
        return None
    try:
        same = np.array_equal(np.asarray(basis.transform(_PROBE)), trig_basis(_PROBE, degree))
    except (TypeError, ValueError):
        return None
    coef, intercept = np.atleast_2d(linear.coef_), np.atleast_1d(linear.intercept_)
    if (
        not same
        or coef.dtype != np.float64
        or intercept.dtype != np.float64
        or coef.shape != (9, (2 * degree + 1) ** 3)
    ):
        return None
    read += [(component, "steps", component.steps), (basis, "degree", degree)]
    read += [(linear, "coef_", linear.coef_), (linear, "intercept_", linear.intercept_)]
    return coef, intercept, degree


def _folded(component: Any, read: list) -> Any:
    """A ``decomposition.Residual``'s folded linear model (the nominal arm in its coefficients), which answers
    for it where it has one (``residual=True``); any other component itself."""
    folded = getattr(component, "folded_", None) if type(component) is Residual else None
    if folded is None:
        return component
    read.append((component, "folded_", folded))
    return folded


def _search_model(component: Any, width: int, read: list) -> tuple | None:
    describe = getattr(component, "compiled_search", None)
    spec = describe() if callable(describe) else None
    if spec is None or spec["coef"].shape[0] != width or spec["coef"].dtype != np.float64:
        return None
    read += spec["read"]
    limits = spec["limits"]
    return (
        spec["coef"],
        spec["intercept"],
        spec["low"],
        spec["high"],
        np.zeros((3, 2)) if limits is None else limits,
        spec["inputs"],
        spec["starts"],
        spec["degree"],
        limits is not None,
        spec["enough"],
        spec["max_iter"],
        spec["tol"],
        spec["n_starts"],
        spec["apart"],
    )


def _nearest_model(component: Any, width: int, read: list) -> tuple | None:
    """The arrays of a 1-nearest-neighbour component (standardised or not) as ``decomposition._fast`` evaluates it."""
    evaluator, sources = kernel(component)
    out_mean, out_scale = np.zeros(width), np.ones(width)
    if type(evaluator) is _Standardised:
        out_mean, out_scale, evaluator = evaluator.mean, evaluator.scale, evaluator.inner
    transforms = []
    if type(evaluator) is _Pipeline:
        transforms, evaluator = evaluator.transforms, evaluator.last
    if type(evaluator) is not _Nearest or len(transforms) > 1 or any(type(t) is not _Affine for t in transforms):
        return None
    inputs, outputs = np.ascontiguousarray(evaluator.tree.data), np.ascontiguousarray(evaluator.outputs)
    in_mean, in_scale = (transforms[0].mean, transforms[0].scale) if transforms else (0.0, 1.0)
    in_mean, in_scale = np.broadcast_to(in_mean, inputs.shape[1]), np.broadcast_to(in_scale, inputs.shape[1])
    arrays = (inputs, outputs, in_mean, in_scale, out_mean, out_scale)
    if outputs.shape[1] != width or any(np.asarray(a).dtype != np.float64 for a in arrays):
        return None
    read += sources
    order = np.argsort(inputs[:, 0], kind="stable")  # the kernel's search walks out from the query along column 0
    first = np.ascontiguousarray(inputs[order, 0], dtype=np.float64)
    return (*(np.ascontiguousarray(a, dtype=np.float64) for a in arrays), first, order.astype(np.int64))


def _build(ik: Any) -> tuple[tuple | None, list]:
    """The kernels' arguments for a fitted ``DecomposedIK`` (None where they do not apply) and what they read.

    ``("exact", (frame, tau, omega0, phi0, phi0_inverse))`` for ``decomposition._kernels.operation``,
    ``("nearest", (frame, tau, omega0, phi0))`` for ``decomposition._nearest_kernels.nearest_operation``.
    """
    names = ("tau_", "omega0_", "phi0_", "phi0_inverse_", "tool_offset_", "training_range_", "orientation", "residual")
    read = [(ik, name, getattr(ik, name)) for name in names]
    if ik.orientation not in ("five", "matrix"):
        return None, read
    features = 5 if ik.orientation == "five" else 9
    training = ik.training_range_
    frame = (
        np.asarray(ik.tool_offset_, dtype=np.float64),
        training._landmarks,
        float(training.limit),
        ik.orientation == "five",
        ROTATION_TOLERANCE,
        TOLERANCE,
        ORIENTATION_LENGTH,
    )
    tau = _search_model(ik.tau_, 3, read)
    phi0 = _search_model(ik.phi0_, features, read)
    omega0, phi0_inverse = (
        _linear_map(_folded(ik.omega0_, read), read),
        _linear_map(_folded(ik.phi0_inverse_, read), read),
    )
    if tau is not None and phi0 is not None and omega0 is not None and phi0_inverse is not None:
        return ("exact", (frame, tau, omega0, phi0, phi0_inverse)), read
    nearest = [_nearest_model(getattr(ik, f"{name}_"), width, read) for name, width in (("tau", 3), ("omega0", 9))]
    nearest.append(_nearest_model(ik.phi0_, 3, read))
    if any(model is None for model in nearest):
        return None, read
    return ("nearest", (frame, *nearest)), read


def _sources(read: list) -> tuple:
    """What ``_models`` reads again at each query: (dicts, names) and the values, then (objects, names, defaults)
    and the values.

    A source that is an entry of its object's ``__dict__`` (or absent from it and from its class: ``None``) is
    read from that dict, by ``dict.get``; any other (a property, a slot) by ``getattr``. A missing attribute
    costs ``getattr`` an exception (1 us); a Python loop over the 30-50 sources cost 4 us of a 40 us answer.
    """
    unique = {(id(o), name): (o, name, value) for o, name, value in read}.values()  # each source once
    direct, other = [], []
    for o, name, value in unique:
        entries = getattr(o, "__dict__", None)
        absent = value is None and entries is not None and name not in entries and not hasattr(type(o), name)
        (direct if absent or (entries is not None and entries.get(name, o) is value) else other).append(
            (o, name, value)
        )
    dicts = tuple(vars(o) for o, _, _ in direct)
    columns = [tuple(column) for column in zip(*other, strict=True)] if other else [(), (), ()]
    return (
        (dicts, tuple(name for _, name, _ in direct)),
        tuple(value for _, _, value in direct),
        (columns[0], columns[1], (None,) * len(other)),
        columns[2],
    )


def _models(ik: Any, cache: Kernels) -> tuple | None:
    """``_build``'s arguments, kept on the estimator's ``cache`` (``decomposition._fast``) while their sources stand."""
    built = cache.compiled
    if built is not None:
        _, (dicts, direct, objects, other) = built
        try:
            # A tuple comparison is by identity first: an unchanged source costs no comparison of values, a
            # replaced array compares by value (ambiguous beyond one element).
            if tuple(map(dict.get, *dicts)) == direct and tuple(map(getattr, *objects)) == other:
                return built[0]
        except ValueError:  # a replaced array: rebuilt
            pass
    arguments, read = _build(ik)
    cache.compiled = (arguments, _sources(read))
    compiled = kernels()
    if arguments is not None and arguments[0] == "exact" and compiled is not None:
        warm(compiled, arguments[1])  # the first query handed back would load them
    return arguments


def numpy_answer(
    ik: Any, X: NDArray[np.float64], hint: NDArray[np.float64] | None, kept: Clip
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The numpy path of ``DecomposedIK.predict``: the operation (Fig. 7) with the second search.

    Parameters
    ----------
    ik : DecomposedIK
        Fitted.
    X : ndarray, shape (n, 12)
        Validated poses: position (m), then the rotation row-major.
    hint : ndarray, shape (n, 6), rad, or None
        Validated hints.
    kept : callable
        ``kept(joints, outside, columns)``: the estimator's answers for poses outside the training
        data (clipped to its box, or left to the nominal arm's correction).

    Returns
    -------
    joints : ndarray, shape (n, 6), rad
    residual : ndarray, shape (n,), m
        ``decomposition.branches.answer``'s.
    """
    position, rotation = split_poses(X)
    outside = ik.training_range_.outside(position - rotation @ ik.tool_offset_)
    starts = box_starts(ik.joint_low_[:3], ik.joint_high_[:3])
    return answer(ik.fitted_decomposition(), position, rotation, hint, outside, kept, starts)


HINT_REACH = 0.1
"""rad: a hinted answer of the kernels farther than this from its hint (any joint) is the numpy path's."""


def compiled_answer(
    ik: Any, X: Any, q_hint: Any, cache: Kernels, kept: Clip
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Joints (n, 6) rad and self-checks (n,) m for poses X (n, 12) by the kernels, or None.

    Parameters
    ----------
    ik : DecomposedIK
    X : object
        The query as the user gave it.
    q_hint : object
        The hint as the user gave it.
    cache : Kernels
        The estimator's component kernels, which keep the compiled kernels' arguments too.
    kept : callable
        As for :func:`numpy_answer`, which answers the rows the kernels hand back.

    Returns
    -------
    tuple of ndarray or None
        None where the numpy path is to answer the whole query (and refuse it where it must).
    """
    if not ENABLED or not hasattr(ik, "tau_"):
        return None
    rows = validated_rows(ik, X, finite=False)  # the kernels refuse a value not finite (BAD_ROTATION)
    if rows is None:
        return None
    try:
        hint = check_hint(q_hint, len(rows), 6, ik.nominal_geometry_.joint_limits)
    except (TypeError, ValueError):  # refused by the numpy path, after its checks of X
        return None
    models = _models(ik, cache)
    compiled = kernels() if models is not None else None
    if compiled is None:
        return None
    kind, arguments = models
    if kind == "nearest" and len(rows) > _NEAREST_ROWS:
        return None
    rows, n = np.ascontiguousarray(rows), len(rows)
    joints, residual, status = np.empty((n, 6)), np.empty(n), np.empty(n, dtype=np.int8)
    hints = _NO_HINT if hint is None else np.ascontiguousarray(hint)
    if kind == "exact":
        missed = compiled.operation(rows, hint is not None, hints, *arguments, joints, residual, status)
    else:  # a nearest-neighbour table takes no hint
        missed = _loaded[1](rows, *arguments, joints, residual, status)
    if hint is None and not missed:  # every row answered: the checks below cost 6 us
        return joints, residual
    if (status == compiled.BAD_ROTATION).any():
        return None
    answered = status == compiled.ANSWERED
    if hint is not None:
        # A hint asks for the answer on its branch (``branches.answer`` solves from it): near a
        # singularity the kernels' search from the hint can settle on another branch, far from it.
        answered &= np.abs(joints - hints).max(axis=1) <= HINT_REACH
    back = np.flatnonzero(~answered)
    if len(back) and hint is None and kind == "exact":  # their numpy searches, by the kernels
        back = searched_again(ik, compiled, rows, back, arguments, joints, residual)
    if len(back):
        joints[back], residual[back] = numpy_answer(ik, rows[back], None if hint is None else hints[back], kept)
    return joints, residual


Solver = Callable[[NDArray[np.float64], NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]


def compiled_solvers(ik: Any, cache: Kernels) -> dict[str, Solver] | None:
    """``predict_all``'s compiled solves of tau's and phi_0's forward models, or None for the numpy path's.

    Parameters
    ----------
    ik : DecomposedIK
        Fitted.
    cache : Kernels
        The estimator's component kernels, which keep the compiled kernels' arguments too.

    Returns
    -------
    dict or None
        ``{"tau": solve, "phi0": solve}``, ``solve(targets (m, d), starts (m, 3))`` returning the
        solutions (m, 3) rad and their misfits (m,) (``decomposition._solution_kernels``); None where
        the kernels do not apply (no numba, or not the exact set-up's components).
    """
    if not ENABLED or not hasattr(ik, "tau_") or kernels() is None:
        return None
    models = _models(ik, cache)
    if models is None or models[0] != "exact":
        return None
    from decomposition._solution_kernels import solve_from  # compiled on first use, as the operation's

    def solver(model: tuple) -> Solver:
        coef, intercept, degree, max_iter, tol = model[0], model[1], model[7], model[10], model[11]

        def solve(targets: NDArray[np.float64], starts: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
            solutions, misfit = np.empty((len(targets), 3)), np.empty(len(targets))
            rows = np.ascontiguousarray(targets, dtype=np.float64)
            solve_from(
                rows,
                np.ascontiguousarray(starts, dtype=np.float64),
                coef,
                intercept,
                degree,
                max_iter,
                tol,
                solutions,
                misfit,
            )
            return solutions, misfit

        return solve

    _, (_, tau, _, phi0, _) = models
    return {"tau": solver(tau), "phi0": solver(phi0)}
