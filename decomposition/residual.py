"""Learning from the nominal model: each component as the nominal arm's plus a learned correction.

Every owner of an arm has its nominal kinematics. With ``DecomposedIK(residual=True)`` each
component learns only the difference between what the robot does and what its nominal
description says (residual learning): for a small perturbation that difference is small and
smooth, so a regressor reaches a given precision from fewer movements than the whole function
needs. The nominal components come in closed form from the nominal description at theta_0:

- Omega_0 and phi_0^-1, forward functions: ``R(theta_0) R(theta)^T`` of the nominal arm's
  orientations (nu at zero), and the nominal orientation at (theta_0, nu). The regressor learns
  the difference of the outputs.
- tau and phi_0, inverse functions: the nominal position IK of the cross-point and the nominal
  wrist IK at theta_0. The regressor learns the difference in their *inputs*: the cross-point
  (or orientation features) the nominal arm would need to have the same joints, which the
  closed form then inverts. A difference of joint angles would not do: the wrist IK is
  singular where joint 5 is zero (where ``train`` holds the wrist), and jumps by pi between
  the wrist flips there; the difference of inputs is smooth everywhere.

An inverse learned through a forward model (a regressor with a ``forward_estimator``
parameter, as ``learners.InverseByForward``) gets the correction on its forward model instead.
The inverse components' closed forms need an arm with one (``ik_env.opw_structure``:
ortho-parallel arms with a spherical wrist).

``DecomposedIK(residual=True, residual_prior=geometry)`` learns from a prior arm near the nominal
one instead, such as a calibrated model (``decomposition.residual_prior``).

A correction can only learn what is near the nominal arm: :func:`check_nominal` refuses records
that the nominal's forward kinematics misses by far more than a change of the arm explains
(another arm's data, or the default PUMA 560 for another arm).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, RegressorMixin

from decomposition._base import orientation_features
from decomposition._component import check_output, check_regressor, clone_regressor, fit_component
from decomposition.cross_point import nominal_offset
from decomposition.linear import is_linear
from decomposition.nominal_misfit import NOMINAL_TOLERANCE, NominalMisfit, check_nominal
from ik_env import (
    ArmGeometry,
    OPWStructure,
    cross_point,
    forward_kinematics,
    opw_structure,
    project_to_so3,
)

__all__ = [
    "NOMINAL_TOLERANCE",
    "NominalComponent",
    "NominalMisfit",
    "Residual",
    "check_nominal",
    "nominal_component",
    "residual_prototype",
]

# A geometry's closed form is measured from its chain (about 1 ms); descriptions are frozen and hashable.
closed_form = functools.lru_cache(maxsize=16)(opw_structure)

KINDS = ("tau", "omega0", "phi0", "phi0_inverse", "tau_forward", "phi0_forward")
_FORWARD_OF = {"tau": "tau_forward", "phi0": "phi0_forward"}  # the inverse kinds' forward functions
# Errors name the component whose regressor the user gave (a forward kind is an inverse's forward_estimator).
_COMPONENT = {"tau_forward": "tau's forward_estimator", "phi0_forward": "phi0's forward_estimator"}


def _wrap(angles: NDArray) -> NDArray[np.float64]:
    return np.angle(np.exp(1j * angles))


def _zyz(features: NDArray) -> NDArray[np.float64]:
    """Rotations (n, 3, 3) from the five elements [R02, R12, R22, R20, R21]: R = Rz(a) Ry(b) Rz(c)."""
    a = np.arctan2(features[:, 1], features[:, 0])
    b = np.arctan2(np.hypot(features[:, 0], features[:, 1]), features[:, 2])
    c = np.arctan2(features[:, 4], -features[:, 3])
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    rows = [
        [ca * cb * cc - sa * sc, -ca * cb * sc - sa * cc, ca * sb],
        [sa * cb * cc + ca * sc, -sa * cb * sc + ca * cc, sa * sb],
        [-sb * cc, sb * sc, cb],
    ]
    return np.stack([np.stack(row, -1) for row in rows], -2)


class NominalComponent:
    """One component of the nominal arm, as candidates (n, k, d_out) for inputs (n, d_in).

    Parameters
    ----------
    geometry : ArmGeometry
        The nominal description.
    kind : str
        ``tau``, ``omega0``, ``phi0``, ``phi0_inverse`` (the components), or ``tau_forward``
        (theta -> cross-point, m) and ``phi0_forward`` (nu -> orientation features) for the
        forward models of inverses learned through them.
    theta0 : ndarray, shape (3,), rad
    orientation : {"five", "matrix"}
        The orientation features of phi_0's input.

    Notes
    -----
    Inverse kinds have several candidates (tau: the closed form's four arm branches; phi_0:
    the two wrist flips of the arm branch nearest theta_0); :class:`Residual` takes the one in
    the training data's configuration.
    """

    geometry: ArmGeometry
    kind: str
    orientation: str
    theta0: NDArray[np.float64]
    inverse: bool
    offset: NDArray[np.float64]
    structure: OPWStructure | None

    def __init__(self, geometry: ArmGeometry, kind: str, theta0: ArrayLike, orientation: str = "five") -> None:
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        self.geometry, self.kind, self.orientation = geometry, kind, orientation
        self.theta0 = np.asarray(theta0, dtype=np.float64)
        self.inverse = kind in _FORWARD_OF
        self.offset = nominal_offset(geometry)
        self.structure = None
        if kind in ("tau", "phi0"):
            self.structure = closed_form(geometry)
            if self.structure is None:
                raise ValueError(
                    "residual learning of tau and phi_0 needs a nominal arm with a closed-form IK (axes 2 and 3 "
                    "parallel, axis 1 normal to them, a spherical wrist: ik_env.opw_structure); "
                    f"{type(geometry).__name__} is not one"
                )

    def _rotation(self, theta: NDArray, nu: NDArray) -> NDArray[np.float64]:
        return forward_kinematics(self.geometry, np.hstack([theta, nu])).rotation

    def forward(self, Y: NDArray[np.float64]) -> NDArray[np.float64]:
        """An inverse kind's nominal forward function: the input (n, d_in) that gives joints Y (n, 3).

        Parameters
        ----------
        Y : ndarray, shape (n, 3), rad
            Joints: theta for ``tau``, nu for ``phi0``.

        Returns
        -------
        ndarray, shape (n, d_in)
            Cross-points (m) for ``tau``; orientation features at (theta_0, nu) for ``phi0``.

        Raises
        ------
        ValueError
            For a forward kind.
        """
        if not self.inverse:
            raise ValueError(f"{self.kind} is a forward component: it has no forward function of its own")
        forward = NominalComponent(self.geometry, _FORWARD_OF[self.kind], self.theta0, self.orientation)
        return forward(Y)[:, 0]

    def __call__(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Candidates, shape (n, k, d_out)."""
        X = np.asarray(X, dtype=np.float64)
        n, theta0 = len(X), np.broadcast_to(self.theta0, (len(X), 3))
        zeros = np.zeros((n, 3))
        if self.kind == "omega0":
            at_zero = self._rotation(X, zeros)
            return (self._rotation(theta0, zeros) @ np.swapaxes(at_zero, 1, 2)).reshape(n, 1, 9)
        if self.kind == "phi0_inverse":
            return self._rotation(theta0, X).reshape(n, 1, 9)
        if self.kind == "phi0_forward":
            return orientation_features(self._rotation(theta0, X), self.orientation)[:, None]
        if self.kind == "tau_forward":
            return cross_point(self.geometry, np.hstack([X, zeros]))[:, None]
        assert self.structure is not None
        if self.kind == "tau":
            # The tool pose whose wrist centre is X (tool frame at the identity).
            solutions, _ = self.structure.solve(X + self.offset, np.broadcast_to(np.eye(3), (n, 3, 3)))
            return solutions[:, :4, :3]
        if self.orientation == "five":
            rotation = _zyz(X)
        else:
            rotation = project_to_so3(X.reshape(n, 3, 3))
        centre = cross_point(self.geometry, np.hstack([self.theta0, np.zeros(3)])[None])[0]
        solutions, _ = self.structure.solve(centre + rotation @ self.offset, rotation)
        arm = np.argmin(np.linalg.norm(_wrap(solutions[:, :4, :3] - self.theta0), axis=2), axis=1)
        rows = np.arange(n)[:, None]
        return solutions[rows, np.stack([arm, arm + 4], 1), 3:]


