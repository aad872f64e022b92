"""``DecomposedIK``'s on-line update on new records, as a function that returns the attributes it changes.

By the joint solve where the fit used it (``decomposition.joint_solve``), else by the label
solver's on-line learning (``decomposition.online``). Nothing is assigned: the estimator sets
every attribute at once, so an update that fails leaves the learner as it was.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from decomposition._fitting import Components
from decomposition.fitted import FittedDecomposition
from decomposition.joint_solve import JointLearning
from decomposition.online import OnlineLearning
from decomposition.records import Records


def update_decomposition(
    params: Mapping[str, Any], state: Mapping[str, Any], fitted: FittedDecomposition, records: Records
) -> dict[str, Any]:
    """The fitted attributes, by name, that change when a fitted ``DecomposedIK`` learns ``records``.

    Parameters
    ----------
    params : mapping
        ``DecomposedIK.get_params(deep=False)``.
    state : mapping
        Its fitted attributes by name (``solve_``, ``tool_offset_``, ``movements_``, ...).
    fitted : FittedDecomposition
        What it has learned so far.
    records : Records
        The new records.

    Returns
    -------
    dict
        As ``JointLearning.learn`` or ``OnlineLearning.learn`` return them.
    """
    if state["solve_"] is not None:  # Omega_0 and phi_0^-1 linear: decomposition.joint_solve
        joint = JointLearning.of(params)
        return joint.learn(
            state["solve_"], records, state["tool_offset_"], state["movements_"], state["training_range_"]
        )
    online = OnlineLearning.of(params, Components.of(params, state["theta0_"], state["nominal_geometry_"]))
    return online.learn(
        fitted,
        records,
        memory=state["memory_"],
        consistency=state["consistency_"],
        history=state["omega0_residual_"],
        events=state["omega0_events_"],
        movements=state["movements_"],
        training=state["training_range_"],
    )
