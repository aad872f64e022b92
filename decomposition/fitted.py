"""A fitted decomposition as a value: its four components, the offset t, theta_0 and the nominal arm.

``DecomposedIK`` learns; what it has learned is a :class:`FittedDecomposition`, over which the
operation (Fig. 7), the components' consistency, the second search of tau's branches
(``decomposition.branches``) and every answer's self-check (``decomposition.self_check``) are
computed. It holds the fitted components themselves, not copies: building one costs nothing, and
it answers as the estimator's attributes do at that moment.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.compose import TransformedTargetRegressor
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from decomposition._base import orientation_features
from decomposition._fast import Kernels, kernel
from decomposition._fitting import COMPONENTS
from decomposition.self_check import pose_misfit
from ik_env import ArmGeometry, Pose, geodesic_angle, project_to_so3

__all__ = ["FittedDecomposition", "forward_model"]

Forward = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def forward_model(component: Any) -> Forward | None:
    """The forward function (n, d_out) -> (n, d_in), in natural units, of a fitted inverse component.

    A component that inverts a forward model of its own (``learners.InverseByForward``: a fitted
    ``forward_``), bare or standardised by ``DecomposedIK`` (``TransformedTargetRegressor`` and a
    ``Pipeline`` of ``StandardScaler`` s around it); None for any other (a nearest-neighbour table has
    no forward model).

    Parameters
    ----------
    component : fitted estimator
        A fitted inverse component (``DecomposedIK.tau_``, ``phi0_``) or ``DirectIK``'s regressor.

    Returns
    -------
    callable or None
        ``forward(Y)``: ndarray, shape (n, d_out) -> ndarray, shape (n, d_in), the component's
        outputs (joints, rad) to the inputs it inverts (a cross-point in m, orientation features,
        a pose), undoing the standardisation; None where the component has no such forward model.
    """
    output_scaler = input_scalers = None
    if type(component) is TransformedTargetRegressor:
        if not isinstance(component.transformer_, StandardScaler) or component.func is not None:
            return None
        output_scaler, component = component.transformer_, component.regressor_
    if type(component) is Pipeline:
        *steps, (_, last) = component.steps
        if not all(isinstance(step, StandardScaler) for _, step in steps):
            return None
        input_scalers, component = [step for _, step in steps], last
    inner = getattr(component, "forward_", None)
    if inner is None or not callable(getattr(inner, "predict", None)):
        return None
    # The forward model's fast evaluator (``decomposition._fast``): its predict's arithmetic without
    # scikit-learn's validation of every call (1.2 ms of a predict_all's 3 ms).
    evaluate, _ = kernel(inner)

    def forward(Y: NDArray[np.float64]) -> NDArray[np.float64]:
        if output_scaler is not None:
            Y = output_scaler.transform(Y)
        X = np.asarray(evaluate(np.ascontiguousarray(Y, dtype=np.float64), None), dtype=np.float64).reshape(len(Y), -1)
        for scaler in reversed(input_scalers or []):
            X = scaler.inverse_transform(X)
        return X

    return forward


@dataclass(frozen=True)
class FittedDecomposition:
    """What a fitted ``DecomposedIK`` knows, and the computations over it.

    Attributes
    ----------
    tau, omega0, phi0, phi0_inverse : fitted estimator
        The components (``DecomposedIK.tau_`` ...).
    tool_offset : ndarray, shape (3,), m
        t of DeltaX(Omega) = Omega t, in the gripper frame.
    theta0 : ndarray, shape (3,), rad
    nominal : ArmGeometry
    orientation : {"five", "matrix"}
        phi_0's input.
    kernels : Kernels
        The components' fast evaluators (``decomposition._fast``), kept by the estimator.
    """

    tau: Any
    omega0: Any
    phi0: Any
    phi0_inverse: Any
    tool_offset: NDArray[np.float64]
    theta0: NDArray[np.float64]
    nominal: ArmGeometry
    orientation: str
    kernels: Kernels

    @classmethod
    def of(cls, estimator: Any, kernels: Kernels) -> FittedDecomposition:
        """The value of a fitted ``DecomposedIK``: its fitted components, t, theta_0 and nominal.

        Parameters
        ----------
        estimator : DecomposedIK
            Fitted; its components themselves are taken, not copies.
        kernels : Kernels
            Its compiled single-query kernels.

        Returns
        -------
        FittedDecomposition
        """
        return cls(
            **{name: getattr(estimator, f"{name}_") for name in COMPONENTS},
            tool_offset=estimator.tool_offset_,
            theta0=estimator.theta0_,
            nominal=estimator.nominal_geometry_,
            orientation=estimator.orientation,
            kernels=kernels,
        )

    def ask(
        self, name: str, X: NDArray[np.float64], width: int, hint: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """Component ``name``'s answer for inputs X, or a ValueError naming it.

        Parameters
        ----------
        name : {"tau", "omega0", "phi0", "phi0_inverse"}
        X : ndarray, shape (n, 3) or (n, 5 or 9)
            Validated inputs: cross-points (m), arm or wrist joints (rad), orientation features.
        width : int
            The answer's columns: 3 (joints, rad) or 9 (a rotation, row-major).
        hint : ndarray, shape (n, width), optional
            Where a component that searches starts.

        Returns
        -------
        ndarray, shape (n, width)
        """
        return self.kernels.ask(name, getattr(self, name), X, width, hint)

    def rotation_to_reference(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """Omega_0(theta), projected onto SO(3).

        Parameters
        ----------
        theta : ndarray, shape (n, 3), rad
            Arm joints.

        Returns
        -------
        ndarray, shape (n, 3, 3)
        """
        return project_to_so3(self.ask("omega0", theta, 9))

    def consistency(
        self,
        theta: NDArray[np.float64],
        nu: NDArray[np.float64],
        rotation: NDArray[np.float64],
        omega0: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """Angle between phi_0^-1(nu) and Omega_0(theta) Omega: zero for an answer the components agree on.

        Parameters
        ----------
        theta, nu : ndarray, shape (n, 3), rad
            Answers.
        rotation : ndarray, shape (n, 3, 3)
            The orientations Omega they answer.
        omega0 : ndarray, shape (n, 3, 3), optional
            Omega_0(theta) where already known.

        Returns
        -------
        ndarray, shape (n,), rad
        """
        if omega0 is None:
            omega0 = self.rotation_to_reference(theta)
        reference = project_to_so3(self.ask("phi0_inverse", nu, 9))
        return geodesic_angle(reference, omega0 @ rotation)

    def completed(
        self, theta: NDArray[np.float64], rotation: NDArray[np.float64], omega0: NDArray[np.float64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """phi_0's answer for arm joints theta and orientations, and Omega_0(theta).

        Parameters
        ----------
        theta : ndarray, shape (n, 3), rad
        rotation : ndarray, shape (n, 3, 3)
        omega0 : ndarray, shape (n, 3, 3), optional
            Omega_0(theta) where already known.

        Returns
        -------
        nu : ndarray, shape (n, 3), rad
        omega0 : ndarray, shape (n, 3, 3)
        """
        if omega0 is None:
            omega0 = self.rotation_to_reference(theta)
        return self.ask("phi0", orientation_features(omega0 @ rotation, self.orientation), 3), omega0

    def check(
        self,
        theta: NDArray[np.float64],
        nu: NDArray[np.float64],
        position: NDArray[np.float64],
        rotation: NDArray[np.float64],
        omega0: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Self-check of answers (theta, nu) (n, 3) rad to poses (n, 3) m, (n, 3, 3): residual (n,) m, angle (n,) rad.

        By the decomposition's own forward models: the orientation the answer reaches is
        Omega_0(theta)^T phi_0^-1(nu), so its misfit ``angle`` is the components' ``consistency``;
        the position is tau's forward model at theta (the cross-point) plus that orientation times
        t. ``residual`` is ``pose_misfit`` of both: NaN where tau has no forward model
        (``forward_model``).

        Parameters
        ----------
        theta, nu : ndarray, shape (n, 3), rad
            Answers.
        position : ndarray, shape (n, 3), m
        rotation : ndarray, shape (n, 3, 3)
            The poses they answer.
        omega0 : ndarray, shape (n, 3, 3), optional
            Omega_0(theta) where already known.

        Returns
        -------
        residual : ndarray, shape (n,), m
        angle : ndarray, shape (n,), rad
        """
        if omega0 is None:
            omega0 = self.rotation_to_reference(theta)
        reference = project_to_so3(self.ask("phi0_inverse", nu, 9))
        angle = geodesic_angle(reference, omega0 @ rotation)
        predicted, _, _ = self._reached(theta, np.swapaxes(omega0, 1, 2) @ reference)
        return pose_misfit(np.linalg.norm(predicted - position, axis=1), angle), angle

    def predict_pose(self, joints: NDArray[np.float64]) -> Pose:
        """The pose the decomposition's own forward models predict at ``joints`` (n, 6) rad.

        The orientation ``Omega_0(theta)^T phi_0^-1(nu)``; the position tau's forward model at
        theta (the cross-point) plus that orientation times t, NaN where tau has none.

        Parameters
        ----------
        joints : ndarray, shape (n, 6), rad

        Returns
        -------
        Pose
            ``position`` (n, 3) m, ``rotation`` (n, 3, 3), ``cross_point`` (n, 3) m.
        """
        theta, nu = joints[:, :3], joints[:, 3:]
        reference = project_to_so3(self.ask("phi0_inverse", nu, 9))
        position, rotation, cross = self._reached(
            theta, np.swapaxes(self.rotation_to_reference(theta), 1, 2) @ reference
        )
        return Pose(position, rotation, cross)

    def _reached(
        self, theta: NDArray[np.float64], rotation: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Position (n, 3) m, the rotation (n, 3, 3) given, and the cross-point (n, 3) m, by tau's forward model."""
        forward = forward_model(self.tau)
        cross = np.full((len(theta), 3), np.nan) if forward is None else forward(theta)
        return cross + rotation @ self.tool_offset, rotation, cross
