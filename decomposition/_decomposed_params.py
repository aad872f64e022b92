"""``DecomposedIK``'s parameters as scikit-learn checks them: the cross-point sources and each one's constraints."""

from __future__ import annotations

from numbers import Integral, Real

from sklearn.utils._param_validation import Interval, StrOptions

from decomposition._base import MEMORY_CONSTRAINTS, REGRESSOR
from decomposition._fitting import COMPONENTS
from decomposition.self_check import FAILURE_POLICIES
from ik_env import ArmGeometry

CROSS_POINTS = ("estimated", "sensed", "nominal")

CONSTRAINTS: dict = {
    **dict.fromkeys(("estimator", *COMPONENTS), REGRESSOR),
    "cross_point": [StrOptions(set(CROSS_POINTS))],
    "theta0": [None, "array-like"],
    "nu_ref": [None, "array-like"],
    "nominal_geometry": [None, ArmGeometry],
    "residual": ["boolean"],
    "residual_prior": [None, ArmGeometry],
    "payload_input": ["boolean"],
    "learn_omega0": ["boolean", StrOptions({"auto"})],
    "omega0_tolerance": [Interval(Real, 1, None, closed="neither")],
    "max_rounds": [Interval(Integral, 1, None, closed="left")],
    "neighbours": [Interval(Integral, 1, None, closed="left")],
    **MEMORY_CONSTRAINTS,
    "change_threshold": [None, Interval(Real, 0, None, closed="neither")],
    "on_failure": [StrOptions(set(FAILURE_POLICIES))],
    "self_check_tolerance": [Interval(Real, 0, None, closed="neither")],
}
"""Parameter name -> the constraints ``_check_params`` validates it against."""
