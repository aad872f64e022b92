"""Learning from a prior arm near the nominal one: the components of a calibrated model, for example.

``DecomposedIK(residual=True, residual_prior=geometry)`` learns each component as the prior
arm's plus a correction (``decomposition.residual``), where the prior is any arm description
near the nominal one: typically the calibrated model of ``learners.CalibratedIK``
(``calibrated_geometry_``), a chain with identified errors that is in general not exactly an
ortho-parallel arm with a spherical wrist (its axes need not cross exactly), so that its inverse
components have no closed form. :class:`PriorComponent` gives them all the same:

- Omega_0, phi_0^-1 and the inverses' forward functions come from the prior's own forward
  kinematics, exactly as the nominal arm's do from its own (``NominalComponent``).
- tau and phi_0, inverses: the nominal arm's closed form (``ik_env.opw_structure``) gives the
  candidates, then Newton's method on the prior's own three-joint subproblem (3 x 3 Jacobians,
  damped where they are near singular) makes each one invert the prior's forward function, to
  1e-10 m for tau and 1e-10 rad for phi_0 where it converges.

The prior's cross-point, tau's output, is the point of link 3's frame (a function of theta
alone) where the prior's wrist centre (``ik_env.cross_point``: the point of axis 6 nearest axis
5, fixed in the flange frame) lies with the wrist at zero. Where the last three axes meet, it is
the wrist centre at every wrist angle, as for the nominal arm; where they miss each other by a
few micrometres, as a calibrated model's do under sensor noise, it is within that distance of the
point the records' cross-points are estimated at, and the correction takes up the rest.

:func:`check_prior` refuses a prior that is not near the nominal arm: one for which Newton's
method, started from the nominal closed form, does not bring probe configurations around
theta_0 back to themselves. Measured with the PUMA 560 as the nominal: the arms of ``ik_env.ROBOTS``
are refused but for two of the same layout (the ABB IRB 2400 and CRB 15000), whose inverses Newton's
method does find; records such a prior does not explain are refused by ``check_nominal``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from decomposition.cross_point import nominal_offset
from decomposition.residual import KINDS, NominalComponent, _zyz, closed_form
from ik_env import ArmGeometry, OPWStructure, frames, project_to_so3

__all__ = ["CONVERGED", "PriorComponent", "check_prior"]

CONVERGED = 1e-10
"""Misfit (m for tau, rad for phi_0) of the prior's forward function at which Newton's method stops."""

# From the nominal closed form most rows converge in 5-7 steps (a prior with a 30 mm longer link and
# 1 mrad of twist: tests/test_calibrated_decomposition.py); a candidate that cannot reach its point
# takes all of them.
_MAX_ITER = 20
# Damping of the least-squares steps (squared singular value, of m/rad or rad/rad): negligible
# against a regular Jacobian's (about 0.01 to 1), it keeps the steps bounded at the wrist singularity.
_DAMPING = 1e-14
_NUDGE = 0.1  # rad: an elbow's start off the singular stretched or folded arm
_STEP = 0.3  # rad: the largest step, so that a start near a singularity does not jump branches
_STOP = 1e-13  # the iterations stop below this misfit: a step past CONVERGED reaches rounding
_PROBES = 16  # configurations of each three joints at which check_prior tries the inversions
_BACK = 1e-6  # rad: a probe's inversion must come back to it within this


def _wrap(angles: NDArray) -> NDArray[np.float64]:
    return np.angle(np.exp(1j * angles))


class PriorComponent(NominalComponent):
    """One component of a prior arm near the nominal one, as candidates (n, k, d_out) for inputs (n, d_in).

    Parameters
    ----------
    geometry : ArmGeometry
        The prior arm (its forward kinematics are the forward components').
    kind : str
        As ``NominalComponent``'s: ``tau``, ``omega0``, ``phi0``, ``phi0_inverse``, ``tau_forward``,
        ``phi0_forward``.
    theta0 : array-like, shape (3,), rad
    orientation : {"five", "matrix"}
    nominal : ArmGeometry
        The nominal arm, with a closed-form IK (``ik_env.opw_structure``): its solutions start
        the inverse kinds' Newton iterations.

    Attributes
    ----------
    start : NominalComponent or None
        The nominal arm's component, for the inverse kinds.

    Notes
    -----
    The inverse kinds' candidates are those of the nominal component (tau: four arm branches;
    phi_0: the two wrist flips), each refined on the prior; a candidate Newton's method does not
    bring within :data:`CONVERGED` (a point out of the prior's reach) is the best iterate.
    """

    geometry: ArmGeometry
    kind: str
    orientation: str
    theta0: NDArray[np.float64]
    inverse: bool
    offset: NDArray[np.float64]
    structure: OPWStructure | None
    start: NominalComponent | None
    nominal: ArmGeometry

    def __init__(
        self,
        geometry: ArmGeometry,
        kind: str,
        theta0: ArrayLike,
        orientation: str = "five",
        *,
        nominal: ArmGeometry,
    ) -> None:
        if not isinstance(geometry, ArmGeometry):
            raise TypeError(f"residual_prior must be an ik_env.ArmGeometry, got {type(geometry).__name__}")
        if not isinstance(nominal, ArmGeometry):
            raise TypeError(f"nominal must be an ik_env.ArmGeometry, got {type(nominal).__name__}")
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        inverse = kind in ("tau", "phi0")
        # The nominal component refuses a nominal arm without a closed form.
        self.start = NominalComponent(nominal, kind, theta0, orientation) if inverse else None
        self.geometry, self.kind, self.orientation, self.nominal = geometry, kind, orientation, nominal
        self.theta0 = np.asarray(theta0, dtype=np.float64)
        self.inverse = inverse
        self.offset = nominal_offset(geometry)
        self.structure = None if self.start is None else self.start.structure

    def __call__(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Candidates, shape (n, k, d_out): the prior's forward kinds, or its refined inverses."""
        if self.start is None:
            return super().__call__(X)
        X = np.asarray(X, dtype=np.float64)
        candidates = self._tau_starts(X) if self.kind == "tau" else self.start(X)
        n, k = candidates.shape[:2]
        flat = candidates.reshape(n * k, 3)
        if self.kind == "tau":
            target = np.repeat(X, k, axis=0)
            refined = _newton(lambda theta, rows: self._centre_and_jacobian(theta, target[rows]), flat)
        else:
            target = np.repeat(self._rotation_of(X), k, axis=0)
            refined = _newton(lambda nu, rows: self._wrist_and_jacobian(nu, target[rows]), flat)
        return refined.reshape(n, k, 3)

    def _tau_starts(self, X: NDArray) -> NDArray[np.float64]:
        """The nominal closed form's four arm branches (n, 4, 3) rad for cross-points X (n, 3) m, as starts.

        Where a point is beyond the nominal arm's reach (the prior's may reach it), the closed form gives
        the stretched or folded arm, both elbows alike and the Jacobian singular there: each elbow then
        starts 0.1 rad to its own side (``ik_env.OPWStructure.solve``: columns 0 and 2 bend by
        ``+elbow``, 1 and 3 by ``-elbow``, the elbow in [0, pi]).
        """
        assert self.start is not None and self.structure is not None
        structure = self.structure
        solutions, reachable = structure.solve(X + self.start.offset, np.broadcast_to(np.eye(3), (len(X), 3, 3)))
        starts, reachable = solutions[:, :4, :3].copy(), reachable[:, :4]
        model = structure.signs[2] * (starts[..., 2] + structure.theta_offset[2]) - structure.offsets[2]
        side = np.array([1.0, -1.0, 1.0, -1.0])
        elbow = np.abs(_wrap(side * (model + np.arctan2(structure.a2, structure.c3))))
        towards = side * np.where(elbow < 0.5 * np.pi, 1.0, -1.0)  # from the stretched or the folded arm
        starts[..., 2] += np.where(reachable, 0.0, _NUDGE * structure.signs[2] * towards)
        return starts

    def _rotation_of(self, X: NDArray) -> NDArray[np.float64]:
        """The rotations (n, 3, 3) phi_0's inputs (orientation features) stand for."""
        if self.orientation == "five":
            return _zyz(X)
        return project_to_so3(X.reshape(len(X), 3, 3))

    def _centre_and_jacobian(self, theta: NDArray, target: NDArray) -> tuple[NDArray, NDArray]:
        """tau's misfit (m, 3) of the prior's cross-point to the targets, and its Jacobian (m, 3, 3) in theta."""
        q = np.hstack([theta, np.zeros((len(theta), 3))])
        T = frames(self.geometry, q)
        centre = self.geometry.chain.wrist_centres(T)
        # Joint i turns about frame i's z axis through its origin (ik_env.chain.JointChain.frames).
        axes, origins = T[:, :3, :3, 2], T[:, :3, :3, 3]
        jacobian = np.cross(axes, centre[:, None] - origins).transpose(0, 2, 1)
        return centre - target, jacobian

    def _wrist_and_jacobian(self, nu: NDArray, target: NDArray) -> tuple[NDArray, NDArray]:
        """phi_0's misfit (m, 3), the rotation vector from the prior's orientation at (theta_0, nu) to the
        targets', and its Jacobian (m, 3, 3) in nu (the wrist axes in the world: their small turns)."""
        q = np.hstack([np.broadcast_to(self.theta0, (len(nu), 3)), nu])
        T = frames(self.geometry, q)
        rotation = T[:, 6, :3, :3] @ self.geometry.tool_rotation_matrix
        misfit = -Rotation.from_matrix(target @ np.swapaxes(rotation, 1, 2)).as_rotvec()
        return misfit, T[:, 3:6, :3, 2].transpose(0, 2, 1)


def _newton(misfit_and_jacobian: Callable[[NDArray, NDArray], tuple[NDArray, NDArray]], start: NDArray) -> NDArray:
    """Damped Newton steps from ``start`` (m, 3) rad to a zero of the misfit: each row's best iterate (m, 3).

    ``misfit_and_jacobian(x, rows)`` gives the misfit (r, 3) and its Jacobian (r, 3, 3) of rows ``rows``
    at ``x`` (r, 3); a row stops once its misfit is below 1e-13 (one step past ``CONVERGED``).
    """
    x = start.copy()
    rows = np.arange(len(x))
    best, best_norm = x.copy(), np.full(len(x), np.inf)
    for _ in range(_MAX_ITER):
        misfit, J = misfit_and_jacobian(x[rows], rows)
        norm = np.linalg.norm(misfit, axis=1)
        better = norm < best_norm[rows]
        best[rows[better]], best_norm[rows[better]] = x[rows[better]], norm[better]
        going = norm > _STOP
        rows, misfit, J = rows[going], misfit[going], J[going]
        if not len(rows):
            break
        JT = np.swapaxes(J, 1, 2)
        step = np.linalg.solve(JT @ J + _DAMPING * np.eye(3), JT @ misfit[:, :, None])[:, :, 0]
        largest = np.abs(step).max(axis=1, keepdims=True)
        x[rows] -= step * np.minimum(1.0, _STEP / np.maximum(largest, 1e-300))
    return best


def check_prior(prior: ArmGeometry, nominal: ArmGeometry, theta0: ArrayLike, orientation: str = "five") -> None:
    """Refuse a prior arm that is not near the nominal one, with a ValueError naming ``residual_prior``.

    At configurations drawn (seed 0) around theta_0 (0.5 rad each way in each arm joint; wrist
    joints within 1.5 rad, joint 5 at least 0.3 rad from the singularity), tau's and phi_0's
    inverses of the prior's forward functions must come back to the configuration, to 1e-6 rad,
    with the prior's misfit within :data:`CONVERGED`.

    Parameters
    ----------
    prior : ArmGeometry
        The arm the components start from.
    nominal : ArmGeometry
        The nominal arm, with a closed-form IK.
    theta0 : array-like, shape (3,), rad
    orientation : {"five", "matrix"}
        phi_0's input.

    Raises
    ------
    TypeError
        If ``prior`` or ``nominal`` is not an ``ik_env.ArmGeometry``.
    ValueError
        If the nominal arm has no closed form, or the inversions do not come back.
    """
    if not isinstance(prior, ArmGeometry):
        raise TypeError(f"residual_prior must be an ik_env.ArmGeometry, got {type(prior).__name__}")
    if not isinstance(nominal, ArmGeometry):
        raise TypeError(f"nominal must be an ik_env.ArmGeometry, got {type(nominal).__name__}")
    _check(prior, nominal, tuple(np.asarray(theta0, dtype=np.float64).tolist()), orientation)


@functools.lru_cache(maxsize=16)
def _check(prior: ArmGeometry, nominal: ArmGeometry, theta0: tuple[float, ...], orientation: str) -> None:
    """:func:`check_prior` once per (prior, nominal, theta_0, orientation): on-line updates ask again."""
    if closed_form(nominal) is None:
        raise ValueError(
            f"residual_prior needs a nominal arm with a closed-form IK (ik_env.opw_structure) to start its "
            f"inversions from; {nominal.name!r} has none"
        )
    rng = np.random.default_rng(0)
    theta = np.asarray(theta0) + rng.uniform(-0.5, 0.5, (_PROBES, 3))
    nu = rng.uniform(-1.5, 1.5, (_PROBES, 3))
    nu[:, 1] = rng.choice([-1.0, 1.0], _PROBES) * rng.uniform(0.3, 1.5, _PROBES)
    for kind, joints in (("tau", theta), ("phi0", nu)):
        forward = PriorComponent(prior, f"{kind}_forward", theta0, orientation, nominal=nominal)
        inputs = forward(joints)[:, 0]
        candidates = PriorComponent(prior, kind, theta0, orientation, nominal=nominal)(inputs)
        distance = np.linalg.norm(_wrap(candidates - joints[:, None]), axis=2)
        nearest = candidates[np.arange(_PROBES), np.argmin(distance, axis=1)]
        back = distance.min(axis=1)
        misfit = np.abs(forward(nearest)[:, 0] - inputs).max(axis=1)
        failed = (back > _BACK) | (misfit > CONVERGED)
        if failed.any():
            raise ValueError(
                f"residual_prior {prior.name!r} is not near the nominal arm {nominal.name!r}: Newton's method from "
                f"the nominal closed form does not invert the prior's {kind} at {int(failed.sum())} of {_PROBES} "
                f"configurations around theta_0 (worst: {back.max():.3g} rad from the configuration, misfit "
                f"{misfit.max():.3g}); give a prior near the nominal arm, such as the calibrated model of this robot"
            )
