"""Compiled kernels of a 1-nearest-neighbour decomposition's operation (``DecomposedIK()``, the paper's).

Each component is a lookup of the stored sample nearest its (standardised) input, and the answer
has no self-check (tau has no forward model: the residual is NaN), so one query is four
nearest-neighbour searches by brute force and a projection onto SO(3): the numpy path's
``decomposition._fast`` kernels (``_Standardised``, ``_Affine``, ``_Nearest``) on scalars, without
their per-call dispatch. The nearest sample is the numpy path's (``cKDTree``) but for exact ties.
Rows outside the training data go back to the numpy path, as in ``decomposition._kernels``.
"""

from __future__ import annotations

import numpy as np

from decomposition._kernels import ANSWERED, BAD_ROTATION, FALL_BACK, _jit, orientation_features, pose_of, query_status
from ik_env.kernels import product3, project_to_so3


@_jit
def _nearest(model, x, out):
    """The stored output nearest x (d,) written to out (k,): ``model`` is (inputs (N, d) standardised,
    outputs (N, k) standardised, input mean (d,), input scale (d,), output mean (k,), output scale (k,),
    inputs' column 0 sorted (N,), the rows in that order (N,))."""
    inputs, outputs, in_mean, in_scale, out_mean, out_scale, first, order = model
    z = np.empty(inputs.shape[1])
    for j in range(len(z)):
        z[j] = (x[j] - in_mean[j]) / in_scale[j]
    # Rows in order of their distance from the query along column 0, until that distance alone exceeds the
    # best: a row beyond it is farther in full. The answer is the brute-force search's, the first row (lowest
    # index) at the smallest sum of squares, the same additions in the same order; on 2000 samples in 3
    # dimensions, a fraction of the rows is visited.
    best, index = np.inf, -1
    right = np.searchsorted(first, z[0])
    left = right - 1
    while left >= 0 or right < len(first):
        below = z[0] - first[left] if left >= 0 else np.inf
        above = first[right] - z[0] if right < len(first) else np.inf
        if below <= above:
            row, gap, left = order[left], below, left - 1
        else:
            row, gap, right = order[right], above, right + 1
        if gap * gap > best:
            break
        total = 0.0
        for j in range(len(z)):
            diff = inputs[row, j] - z[j]
            total += diff * diff
            if total > best:
                break
        if total < best or (total == best and row < index):
            best, index = total, row
    for k in range(outputs.shape[1]):
        out[k] = outputs[index, k] * out_scale[k] + out_mean[k]


@_jit
def nearest_operation(X, frame, tau, omega0, phi0, joints, residual, status):
    """The 1-NN decomposition's answer for each pose row X (n, 12): ``decomposition._kernels.operation``'s
    outputs and statuses, and how many rows were not answered; the residuals are NaN (no self-check without tau's
    forward model)."""
    t, landmarks, limit, five, rotation_tolerance = frame[0], frame[1], frame[2], frame[3], frame[4]
    cross, theta, nu, values = np.empty(3), np.empty(3), np.empty(3), np.empty(9)
    features, omega = np.empty(phi0[0].shape[1]), np.empty((3, 3))
    R, A, missed = np.empty((3, 3)), np.empty((3, 3)), 0
    for row in range(X.shape[0]):
        p, status[row], missed = X[row, :3], BAD_ROTATION, missed + 1
        if not pose_of(X, row, R):
            continue
        status[row] = query_status(R, p, t, landmarks, limit, rotation_tolerance, cross)
        if status[row] != ANSWERED:
            continue
        _nearest(tau, cross, theta)
        _nearest(omega0, theta, values)
        if not project_to_so3(values.reshape(3, 3), omega):
            status[row] = FALL_BACK
            continue
        missed -= 1
        product3(omega, R, False, A)
        orientation_features(A, five, features)
        _nearest(phi0, features, nu)
        joints[row, :3], joints[row, 3:] = theta, nu
        residual[row] = np.nan
    return missed
