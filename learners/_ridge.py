"""Ridge regressions whose penalty is chosen by cross-validation, against leaving the terms out.

For ``learners.AdaptiveIK``'s layers: a layer that does not predict held-out samples better than
none is left out, so that few or noisy samples give the calibrated model and no overfitted
correction. Among several groups of terms (``grouped_free_ridge``) the penalties are those of the
simplest combination the cross-validation cannot tell from the best (``simplest_within_one_se``):
with the best one, 12 movements under 0.1 mm sensor noise kept some of the 24 periodic terms and
lost to calibration by up to 1.24x on held-out poses. ``free_ridge`` (one group: the
elasto-geometric set-up) keeps the best.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

__all__ = ["free_ridge", "grouped_free_ridge", "loo_ridge", "simplest_within_one_se"]

# Ridge penalties tried, relative to the largest squared singular value of the (unit-norm) columns.
_PENALTIES = np.logspace(-10, 0, 11)
# Folds of the grouped cross-validation of layer 2 (samples, not rows, are held out together).
_FOLDS = 5


def simplest_within_one_se(losses: NDArray, complexity: NDArray) -> int:
    """Index of the simplest candidate not worse than the best by more than one standard error.

    The one-standard-error rule (Hastie, Tibshirani & Friedman, *The Elements of Statistical
    Learning*, 2nd ed., sec. 7.10: the most parsimonious model whose cross-validated error is
    within one standard error of the best), with the standard error of each candidate's
    difference from the best over the held-out samples: every candidate is scored on the same
    samples, whose noise dominates each loss and cancels in the difference. (The plain standard
    error of the best's loss, measured on layer 2 with 0.1 mm sensor noise, shrank the compliance
    terms at 400 movements: 0.042 mm held out against 0.034 with the difference's.)

    Parameters
    ----------
    losses : ndarray, shape (candidates, samples)
        Each candidate's loss on each held-out sample (every sample held out once), at least 2 samples.
    complexity : ndarray, shape (candidates,)
        Each candidate's effective number of parameters; smaller is simpler.

    Returns
    -------
    int
        The chosen candidate; among equally simple ones, the one of smaller mean loss.
    """
    n = losses.shape[1]
    if n < 2:
        raise ValueError(f"losses must hold at least 2 held-out samples to have a standard error, got {n}")
    mean = losses.mean(axis=1)
    difference = losses - losses[int(np.argmin(mean))]
    spread = np.std(difference, axis=1, ddof=1) / np.sqrt(n)
    within = np.flatnonzero(difference.mean(axis=1) <= spread)
    return int(within[np.lexsort((mean[within], complexity[within]))[0]])


def _svd(M: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Thin SVD of M; LAPACK's slower QR-iteration driver where the divide-and-conquer one does not converge.

    The default driver (gesdd) failed on some 36-pose folds of the IRB 120 data with the periodic
    joint terms, whose columns are close to collinear there; gesvd converges on them.
    """
    if not np.all(np.isfinite(M)):
        raise ValueError("internal error: a ridge layer's design has non-finite entries")
    try:
        return np.linalg.svd(M, full_matrices=False)
    except np.linalg.LinAlgError:
        return scipy.linalg.svd(M, full_matrices=False, lapack_driver="gesvd")


def free_ridge(A: NDArray, F: NDArray, r: NDArray, groups: NDArray) -> NDArray[np.float64] | None:
    """Coefficients of F in ``r = A u + F w`` with u free and w ridge-penalised, the penalty chosen by CV.

    Grouped K-fold cross-validation (a sample's six rows held out together, fold = sample index
    mod K) compares every penalty of ``_PENALTIES`` and leaving F out; None when leaving it out
    predicts the held-out samples best: then the data do not support the terms.
    """
    n_groups = int(groups.max()) + 1
    folds = groups % min(_FOLDS, n_groups)
    errors = np.zeros(len(_PENALTIES) + 1)  # the last: F left out
    for fold in np.unique(folds):
        train, test = folds != fold, folds == fold
        Q, R = np.linalg.qr(A[train])
        PF = F[train] - Q @ (Q.T @ F[train])
        Pr = r[train] - Q @ (Q.T @ r[train])
        U, S, Vt = _svd(PF)
        Ur = U.T @ Pr
        scale = float(S[0]) ** 2 if len(S) and S[0] > 0 else 1.0
        candidates = [Vt.T @ (S / (S**2 + a * scale) * Ur) for a in _PENALTIES] + [np.zeros(F.shape[1])]
        for k, w in enumerate(candidates):
            u, *_ = np.linalg.lstsq(R, Q.T @ (r[train] - F[train] @ w), rcond=None)
            errors[k] += float(np.sum((r[test] - A[test] @ u - F[test] @ w) ** 2))
    best = int(np.argmin(errors))
    if best == len(_PENALTIES):
        return None
    Q, _ = np.linalg.qr(A)
    PF, Pr = F - Q @ (Q.T @ F), r - Q @ (Q.T @ r)
    U, S, Vt = _svd(PF)
    return Vt.T @ (S / (S**2 + _PENALTIES[best] * float(S[0]) ** 2) * (U.T @ Pr))


def _grouped_solve(
    G: NDArray, b: NDArray, blocks: list[slice], scales: list[float], combo: tuple[int, ...]
) -> NDArray[np.float64]:
    """Ridge coefficients from the normal equations, block k penalised by ``_PENALTIES[combo[k]]`` or left out."""
    w = np.zeros(len(b))
    active = [
        (block, _PENALTIES[k] * scale)
        for block, k, scale in zip(blocks, combo, scales, strict=True)
        if k < len(_PENALTIES)
    ]
    if not active:
        return w
    index = np.concatenate([np.arange(block.start, block.stop) for block, _ in active])
    penalty = np.concatenate([np.full(block.stop - block.start, a) for block, a in active])
    system = G[np.ix_(index, index)] + np.diag(penalty)
    try:
        w[index] = scipy.linalg.solve(system, b[index], assume_a="pos")
    except np.linalg.LinAlgError:  # the smallest penalty on near-collinear columns: not positive in floats
        w[index] = np.linalg.lstsq(system, b[index], rcond=None)[0]
    return w


def grouped_free_ridge(
    A: NDArray, F: NDArray, r: NDArray, groups: NDArray, blocks: list[slice]
) -> NDArray[np.float64] | None:
    """``free_ridge`` with a penalty of its own for each block of F's columns (or the block left out).

    The same grouped cross-validation, over every combination of the blocks' penalties
    (``_PENALTIES`` or out), and the same rule: the simplest combination (effective degrees of
    freedom) within one standard error of the best. One shared penalty lets a block the data
    support only weakly cost the fit of another. None when the rule leaves every block out.
    """
    n_groups = int(groups.max()) + 1
    folds = groups % min(_FOLDS, n_groups)
    combos = list(itertools.product(range(len(_PENALTIES) + 1), repeat=len(blocks)))
    losses = np.zeros((len(combos), n_groups))

    def normal(rows: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, list[float]]:
        Q, R = np.linalg.qr(A[rows])
        PF = F[rows] - Q @ (Q.T @ F[rows])
        Pr = r[rows] - Q @ (Q.T @ r[rows])
        G = PF.T @ PF
        scales = [max(float(np.linalg.eigvalsh(G[block, block])[-1]), 1e-300) for block in blocks]
        return Q, R, G, PF.T @ Pr, scales

    for fold in np.unique(folds):
        train, test = folds != fold, folds == fold
        Q, R, G, b, scales = normal(train)
        for k, combo in enumerate(combos):
            w = _grouped_solve(G, b, blocks, scales, combo)
            u, *_ = np.linalg.lstsq(R, Q.T @ (r[train] - F[train] @ w), rcond=None)
            residual = r[test] - A[test] @ u - F[test] @ w
            losses[k] += np.bincount(groups[test], weights=residual**2, minlength=n_groups)
    _, _, G, b, scales = normal(np.ones(len(r), dtype=bool))
    dof = np.array([_dof(G, blocks, scales, combo) for combo in combos])
    best = combos[simplest_within_one_se(losses, dof)]
    if all(k == len(_PENALTIES) for k in best):
        return None
    return _grouped_solve(G, b, blocks, scales, best)


def _dof(G: NDArray, blocks: list[slice], scales: list[float], combo: tuple[int, ...]) -> float:
    """Effective degrees of freedom ``tr((G_a + D)^-1 G_a)`` of a combination of the blocks' penalties."""
    active = [
        (block, _PENALTIES[k] * s) for block, k, s in zip(blocks, combo, scales, strict=True) if k < len(_PENALTIES)
    ]
    if not active:
        return 0.0
    index = np.concatenate([np.arange(block.start, block.stop) for block, _ in active])
    penalty = np.concatenate([np.full(block.stop - block.start, a) for block, a in active])
    eigen = scipy.linalg.eigh(G[np.ix_(index, index)], np.diag(penalty), eigvals_only=True)
    return float(np.sum(eigen / (1.0 + eigen)))


def loo_ridge(X: NDArray, y: NDArray) -> NDArray[np.float64]:
    """Ridge coefficients of y (n,) on X (n, p), the penalty chosen by leave-one-out error; 0 if none beats 0.

    The leave-one-out residuals of ridge come from one thin SVD (``e_i = (y_i - yhat_i) / (1 - H_ii)``);
    the zero model's are y itself.
    """
    U, S, Vt = _svd(X)
    Uy = U.T @ y
    scale = float(S[0]) ** 2
    best, best_error = None, float(np.mean(y**2))
    for a in _PENALTIES:
        shrink = S**2 / (S**2 + a * scale)
        fitted = U @ (shrink * Uy)
        leverage = np.einsum("ik,k,ik->i", U, shrink, U)
        error = float(np.mean(((y - fitted) / np.maximum(1.0 - leverage, 1e-12)) ** 2))
        if error < best_error:
            best, best_error = a, error
    if best is None:
        return np.zeros(X.shape[1])
    return Vt.T @ (S / (S**2 + best * scale) * Uy)
