"""Answers phi_0 cannot complete, searched again on the arm's other branches.

tau answers a cross-point with one arm configuration. Near axis 1 (within the shoulder offset, on
the PUMA) or near the workspace's edges, the configuration it finds may be one for which no wrist
solution lies inside the joint limits; phi_0 then ends on the edge of its box and the answer
misses the pose by millimetres (one query in a few hundred on ``paper-psom``). That shows, without
the robot, in the decomposition's own consistency: the reference orientation phi_0^-1(nu) should
equal Omega_0(theta) Omega. Where it misses by more than :data:`TOLERANCE`, tau searches again
from each of the nominal arm's closed-form configurations for that cross-point (given as hints),
and the most consistent answer is kept: never a worse one than the first.

Only for a tau that inverts a forward model by a search that takes hints (a fitted ``forward_``
and ``q_hint`` in ``predict``: ``learners.InverseByForward``) and a nominal arm with a closed form
(``ik_env.opw_structure``); anything else answers as before.
"""

from __future__ import annotations

import functools
import inspect
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from sklearn.compose import TransformedTargetRegressor
from sklearn.pipeline import Pipeline

from decomposition._base import orientation_features
from decomposition.residual import NominalComponent, closed_form
from ik_env import geodesic_angle, project_to_so3

if TYPE_CHECKING:
    from decomposition.decomposed import DecomposedIK

__all__ = ["TOLERANCE", "BranchSearch"]

TOLERANCE = 0.01
"""rad. A consistent answer of the exact set-up is within 1e-6 rad (1e-3 under 0.1 mm / 0.001 rad
sensor noise); one on a branch the wrist cannot complete misses by 0.09 rad and more."""


@functools.lru_cache(maxsize=32)
def _takes_hint(kind: type) -> bool:
    try:
        return "q_hint" in inspect.signature(kind.predict).parameters
    except (TypeError, ValueError, AttributeError):
        return False


def _searches(component: Any) -> bool:
    """Whether a fitted component inverts a forward model by a search that takes a ``q_hint``.

    A PSOM searches too, but its answers are as inexact as its grid (0.004-0.03 rad on
    ``paper-psom``), beyond :data:`TOLERANCE`: its searches are left as they are.
    """
    if isinstance(component, TransformedTargetRegressor):
        component = component.regressor_
    if isinstance(component, Pipeline):
        component = component.steps[-1][1]
    return hasattr(component, "forward_") and _takes_hint(type(component))


class BranchSearch:
    """``DecomposedIK``'s second search of tau's inconsistent answers (module doc)."""

    def _completed(
        self: DecomposedIK, theta: NDArray[np.float64], rotation: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """phi_0's answer (n, 3) rad for arm joints theta and the answers' consistency (n,) rad."""
        omega0 = project_to_so3(self._ask("omega0", theta, 9))
        nu = self._ask("phi0", orientation_features(omega0 @ rotation, self.orientation), 3)
        return nu, self._consistency(theta, nu, rotation, omega0)

    def _consistency(
        self: DecomposedIK,
        theta: NDArray[np.float64],
        nu: NDArray[np.float64],
        rotation: NDArray[np.float64],
        omega0: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """Angle (n,) rad between phi_0^-1(nu) and Omega_0(theta) Omega for answers (theta, nu) (n, 3) rad
        to orientations (n, 3, 3): zero for an answer the components agree on. ``omega0`` (n, 3, 3):
        Omega_0(theta) where already known."""
        if omega0 is None:
            omega0 = project_to_so3(self._ask("omega0", theta, 9))
        reference = project_to_so3(self._ask("phi0_inverse", nu, 9))
        return geodesic_angle(reference, omega0 @ rotation)

    def _other_branches(
        self: DecomposedIK,
        cross: NDArray[np.float64],
        rotation: NDArray[np.float64],
        theta: NDArray[np.float64],
        nu: NDArray[np.float64],
        rows: NDArray[np.bool_],
        omega0: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """theta, nu (n, 3) rad with the inconsistent answers among ``rows`` searched again.

        ``cross`` (n, 3) m are tau's inputs, ``rotation`` (n, 3, 3) the queries' orientations,
        ``rows`` (n,) the queries that may be searched again (those inside the training data),
        ``omega0`` (n, 3, 3) Omega_0(theta).
        """
        if not _searches(self.tau_) or closed_form(self.nominal_geometry_) is None:
            return theta, nu
        angle = self._consistency(theta, nu, rotation, omega0)
        bad = np.flatnonzero(rows & (angle > TOLERANCE))
        if not len(bad):
            return theta, nu
        theta, nu = theta.copy(), nu.copy()
        best_theta, best_nu, best = theta[bad], nu[bad], angle[bad]
        branches = NominalComponent(self.nominal_geometry_, "tau", self.theta0_)(cross[bad])  # (m, 4, 3)
        for k in range(branches.shape[1]):
            candidate = self._ask("tau", cross[bad], 3, branches[:, k])
            candidate_nu, candidate_angle = self._completed(candidate, rotation[bad])
            better = candidate_angle < best
            best_theta[better], best_nu[better] = candidate[better], candidate_nu[better]
            best[better] = candidate_angle[better]
        theta[bad], nu[bad] = best_theta, best_nu
        return theta, nu
