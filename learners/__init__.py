"""Learners that scikit-learn lacks: the PSOM and the local PSOM (Walter & Ritter).

Both are scikit-learn regressors and plug into ``decomposition.DecomposedIK`` and ``DirectIK``
with grid sampling::

    from decomposition import DecomposedIK, train
    from learners import LocalPSOM

    ik = DecomposedIK(LocalPSOM(n_local=4))
    train(ik, env, strategy="partially-overlapped", movements=1024, sampling="grid")
"""

from learners.psom import PSOM, LocalPSOM, grid_layout, lagrange_basis

__all__ = ["PSOM", "LocalPSOM", "grid_layout", "lagrange_basis"]