@functools.lru_cache(maxsize=32)
def _cached_component(
    geometry: ArmGeometry, kind: str, theta0: tuple[float, ...], orientation: str
) -> NominalComponent:
    return NominalComponent(geometry, kind, np.array(theta0), orientation)


def nominal_component(
    geometry: ArmGeometry, kind: str, theta0: ArrayLike, orientation: str = "five"
) -> NominalComponent:
    """A :class:`NominalComponent`, shared between calls with the same arguments (the queries' searches ask
    for one per call; building it, with the nominal offset and closed form, costs 0.3 ms). Not to be modified."""
    return _cached_component(geometry, kind, tuple(np.asarray(theta0, dtype=np.float64).tolist()), orientation)


class Residual(RegressorMixin, BaseEstimator):
    """A regressor that learns the difference between the targets and a nominal function.

    For a forward nominal (Omega_0, phi_0^-1, forward models): ``predict(X) = nominal(X) +
    estimator_.predict(X)``. For an inverse one (tau, phi_0): ``predict(X) = nominal(X +
    estimator_.predict(X))``, the correction being the nominal forward function of the training
    joints less their inputs.

    Parameters
    ----------
    estimator : regressor
        Learns the correction; cloned at ``fit``.
    nominal : NominalComponent
        The nominal function.
    normalize : bool
        Standardise the correction's inputs and outputs (as ``DecomposedIK``'s components).

    Attributes
    ----------
    low_, high_ : ndarray, shape (d_out,)
        The box of the training targets. Of an inverse's candidates, a query takes the one inside
        it (the nearest to it, then the nearest to its centre): the arm's configuration where the
        training data lie, wherever the closed form's branches change.
    estimator_ : estimator
        The fitted correction.
    folded_ : estimator or None
        For a forward nominal and a correction linear in its parameters (``decomposition.linear``)
        whose features span the nominal too (the kinematic basis and any arm): the same model
        with the nominal folded into its coefficients, which answers instead (one linear model,
        whose Jacobian ``learners.InverseByForward`` has in closed form). None otherwise.
    """

    low_: NDArray[np.float64]
    high_: NDArray[np.float64]
    estimator_: Any
    folded_: Any
    n_features_in_: int

    def __init__(self, estimator: Any = None, nominal: NominalComponent | None = None, normalize: bool = False) -> None:
        self.estimator = estimator
        self.nominal = nominal
        self.normalize = normalize

    def _checked(self) -> NominalComponent:
        if not isinstance(self.nominal, NominalComponent):
            raise TypeError(f"nominal must be a decomposition.NominalComponent, got {type(self.nominal).__name__}")
        return self.nominal

    def _name(self) -> str:
        kind = self._checked().kind
        return _COMPONENT.get(kind, kind)

    def fit(self, X: ArrayLike, y: ArrayLike) -> Residual:
        """Fit the correction for inputs X (n, d_in) and targets y (n, d_out).

        Parameters
        ----------
        X : array-like, shape (n, d_in)
            The component's inputs: cross-points (m), joints (rad) or orientation features.
        y : array-like, shape (n, d_out)
            Its targets: joints (rad), rotations (row-major) or a forward model's outputs.

        Returns
        -------
        self
        """
        nominal = self._checked()
        X, Y = np.asarray(X, dtype=np.float64), np.asarray(y, dtype=np.float64)
        Y = Y.reshape(len(Y), -1)
        self.low_, self.high_ = Y.min(axis=0), Y.max(axis=0)
        correction = nominal.forward(Y) - X if nominal.inverse else Y - nominal(X)[:, 0]
        self.estimator_ = fit_component(self.estimator, self.normalize, X, correction, self._name())
        self.folded_ = None if nominal.inverse or self.normalize else _folded(self.estimator_, nominal, X)
        self.n_features_in_ = X.shape[1]
        return self

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """The nominal answer, corrected, shape (n, d_out).

        Parameters
        ----------
        X : array-like, shape (n, d_in)
            Inputs, as for :meth:`fit`.

        Returns
        -------
        ndarray, shape (n, d_out)
            For an inverse kind, the candidate in the training targets' box (``low_``, ``high_``),
            or the nearest to it.
        """
        nominal = self._checked()
        X = np.asarray(X, dtype=np.float64)
        if self.folded_ is not None:
            return np.asarray(self.folded_.predict(X), dtype=np.float64).reshape(len(X), -1)
        # A correction of the inverse kinds is in their inputs, of the forward ones in their outputs.
        width = X.shape[1] if nominal.inverse else len(self.low_)
        correction = check_output(self.estimator_.predict(X), len(X), width, self._name())
        if not nominal.inverse:
            return nominal(X)[:, 0] + correction
        centre = 0.5 * (self.low_ + self.high_)
        # The closed form's angles are in (-pi, pi]; the arm's may go past pi.
        candidates = centre + _wrap(nominal(X + correction) - centre)
        beyond = np.linalg.norm(candidates - np.clip(candidates, self.low_, self.high_), axis=2)
        off_centre = np.linalg.norm(candidates - centre, axis=2)
        choice = np.argmin(np.round(beyond, 9) * 1e6 + off_centre, axis=1)  # inside first, then central
        return candidates[np.arange(len(X)), choice]


