"""The PSOM's grid: samples laid out on a regular product grid, the Lagrange basis over it, sub-grid windows.

The map of :class:`learners.PSOM` is w(s) = sum_a H(a, s) w_a with H(a, s) = prod_mu
l_{a_mu}(s_mu), l_i the Lagrange polynomial through the grid points of axis mu; this module
holds that arithmetic, :mod:`learners.psom` the estimators, their fitting and their searches.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

__all__ = ["contract", "grid_layout", "lagrange_basis", "window_starts"]

# Largest (max step - min step) / mean step of a grid axis: np.linspace grids in float64 are
# even to rounding (~1e-15), while data that merely has a product count of distinct values
# (random samples of one output, say) is uneven by order one.
_SPACING_SPREAD = 1e-6


def grid_layout(A: NDArray[np.float64]) -> tuple[list[NDArray[np.float64]], NDArray[np.intp]] | str:
    """The regular product grid the rows of ``A`` (n, m) lie on, or a description of why not.

    A regular grid has at least two distinct values per column, each column's distinct values
    evenly spaced (the spread of the steps, (max - min) / mean, below 1e-6, as for
    ``np.linspace`` in float64), and one row per point of the product of the columns' values.

    Parameters
    ----------
    A : ndarray, shape (n, m)
        The samples of the grid variable (joint angles in rad, for the PSOMs here).

    Returns
    -------
    (axes, order) : list of m sorted value arrays, and the row order that lays the rows out
        in C order over the grid; or a ``str`` saying what was found instead.
    """
    n, m = A.shape
    axes = [np.unique(A[:, j]) for j in range(m)]
    counts = [len(axis) for axis in axes]
    product = int(np.prod(counts, dtype=np.float64))
    if product != n or min(counts) < 2:
        return f"{counts} distinct values per column (product {product}) for {n} sample{'s' if n != 1 else ''}"
    uneven = []
    for j, axis in enumerate(axes):
        steps = np.diff(axis)
        if (steps.max() - steps.min()) / steps.mean() > _SPACING_SPREAD:
            uneven.append(f"column {j} steps from {steps.min():.3g} to {steps.max():.3g}")
    if uneven:
        return f"{counts} distinct values per column, not evenly spaced: {', '.join(uneven)}"
    index = np.stack([np.searchsorted(axis, A[:, j]) for j, axis in enumerate(axes)], axis=1)
    flat = np.ravel_multi_index(index.T, counts)
    if len(np.unique(flat)) != n:
        return f"{counts} distinct values per column but some grid points repeated and others missing"
    return axes, np.argsort(flat)


def lagrange_basis(
    points: NDArray[np.float64], s: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lagrange polynomials through ``points`` and their derivatives, at ``s``.

    Parameters
    ----------
    points : ndarray, shape (B, k)
        Each query's k distinct grid points of one axis.
    s : ndarray, shape (B,)

    Returns
    -------
    values, derivatives : ndarray, shape (B, k)
        l_i(s) and l_i'(s). Each 1-D factor is differentiated directly (a sum of products), so
        the derivative stays finite at the grid points.
    """
    k = points.shape[1]
    others, kept = _lagrange_indices(k)
    factors = (s - points.T)[others]  # (k - 1, k, B): s - c_j for the j != i of each l_i
    denominator = np.prod(points.T - points.T[others], axis=0)  # (k, B): prod of c_i - c_j
    values = np.prod(factors, axis=0) / denominator
    # l_i' = sum over j != i of the product of l_i's other factors: one term per dropped factor.
    derivatives = np.zeros_like(values)
    for rows in kept:
        derivatives += np.prod(factors[rows], axis=0) / denominator
    return values.T, derivatives.T


@functools.cache
def _lagrange_indices(k: int) -> tuple[NDArray[np.intp], list[NDArray[np.intp]]]:
    """For k points: others[:, i], the indices j != i ascending (so that each product over the
    leading axis is k - 1 whole-batch multiplications), and for each factor dropped, the rows kept."""
    others = np.nonzero(~np.eye(k, dtype=bool))[1].reshape(k, k - 1).T
    return others, [np.delete(np.arange(k - 1), drop) for drop in range(k - 1)]


def contract(nodes: NDArray[np.float64], factors: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """The sum over a sub-grid of its nodes times the product of one basis factor per axis.

    Parameters
    ----------
    nodes : ndarray, shape (B, k_1, ..., k_m, d)
        Each query's sub-grid of node vectors.
    factors : list of m ndarray, shape (B, k_mu)
        Per axis, the Lagrange polynomials (or their derivatives) at each query.

    Returns
    -------
    ndarray, shape (B, d)
        w(s), or a column of dw/ds when one factor is a derivative.
    """
    out = nodes
    for factor in factors:
        out = np.einsum("bk...,bk->b...", out, factor)
    return out


def window_starts(axes: list[NDArray[np.float64]], window: list[int], s: NDArray[np.float64]) -> NDArray[np.intp]:
    """First grid index of each query's sub-grid, ``window[mu]`` points on each axis.

    Odd windows are centred on the nearest node i*: clamp(i* - k // 2, 0, n - k). Even ones
    put s in their central interval: with s between nodes j and j + 1, clamp(j - k/2 + 1, 0,
    n - k), which is the same window as the odd rule's when i* = j + 1 and the window shifted
    by one otherwise.

    Parameters
    ----------
    axes : list of m ndarray
        The grid values of each axis, sorted (the grid variable's units: rad for joint angles).
    window : list of m int
        Points per axis of the sub-grid, each at most its axis's length.
    s : ndarray, shape (B, m)
        Grid coordinates of the queries.

    Returns
    -------
    ndarray of int, shape (B, m)
    """
    starts = np.empty(s.shape, dtype=int)
    for mu, (axis, k) in enumerate(zip(axes, window, strict=True)):
        n = len(axis)
        if k % 2:
            nearest = np.abs(axis[None, :] - s[:, [mu]]).argmin(axis=1)
            starts[:, mu] = np.clip(nearest - k // 2, 0, n - k)
        else:
            j = np.clip(np.searchsorted(axis, s[:, mu], side="right") - 1, 0, n - 2)
            starts[:, mu] = np.clip(j - k // 2 + 1, 0, n - k)
    return starts
