"""``AdaptiveIK``'s compiled query with its whole model in one buffer, and the check of its poses.

numba's dispatcher unboxes every array of a nested tuple argument at each call: the 57 arrays and
numbers of ``AdaptiveIK``'s model (``learners._adaptive_fast.model_arrays`` and
``learners._calibrated_fast.search_arrays``) cost 15 us a call, a single query's whole budget.
:func:`pack` lays them out once per fit in one float64 buffer with an index of (offset, ndim,
shape) rows; :func:`adaptive_query` takes views of it in the same order (no copy) and runs
``learners._adaptive_kernels.fixed_point``, first checking the queries' rotation blocks as
``decomposition.validation.check_rotations`` does (:func:`proper_rotations`), so that a single
query skips that numpy check (20 us): a block not clearly within its tolerance is left for the
numpy check to judge.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from learners._adaptive_kernels import fixed_point
from learners._chain_kernels import ANSWERED, jit

__all__ = ["LEAVES", "adaptive_query", "pack", "proper_rotation", "proper_rotations"]

LEAVES = 57
"""The arrays and numbers of ``(*search_arrays, model_arrays, fixed)``, in :func:`adaptive_query`'s order."""

# A rotation block is accepted here only clearly inside decomposition.validation's tolerance: the
# determinant's rounding differs from numpy's LU, and the numpy check decides the blocks in between.
_STRICTER = 1.0 - 1e-6


def pack(parts: tuple[Any, ...]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Every array and number of the nested tuple ``parts``, depth first, in one buffer.

    Returns
    -------
    buffer : ndarray, shape (m,)
        The leaves' values as float64, each C-ordered (booleans as 0 and 1).
    index : ndarray of int, shape (leaves, 5)
        Per leaf its offset in ``buffer``, its number of dimensions (0 for a number) and its
        shape padded with ones to three.
    """
    values: list[NDArray[np.float64]] = []
    index: list[tuple[int, ...]] = []

    def add(leaf: Any) -> None:
        if isinstance(leaf, tuple):
            for part in leaf:
                add(part)
            return
        array = np.asarray(leaf, dtype=np.float64)
        if array.ndim > 3:
            raise ValueError(f"pack takes arrays of at most 3 dimensions, got shape {array.shape}")
        offset = sum(len(v) for v in values)
        index.append((offset, array.ndim, *array.shape, *(1,) * (3 - array.ndim)))
        values.append(array.ravel())

    add(parts)
    return np.concatenate(values), np.array(index, dtype=np.int64)


@jit
def _number(buffer, index, k):
    return buffer[index[k, 0]]


@jit
def _vector(buffer, index, k):
    start = index[k, 0]
    return buffer[start : start + index[k, 2]]


@jit
def _matrix(buffer, index, k):
    start, rows, columns = index[k, 0], index[k, 2], index[k, 3]
    return buffer[start : start + rows * columns].reshape((rows, columns))


@jit
def _cube(buffer, index, k):
    start, a, b, c = index[k, 0], index[k, 2], index[k, 3], index[k, 4]
    return buffer[start : start + a * b * c].reshape((a, b, c))


@jit
def _chain(buffer, index, k):
    """A chain's (base, links, theta offset, tool translation, tool rotation) from leaf k on."""
    return (
        _matrix(buffer, index, k),
        _cube(buffer, index, k + 1),
        _vector(buffer, index, k + 2),
        _vector(buffer, index, k + 3),
        _matrix(buffer, index, k + 4),
    )


@jit
def _unpack(buffer, index):
    """The search model, its settings, the corrected model and the fixed point's settings."""
    opw = (
        _vector(buffer, index, 0),
        _matrix(buffer, index, 1),
        _matrix(buffer, index, 2),
        _vector(buffer, index, 3),
        _vector(buffer, index, 4),
        _vector(buffer, index, 5),
    )
    training = (_vector(buffer, index, 16), _vector(buffer, index, 17))
    box = (_vector(buffer, index, 19), _vector(buffer, index, 20))
    model = (
        opw,
        _chain(buffer, index, 6),
        _chain(buffer, index, 11),
        training,
        _matrix(buffer, index, 18),
        box,
        _matrix(buffer, index, 21),
        _matrix(buffer, index, 22),
        int(_number(buffer, index, 23)),
        _number(buffer, index, 24),
        _vector(buffer, index, 25),
        _number(buffer, index, 26),
    )
    limits = (_vector(buffer, index, 28), _vector(buffer, index, 29), _vector(buffer, index, 30))
    settings = (
        _number(buffer, index, 27),
        *limits,
        int(_number(buffer, index, 31)),
        _number(buffer, index, 32),
        _number(buffer, index, 33),
        int(_number(buffer, index, 34)),
    )
    error = (
        _matrix(buffer, index, 40),
        _cube(buffer, index, 41),
        _vector(buffer, index, 42),
        _cube(buffer, index, 43),
        _matrix(buffer, index, 44),
        _matrix(buffer, index, 45),
        _vector(buffer, index, 46),
    )
    structure = (
        _number(buffer, index, 47) > 0.5,
        _vector(buffer, index, 48),
        _vector(buffer, index, 49),
        int(_number(buffer, index, 50)),
        _cube(buffer, index, 51),
    )
    correction = (int(_number(buffer, index, 52)), _matrix(buffer, index, 53))
    corrected = (_chain(buffer, index, 35), error, structure, correction, _vector(buffer, index, 54) > 0.5)
    return model, settings, corrected, (int(_number(buffer, index, 55)), _number(buffer, index, 56))


@jit
def proper_rotation(X, tolerance):
    """Whether the rotation block of pose X (12,) is clearly within ``tolerance`` of a rotation.

    ``decomposition.validation.check_rotations``'s measures: max |R^T R - I| and |det R - 1|.
    """
    accepted = tolerance * _STRICTER
    drift = 0.0
    for a in range(3):
        for b in range(3):
            total = X[3 + a] * X[3 + b] + X[6 + a] * X[6 + b] + X[9 + a] * X[9 + b]
            drift = max(drift, abs(total - (1.0 if a == b else 0.0)))
    determinant = (
        X[3] * (X[7] * X[11] - X[8] * X[10]) - X[4] * (X[6] * X[11] - X[8] * X[9]) + X[5] * (X[6] * X[10] - X[7] * X[9])
    )
    return drift <= accepted and abs(determinant - 1.0) <= accepted


@jit
def proper_rotations(X, tolerance):
    """Whether every pose of X (n, 12) is finite with a rotation block clearly within ``tolerance`` of one."""
    for n in range(X.shape[0]):
        for a in range(12):
            if not math.isfinite(X[n, a]):
                return False
        if not proper_rotation(X[n], tolerance):
            return False
    return True


@jit
def adaptive_query(buffer, index, tolerance, X, has_hint, hint, mass, joints, residual, status):
    """``learners._adaptive_kernels.fixed_point`` of poses X (n, 12) on the model packed by :func:`pack`.

    Returns -1, answering nothing, where a pose is not finite or its rotation block not clearly
    within ``tolerance`` of a rotation (:func:`proper_rotations`; ``inf`` for validated poses); else
    writes joints (n, 6) rad, residual (n,) m and status (n,) as ``fixed_point`` does and returns the
    number of rows handed back (status not ``ANSWERED``).
    """
    if not proper_rotations(X, tolerance):
        return -1
    model, settings, corrected, fixed = _unpack(buffer, index)
    fixed_point(corrected, model, settings, fixed, X, has_hint, hint, mass, joints, residual, status)
    handed = 0
    for n in range(X.shape[0]):
        handed += status[n] != ANSWERED
    return handed