def _folded(correction: Any, nominal: NominalComponent, X: NDArray) -> Any:
    """``correction`` refitted on nominal plus correction where its features span both, else None.

    Checked, not assumed: the refit must reproduce nominal plus correction to 1e-9 of their scale
    on inputs drawn (seed 0) over the training box widened by half, which it does when both lie in
    the features' span.
    """
    if not is_linear(correction):
        return None
    low, high = X.min(axis=0), X.max(axis=0)
    width = np.where(high > low, high - low, 1.0)
    n = max(1024, 4 * len(X))  # well over the features of the bases used (27 for three joints)
    sample = np.random.default_rng(0).uniform(low - 0.5 * width, high + 0.5 * width, (n, X.shape[1]))
    target = nominal(sample)[:, 0] + np.asarray(correction.predict(sample), dtype=np.float64).reshape(n, -1)
    folded = clone_regressor(correction).fit(sample, target)
    error = np.abs(np.asarray(folded.predict(sample)).reshape(n, -1) - target).max()
    return folded if error <= 1e-9 * max(float(np.abs(target).max()), 1.0) else None


def residual_prototype(
    prototype: Any,
    name: str,
    geometry: ArmGeometry,
    theta0: ArrayLike,
    orientation: str,
    normalize: bool,
    *,
    component: Callable[[str], NominalComponent] | None = None,
) -> Any:
    """The component ``name``'s regressor made to learn from the nominal arm.

    A regressor with a ``forward_estimator`` parameter (an inverse learned through a forward
    model) gets a ``Residual`` forward model, unstandardised (the nominal forward model takes
    the inverse's own outputs); any other is wrapped in ``Residual`` itself, which standardises
    the correction when ``normalize``. Either is fitted without standardisation around it.

    Parameters
    ----------
    prototype : regressor
        The component's regressor.
    name : {"tau", "omega0", "phi0", "phi0_inverse"}
    geometry : ArmGeometry
        The nominal description; tau and phi_0 need one with a closed-form IK.
    theta0 : array-like, shape (3,), rad
    orientation : {"five", "matrix"}
        phi_0's input.
    normalize : bool
        Standardise the correction (a ``Residual`` wrapper only).
    component : callable, optional
        The component of a kind (``"tau"``, ``"tau_forward"`` ...) the correction is learned from;
        default ``NominalComponent(geometry, kind, theta0, orientation)`` (a prior arm's:
        ``decomposition.residual_prior``).

    Returns
    -------
    regressor
        Unfitted: ``Residual(prototype, ...)``, or a clone of ``prototype`` whose
        ``forward_estimator`` is a ``Residual``.

    Raises
    ------
    ValueError
        For an inverse learned through a forward model whose ``forward_estimator`` is None,
        or a nominal arm without a closed form for tau or phi_0.
    """
    check_regressor(prototype, name)
    if component is None:
        component = functools.partial(NominalComponent, geometry, theta0=theta0, orientation=orientation)
    params = prototype.get_params(deep=False) if hasattr(prototype, "get_params") else {}
    if name in ("tau", "phi0") and "forward_estimator" in params:
        forward = params["forward_estimator"]
        if forward is None:
            raise ValueError(
                f"residual learning of {name} through a forward model needs its forward_estimator given explicitly"
            )
        return clone_regressor(prototype).set_params(forward_estimator=Residual(forward, component(f"{name}_forward")))
    return Residual(prototype, component(name), normalize=normalize)
