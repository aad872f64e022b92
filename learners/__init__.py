"""Learners that scikit-learn lacks: the PSOM and the local PSOM (Walter & Ritter), the
kinematic basis and inversion through a forward model, and ``PolicyIK`` for RL policies.

All plug into ``decomposition.DecomposedIK`` and ``DirectIK``::

    from sklearn.linear_model import LinearRegression
    from sklearn.pipeline import make_pipeline
    from decomposition import DecomposedIK, train
    from learners import InverseByForward, KinematicBasis, LocalPSOM

    ik = DecomposedIK(LocalPSOM(n_local=4))
    train(ik, env, strategy="partially-overlapped", movements=1024, sampling="grid")

    basis = make_pipeline(KinematicBasis(), LinearRegression())
    exact = DecomposedIK(tau=InverseByForward(basis), phi0=InverseByForward(basis),
                         omega0=basis, phi0_inverse=basis, normalize=False)

The stable-baselines3 agents live in ``learners.rl`` (imported on demand: it needs torch).
"""

from importlib.metadata import version as _version

from learners.adaptive import AdaptiveIK
from learners.calibrated_decomposition import CalibratedDecomposition
from learners.calibration import PARAMETER_NAMES, CalibratedIK
from learners.compliance import compliance_columns
from learners.conditioned import ConditionedBasis
from learners.kinematic import InverseByForward, KinematicBasis, forward_jacobian
from learners.measurements import MeasurementLog, read_log, write_log
from learners.policy import PolicyIK
from learners.psom import PSOM, LocalPSOM, grid_layout, lagrange_basis
from learners.recommended import exact_decomposition, exact_direct, residual_decomposition
from learners.registration import ResidualGP, TrackerCalibration, export_calibration

__version__ = _version("puma-ik-decomposition")

__all__ = [
    "PARAMETER_NAMES",
    "PSOM",
    "AdaptiveIK",
    "CalibratedDecomposition",
    "CalibratedIK",
    "ConditionedBasis",
    "InverseByForward",
    "KinematicBasis",
    "LocalPSOM",
    "MeasurementLog",
    "PolicyIK",
    "ResidualGP",
    "TrackerCalibration",
    "compliance_columns",
    "exact_decomposition",
    "exact_direct",
    "export_calibration",
    "forward_jacobian",
    "grid_layout",
    "lagrange_basis",
    "read_log",
    "residual_decomposition",
    "write_log",
]
