"""``DecomposedIK.predict_all`` in one compiled call where the kernels apply (``decomposition._solution_kernels``).

They apply where the compiled operation does (``decomposition._compiled``'s "exact" kind: the exact
and residual set-ups) and the nominal arm has an OPW closed form (``ik_env.opw_structure``): the
nominal starts of both searches (``ik_env.kernels.opw_solve``), the searches, the self-checks and
``decomposition.solutions.collect`` then run per pose without numpy dispatch. Anything else, and
any query the kernels find doubtful (as for ``predict``: not a finite float64 (n, 12) array, a
hint ``check_hint`` refuses, a rotation block not clearly proper, a map not projected onto
SO(3)), is the numpy path's, which answers or refuses it with its own errors.
"""

from __future__ import annotations

from operator import is_not
from typing import Any

import numpy as np

from decomposition import _compiled
from decomposition._fast import Kernels
from decomposition.residual import closed_form, nominal_component
from decomposition.solutions import Solutions
from decomposition.validation import check_hint, validated_rows
from ik_env import cross_point

__all__ = ["compiled_solutions"]


def _nominal(ik: Any, cache: Kernels) -> tuple | None:
    """The nominal arm, the reference joints and the limits as ``every_solution`` takes them, kept on ``cache``
    while their sources stand; None without an OPW closed form."""
    sources = (ik.nominal_geometry_, ik.theta0_, ik.orientation, ik.joint_low_, ik.joint_high_)
    kept = cache.solutions
    if kept is None or any(map(is_not, kept[0], sources)):
        geometry, theta0 = sources[0], sources[1]
        structure = closed_form(geometry)
        arguments = None
        if structure is not None:
            from ik_env.kernels import opw_arrays

            reference = np.asarray(theta0, dtype=np.float64)
            centre = cross_point(geometry, np.concatenate([reference, np.zeros(3)])[None])[0]
            offset = nominal_component(geometry, "tau", reference).offset
            # phi_0's starts are the wrist of the arm configuration nearest theta_0 (NominalComponent): the wrist
            # centre at theta_0's whatever the orientation, so one configuration for every query.
            arms, _ = structure.solve((centre + offset)[None], np.eye(3)[None])
            arm = int(np.argmin(np.linalg.norm(np.angle(np.exp(1j * (arms[0, :4, :3] - reference))), axis=1)))
            nominal = (
                opw_arrays(structure),
                *(np.ascontiguousarray(a, dtype=np.float64) for a in (offset, centre)),
                arm,
            )
            middle = np.ascontiguousarray((ik.joint_low_ + ik.joint_high_)[None] / 2.0, dtype=np.float64)
            arguments = (nominal, np.ascontiguousarray(geometry.joint_limits, dtype=np.float64), middle)
        kept = cache.solutions = (sources, arguments)
    return kept[1]


def compiled_solutions(ik: Any, X: Any, q_hint: Any, cache: Kernels) -> Solutions | None:
    """Every solution of the poses X (n, 12) by one kernel call, or None for the numpy path.

    Parameters
    ----------
    ik : DecomposedIK
    X : object
        The query as the user gave it.
    q_hint : object
        The hint as the user gave it.
    cache : Kernels
        The estimator's component kernels, which keep the kernels' arguments too.

    Returns
    -------
    Solutions or None
        ``decomposition._decomposed_solutions.decomposition_solutions``'s answer; None where the numpy path is
        to answer the whole query (and refuse it where it must).
    """
    if not _compiled.ENABLED or getattr(ik, "payload_input_", False):
        return None
    rows = validated_rows(ik, X, finite=False)  # the kernel refuses a value not finite
    if rows is None:
        return None
    try:
        hint = check_hint(q_hint, len(rows), 6, ik.nominal_geometry_.joint_limits)
    except (TypeError, ValueError):  # refused by the numpy path, after its checks of X
        return None
    models = _compiled._models(ik, cache)
    arguments = _nominal(ik, cache) if models is not None and models[0] == "exact" else None
    if arguments is None or _compiled.kernels() is None:
        return None
    if not _every:
        from decomposition._solution_kernels import every_solution  # compiled on first use, as the operation's

        _every.append(every_solution)
    nominal, limits, middle = arguments
    n = len(rows)
    joints, residual = np.empty((n, 8, 6)), np.empty((n, 8))
    inside, count = np.empty((n, 8), dtype=bool), np.empty(n, dtype=np.int64)
    centres = middle if hint is None else np.ascontiguousarray(hint)
    most = _every[0](
        np.ascontiguousarray(rows),
        *models[1],
        nominal,
        limits,
        centres,
        hint is not None,
        float(ik.self_check_tolerance),
        (joints, residual, inside, count),
    )
    if most < 0:  # a row the numpy path is to answer (or refuse)
        return None
    return Solutions(joints=joints[:, :most], residual=residual[:, :most], inside_limits=inside[:, :most], count=count)


_every: list[Any] = []  # decomposition._solution_kernels.every_solution, once imported
