"""The exact fully overlapped solve, for components that are linear in their parameters.

With Omega_0(theta) = A b(theta) and phi_0^-1(nu) = C c(nu) for fixed bases b and c, the fully
overlapped conditions Omega_0(theta_i) Omega_i = phi_0^-1(nu_i) (Omega_i the observed rotation)
are linear and homogeneous in (A, C). Row r of them involves only rows 3r..3r+2 of A and of C,
with the same coefficients for every r:

    sum_k Omega_i[k, c] A[3r + k] . b(theta_i) - C[3r + c] . c(nu_i) = 0,    c = 0, 1, 2,

so the three row problems share one normal matrix of 3 (|b| + |c|) unknowns (162 for two
27-term bases), and each is min |D x_r|^2 subject to E x_r = e_r, E the three rows of
A[3r + k] . b(theta_0) = I[r, k]. The data leave free exactly a common rotation G (G Omega_0,
G phi_0^-1 satisfy them as well): a 3-dimensional null space that the constraint fixes. So
(162 - 3) / 3 = 53 movements of arbitrary joints are the fewest that determine both.

tau's forward model X* = F b(theta) comes from the observed position X_i = F b(theta_i) +
Omega_i t, t the gripper-frame offset of DeltaX, estimated with it (``cross_point="estimated"``)
or fixed. tau and phi_0 are then fitted by their own regressors (``InverseByForward`` for the
recommended set-up) on pairs generated from the solved forward models at the newest commanded
joints, so they invert exactly what was solved.

Both systems are solved movement by movement (``decomposition.linear.LeastSquares``: Woodbury
updates, O(unknowns^2) per movement). A ``ChangeDetector`` judges each movement's prediction
residual before it is learned; when it fires, everything learned is forgotten (the current
model stays only as the prior) and the model relearns from the movements that follow.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from decomposition._base import orientation_features
from decomposition._component import fit_component
from decomposition._fitting import prototypes
from decomposition._joint_layout import bases, condition_rows, rotation_coefficients, solve_given_omega0, systems
from decomposition.change import ChangeDetector
from decomposition.cross_point import cross_point_inputs
from decomposition.linear import REFINE, LeastSquares, LinearDesign, is_linear
from decomposition.records import Records
from decomposition.training_range import TrainingRange
from ik_env import Pose

__all__ = ["JointLearning", "JointSolve", "joint_targets", "solves_jointly"]

_SUPPORT = 256  # newest commanded joints that tau's and phi_0's generated pairs are made at


def solves_jointly(prototypes: dict[str, Any], normalize: bool, records: Records) -> bool:
    """Whether ``DecomposedIK`` fits these records by the joint solve.

    Omega_0 and phi_0^-1 must be linear (:func:`is_linear`) in natural units (``normalize``
    off), and every record must teach every component (fully overlapped movements).

    Parameters
    ----------
    prototypes : dict of str to regressor
        The unfitted regressor of each component, by name (``"tau"``, ``"omega0"``, ...).
    normalize : bool
        ``DecomposedIK.normalize``.
    records : Records

    Returns
    -------
    bool
    """
    linear = all(is_linear(prototypes[name]) for name in ("omega0", "phi0_inverse"))
    return linear and not normalize and bool((records.tau & records.omega0 & records.nu).all())


class JointSolve:
    """State of the joint solve: Omega_0 and phi_0^-1 together, tau's forward model, the detector.

    Build it with :meth:`start`; :meth:`learn` adds movements on-line and :meth:`fitted` gives
    the components.

    Attributes
    ----------
    omega0, phi0_inverse, forward : LinearDesign
        Bases of Omega_0 (theta), phi_0^-1 (nu) and tau's forward model (theta).
    rotation, position : decomposition.linear.LeastSquares
        The homogeneous system of (C, A) rows and the system of (F, t).
    detector : ChangeDetector
    changes : list of int
        Index (movements learned before it) of each movement at which a change was detected.
    support : ndarray, shape (<= 256, 6), rad
        The newest commanded joints.
    """

    omega0: LinearDesign
    phi0_inverse: LinearDesign
    forward: LinearDesign
    rotation: LeastSquares
    position: LeastSquares
    estimate_offset: bool
    offset: NDArray[np.float64]
    detector: ChangeDetector
    changes: list[int]
    support: NDArray[np.float64]

    def __init__(
        self,
        designs: tuple[LinearDesign, LinearDesign, LinearDesign],
        theta0: NDArray[np.float64],
        offset: ArrayLike,
        estimate_offset: bool,
    ) -> None:
        self.omega0, self.phi0_inverse, self.forward = designs
        self.estimate_offset = estimate_offset
        self.offset = np.asarray(offset, dtype=np.float64)
        self.rotation, self.position = systems(designs, theta0, self.offset, estimate_offset)
        self.detector = ChangeDetector()
        self.changes = []
        self.support = np.empty((0, 6))

    @classmethod
    def start(
        cls,
        prototypes: dict[str, Any],
        joints: NDArray[np.float64],
        rotation: NDArray[np.float64],
        targets: NDArray[np.float64],
        *,
        theta0: NDArray[np.float64],
        offset: NDArray[np.float64],
        estimate_offset: bool,
    ) -> JointSolve:
        """Solve from a batch of movements: joints (n, 6) rad, rotations (n, 3, 3), targets (n, 3) m.

        tau's forward model takes the basis of ``tau``'s ``forward_estimator`` where that is
        linear, else Omega_0's.

        Parameters
        ----------
        prototypes : dict of str to regressor
            The unfitted regressor of each component; Omega_0's and phi_0^-1's linear.
        joints : ndarray, shape (n, 6), rad
            The commanded joints; their box preconditions the bases.
        rotation : ndarray, shape (n, 3, 3)
        targets : ndarray, shape (n, 3), m
            Observed positions when ``estimate_offset``, else cross-points (:func:`joint_targets`).
        theta0 : ndarray, shape (3,), rad
            Where Omega_0 is the identity (the constraint).
        offset : ndarray, shape (3,), m
            t when it is fixed; where its estimate starts (the prior) when ``estimate_offset``.
        estimate_offset : bool
            Solve for t with tau's forward model.

        Returns
        -------
        JointSolve
        """
        solve = cls(bases(prototypes, joints), theta0, offset, estimate_offset)
        D, P = solve._rows(joints, rotation)
        solve.rotation.add_batch(D.reshape(-1, D.shape[2]), None)
        solve.position.add_batch(P.reshape(-1, P.shape[2]), targets.reshape(-1, 1))
        solve.support = joints[-_SUPPORT:].copy()
        return solve

    def _rows(self, joints: NDArray, rotation: NDArray) -> tuple[NDArray, NDArray]:
        designs = (self.omega0, self.phi0_inverse, self.forward)
        return condition_rows(designs, joints, rotation, self.estimate_offset)

    def _solve_rotation(self, learn_omega0: bool) -> None:
        if learn_omega0:
            self.rotation.solve()
        else:
            solve_given_omega0(self.rotation, 3 * self.phi0_inverse.size)

    # Matrices of ~162: threads only add overhead, and contend on a busy machine.
    @threadpool_limits.wrap(limits=1)
    def learn(
        self,
        joints: NDArray[np.float64],
        rotation: NDArray[np.float64],
        targets: NDArray[np.float64],
        *,
        first: int,
        threshold: float | None,
        learn_omega0: bool = True,
    ) -> None:
        """Learn movements one at a time, each judged by the detector before it is learned.

        Parameters
        ----------
        joints : ndarray, shape (n, 6), rad
        rotation : ndarray, shape (n, 3, 3)
        targets : ndarray, shape (n, 3), m
            As for :meth:`start`.
        first : int
            Movements learned before these (for ``changes``).
        threshold : float or None
            The detector's, in noise standard deviations; None detects nothing.
        learn_omega0 : bool
            False keeps Omega_0 as it is and solves phi_0^-1 given it.
        """
        rows, position_rows = self._rows(joints, rotation)
        for i in range(len(joints)):
            D, P, y = rows[i], position_rows[i], targets[i][:, None]
            gain, position_gain = self.rotation.gain(D), self.position.gain(P)
            mean_square = np.array(
                [np.mean((P @ self.position.solution - y) ** 2), np.mean((D @ self.rotation.solution) ** 2)]
            )
            leverage = np.array([self.position.leverage(P, position_gain), self.rotation.leverage(D, gain)])
            if self.detector.observe(mean_square, leverage, threshold):
                self.changes.append(first + i)
                self.rotation.forget()
                self.position.forget()
                gain, position_gain = self.rotation.gain(D), self.position.gain(P)
            self.rotation.add(D, None, gain)
            self.position.add(P, y, position_gain)
            self._solve_rotation(learn_omega0)
            self.position.solve()
        self.rotation.refresh(rounds=0)
        for _ in range(REFINE):
            self._solve_rotation(learn_omega0)
        self.position.refresh(REFINE)
        self.support = np.vstack([self.support, joints])[-_SUPPORT:]

    def fitted(self, tau: Any, phi0: Any, orientation: str) -> dict[str, Any]:
        """The fitted components and the offset t, as ``DecomposedIK``'s attributes.

        Parameters
        ----------
        tau, phi0 : regressor
            Their prototypes, fitted on pairs generated from the solved forward models at the
            newest commanded joints (``support``).
        orientation : {"five", "matrix"}
            phi_0's input.

        Returns
        -------
        dict of str to object
            ``omega0_``, ``phi0_inverse_`` (linear regressors from the solution), ``tau_``, ``phi0_``
            (fitted clones of ``tau``, ``phi0``) and ``tool_offset_`` (ndarray, shape (3,), m).
        """
        rn, rt, rf = self.phi0_inverse.size, self.omega0.size, self.forward.size
        omega0, phi0_inverse = rotation_coefficients(self.rotation.solution, rn, rt)
        position = self.position.solution[:, 0]
        forward = position[: 3 * rf].reshape(3, rf)
        theta, nu = self.support[:, :3], self.support[:, 3:]
        cross = self.forward.basis(theta) @ forward.T
        reference = (self.phi0_inverse.basis(nu) @ phi0_inverse.T).reshape(-1, 3, 3)
        return {
            "omega0_": self.omega0.estimator(omega0),
            "phi0_inverse_": self.phi0_inverse.estimator(phi0_inverse),
            "tau_": fit_component(tau, False, cross, theta, "tau"),
            "phi0_": fit_component(phi0, False, orientation_features(reference, orientation), nu, "phi0"),
            "tool_offset_": position[3 * rf :].copy() if self.estimate_offset else self.offset.copy(),
        }


def joint_targets(pose: Pose, offset: NDArray[np.float64], cross_point: str) -> NDArray[np.float64]:
    """The position system's targets (n, 3) m: observed positions, or cross-points when t is not estimated.

    Parameters
    ----------
    pose : Pose
        The observed poses.
    offset : ndarray, shape (3,), m
        t, for X - Omega t.
    cross_point : {"estimated", "sensed", "nominal"}
        "estimated": t is solved with the position system, whose targets are the positions;
        otherwise the cross-points (sensed ones for "sensed", else X - Omega t).

    Returns
    -------
    ndarray, shape (n, 3), m
    """
    if cross_point == "estimated":
        return pose.position
    return cross_point_inputs(pose, offset, sensed=cross_point == "sensed")


@dataclass(frozen=True)
class JointLearning:
    """``DecomposedIK``'s fit and on-line update by the joint solve: the parameters they read.

    Parameters
    ----------
    prototypes : dict of str to regressor
        The unfitted regressor of each component.
    cross_point : {"estimated", "sensed", "nominal"}
        How t is found (``DecomposedIK.cross_point``): solved with tau's forward model, or fixed.
    orientation : {"five", "matrix"}
        phi_0's input.
    normalize : bool
        ``DecomposedIK.normalize``: the joint solve needs natural units.
    change_threshold : float or None
        The change detector's threshold, in noise standard deviations; None detects nothing.
    learn_omega0 : bool or "auto"
        ``DecomposedIK.learn_omega0``: the joint solve is exact, so "auto" keeps learning.
    """

    prototypes: dict[str, Any]
    cross_point: str
    orientation: str
    normalize: bool
    change_threshold: float | None
    learn_omega0: bool | str

    @classmethod
    def of(cls, params: Mapping[str, Any]) -> JointLearning:
        """The joint solve of ``DecomposedIK``'s parameters.

        Parameters
        ----------
        params : mapping
            ``DecomposedIK.get_params(deep=False)``: read by name.

        Returns
        -------
        JointLearning
        """
        names = ("cross_point", "orientation", "normalize", "change_threshold", "learn_omega0")
        return cls(prototypes(params), *(params[name] for name in names))

    def fit(
        self, records: Records, *, theta0: NDArray[np.float64], offset: NDArray[np.float64]
    ) -> dict[str, Any] | None:
        """The fitted attributes by the joint solve, or None where it does not apply (:func:`solves_jointly`).

        Parameters
        ----------
        records : Records
        theta0 : ndarray, shape (3,), rad
        offset : ndarray, shape (3,), m
            t, or where its estimate starts (``cross_point="estimated"``).

        Returns
        -------
        dict or None
            By attribute name: the components, ``tool_offset_``, ``solve_``, ``changes_``, ``consistency_``.
        """
        if not solves_jointly(self.prototypes, self.normalize, records):
            return None
        solve = JointSolve.start(
            self.prototypes,
            records.joints,
            records.pose.rotation,
            joint_targets(records.pose, offset, self.cross_point),
            theta0=theta0,
            offset=offset,
            estimate_offset=self.cross_point == "estimated",
        )
        fitted = solve.fitted(self.prototypes["tau"], self.prototypes["phi0"], self.orientation)
        return {**fitted, "solve_": solve, "changes_": [], "consistency_": []}

    def learn(
        self, solve: JointSolve, records: Records, offset: NDArray[np.float64], movements: int, training: TrainingRange
    ) -> dict[str, Any]:
        """The fitted attributes after new records are learned by the joint solve; nothing given is changed.

        Parameters
        ----------
        solve : JointSolve
            ``DecomposedIK.solve_``.
        records : Records
        offset : ndarray, shape (3,), m
            The current t.
        movements : int
            Movements learned before these (``changes_`` counts from 0).
        training : TrainingRange
            ``DecomposedIK.training_range_``.

        Returns
        -------
        dict
            By attribute name: the components, ``tool_offset_``, ``solve_`` (a new one), ``changes_``,
            ``movements_`` and ``training_range_`` (with the records' cross-points at the new t).
        """
        solve = copy.deepcopy(solve)  # all or nothing: kept only once the components are refitted
        solve.learn(
            records.joints,
            records.pose.rotation,
            joint_targets(records.pose, offset, self.cross_point),
            first=movements,
            threshold=self.change_threshold,
            learn_omega0=self.learn_omega0 is not False,
        )
        fitted = solve.fitted(self.prototypes["tau"], self.prototypes["phi0"], self.orientation)
        cross = cross_point_inputs(records.pose, fitted["tool_offset_"], sensed=self.cross_point == "sensed")
        return {
            **fitted,
            "solve_": solve,
            "changes_": list(solve.changes),
            "movements_": movements + len(records),
            "training_range_": training.extended(records.joints, cross),
        }
