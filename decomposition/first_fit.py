"""``DecomposedIK``'s first fit on a strategy's records, as a function that returns the fitted attributes.

The offset t of DeltaX (``decomposition.cross_point``), the wrist's check (``decomposition.wrist``),
the memory of records with Omega_0's exact labels (``Components.memory_of``), then the components:
all at once by the joint solve where Omega_0 and phi_0^-1 are linear in their parameters
(``decomposition.joint_solve``), else by the label solver (``decomposition._fitting``,
``decomposition.labels``). Nothing is assigned: ``DecomposedIK.fit_records`` sets every attribute
at once, so a fit that fails leaves the learner as it was.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition._component import is_incremental
from decomposition._fitting import Components
from decomposition.cross_point import cross_point_inputs, offset_from_records
from decomposition.joint_solve import JointLearning
from decomposition.payload import check_payload_records
from decomposition.records import Records
from decomposition.residual import check_nominal
from decomposition.residual_prior import check_prior
from decomposition.training_range import TrainingRange
from decomposition.wrist import check_wrist
from ik_env import ArmGeometry

__all__ = ["fit_decomposition"]


def fit_decomposition(
    params: Mapping[str, Any],
    records: Records,
    *,
    theta0: NDArray[np.float64],
    nu_ref: NDArray[np.float64],
    nominal: ArmGeometry,
) -> dict[str, Any]:
    """Every fitted attribute of a ``DecomposedIK`` fitted on ``records``, by name.

    Parameters
    ----------
    params : mapping
        The estimator's parameters (``get_params(deep=False)``).
    records : Records
        Validated, their held movements checked against theta0 and nu_ref.
    theta0, nu_ref : ndarray, shape (3,), rad
        The references the strategy's movements used.
    nominal : ArmGeometry
        The nominal description: the offset's source, and the nominal arm of ``residual``.

    Returns
    -------
    dict
        The components (``tau_`` ...), ``tool_offset_``, ``wrist_residual_``, ``solve_``,
        ``changes_``, ``consistency_``, ``theta0_``, ``nu_ref_``, ``nominal_geometry_``, ``memory_``,
        ``movements_``, ``payload_input_``, ``omega0_residual_``, ``omega0_events_`` and ``training_range_``.
    """
    residual, cross_point = params["residual"], params["cross_point"]
    if params["payload_input"]:
        check_payload_records(records, residual)
    prior = params.get("residual_prior")
    if prior is not None and not residual:
        raise ValueError(f"residual_prior={prior.name!r} needs residual=True: it is the arm the corrections start from")
    if residual:
        check_nominal(records, nominal)
        if prior is not None:
            check_prior(prior, nominal, theta0, params["orientation"])
            check_nominal(records, prior)
    offset = offset_from_records(records, cross_point, nominal)
    wrist_residual = check_wrist(records, nominal)
    components = Components.of(params, theta0, nominal)
    tau_input = cross_point_inputs(records.pose, offset, sensed=cross_point == "sensed")
    memory = components.memory_of(records, tau_input, nu_ref)
    joint = None
    if not residual:
        joint = JointLearning.of(params).fit(records, theta0=theta0, offset=offset)
    fitted = joint or components.fit(memory, rounds=params["max_rounds"], theta0=theta0)
    # A residual component's correction is refitted from memory: its nominal part is not incremental.
    incremental = not residual and all(map(is_incremental, components.prototypes.values()))
    return {
        "tool_offset_": offset,
        "wrist_residual_": wrist_residual,
        "solve_": None,
        "changes_": [],
        **fitted,
        "theta0_": theta0,
        "nu_ref_": nu_ref,
        "nominal_geometry_": nominal,
        "memory_": None if incremental or joint is not None else memory,
        "movements_": len(records),
        "payload_input_": bool(params["payload_input"]),
        "omega0_residual_": [],
        "omega0_events_": [],
        "training_range_": TrainingRange.of(records.joints, tau_input[records.tau]),
    }
