"""How ``DecomposedIK``'s four components are fitted: from the memory of records, or on-line.

From the memory: the free Omega_0 labels are solved by the label solver, then each component
is fitted on its pairs (paper Table I). On-line, for regressors that learn incrementally: each
component is updated with the new samples labelled by the current components (Fig. 10).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from decomposition._base import default_regressor, orientation_features
from decomposition._component import check_output, fit_component, partial_fit_component
from decomposition.labels import relabel
from decomposition.records import Memory, Records
from decomposition.residual import residual_prototype
from decomposition.residual_prior import PriorComponent, check_prior
from ik_env import ArmGeometry, project_to_so3

__all__ = ["COMPONENTS", "Components", "prototypes"]

COMPONENTS = ("tau", "omega0", "phi0", "phi0_inverse")
"""The four component learners, by the names of their parameters and fitted attributes."""

_IDENTITY = np.eye(3)
_IDENTITY9 = _IDENTITY.reshape(1, 9)
# The columns that say which components a record teaches, and the joints each is located by.
_ROLES = {"tau": slice(0, 3), "omega0": slice(0, 3), "nu": slice(3, 6)}


def prototypes(params: Mapping[str, Any]) -> dict[str, Any]:
    """Each component's unfitted regressor, by name, from ``DecomposedIK``'s parameters (``get_params``).

    Its own parameter (``tau`` ...) where given, else ``estimator``, else the paper's 1-nearest neighbour.
    """
    return {
        name: default_regressor(params["estimator"]) if params[name] is None else params[name] for name in COMPONENTS
    }


@dataclass(frozen=True)
class Components:
    """What fitting needs of the estimator: the regressors and the settings that shape their pairs.

    Attributes
    ----------
    prototypes : dict of str to regressor
        The unfitted regressor of each component (``tau``, ``omega0``, ``phi0``, ``phi0_inverse``).
    normalize : bool
    orientation : {"five", "matrix"}
    neighbours : int
        The label solver's neighbours.
    scaled_inside : frozenset of str
        Components whose regressors standardise (or must not standardise) their own inputs:
        ``normalize`` does not wrap them (residual learning).
    payload_input : bool
        tau and Omega_0 take each record's payload (kg) as a last input (``decomposition.payload``).
    """

    prototypes: dict[str, Any]
    normalize: bool
    orientation: str
    neighbours: int
    scaled_inside: frozenset[str] = frozenset()
    payload_input: bool = False

    @classmethod
    def of(cls, params: Mapping[str, Any], theta0: NDArray, nominal: ArmGeometry) -> Components:
        """The components of ``DecomposedIK``'s parameters (``get_params``); with ``residual``, about
        ``theta0`` (3,) rad and the ``nominal`` arm (``decomposition.residual``), or the ``residual_prior``
        near it (``decomposition.residual_prior``)."""
        regressors = prototypes(params)
        normalize, orientation, neighbours = params["normalize"], params["orientation"], params["neighbours"]
        if not params["residual"]:
            return cls(regressors, normalize, orientation, neighbours, payload_input=params["payload_input"])
        prior, component = params.get("residual_prior"), None
        if prior is not None:
            check_prior(prior, nominal, theta0, orientation)

            def component(kind: str) -> PriorComponent:
                return PriorComponent(prior, kind, theta0, orientation, nominal=nominal)

        for name, prototype in regressors.items():
            regressors[name] = residual_prototype(
                prototype, name, nominal, theta0, orientation, normalize, component=component
            )
        return cls(regressors, normalize, orientation, neighbours, frozenset(COMPONENTS))

    def _fit(self, name: str, X: NDArray, Y: NDArray) -> Any:
        return fit_component(self.prototypes[name], self.normalize and name not in self.scaled_inside, X, Y, name)

    def reference_rotation(self, records: Records, nu_ref: NDArray) -> NDArray[np.float64]:
        """Omega(theta_0, nu') (3, 3) as phi_0^-1 estimates it from the movements at theta_0.

        A memory-based learner gives back the observation itself; a smooth one averages the
        sensor noise out of it.
        """
        rows = (records.held == "arm") & records.nu
        if not rows.any():
            raise ValueError(
                "records that hold the wrist at nu' teach Omega_0 only relative to Omega(theta_0, nu'): "
                "some records must hold the arm at theta_0 and teach nu"
            )
        nu, rotation = records.joints[rows, 3:], records.pose.rotation[rows].reshape(-1, 9)
        reference = self._fit("phi0_inverse", nu, rotation)
        return project_to_so3(check_output(reference.predict(nu_ref[None]), 1, 9, "phi0_inverse"))[0]

    def memory_of(self, records: Records, tau_input: NDArray, nu_ref: NDArray) -> Memory:
        """The memory a fit starts from: the records, tau's inputs and Omega_0's labels, exact where known.

        Parameters
        ----------
        records : Records
        tau_input : ndarray, shape (n, 3), m
            The records' cross-points.
        nu_ref : ndarray, shape (3,), rad
            nu' of the records that held the wrist: their label follows from the reference
            orientation (:meth:`reference_rotation`).

        Returns
        -------
        Memory
            Columns joints, rotation, tau_input, labels (I where free or at theta_0), known, and
            the roles tau, omega0, nu.
        """
        rotation = records.pose.rotation
        wrist = (records.held == "wrist") & records.omega0
        labels = np.broadcast_to(_IDENTITY, (len(records), 3, 3)).copy()
        if wrist.any():
            labels[wrist] = self.reference_rotation(records, nu_ref) @ np.swapaxes(rotation[wrist], 1, 2)
        columns = {
            "joints": records.joints,
            "rotation": rotation,
            "tau_input": tau_input,
            "labels": labels,
            # At theta_0 Omega_0 is I. A record there that teaches phi_0 keeps that label; one that
            # teaches Omega_0 as well (the fully overlapped cross-point steps) says no more than
            # the bootstrap point and is left to the label solver with the others: holding it at
            # I pulled the solved labels' common rotation (Omega_0 checked on the robot after 3000
            # fully overlapped movements: 0.037 and 0.043 rad, against 0.024 and 0.035 rad).
            "known": ((records.held == "arm") & ~records.omega0) | wrist,
            "tau": records.tau,
            "omega0": records.omega0,
            "nu": records.nu,
        }
        if self.payload_input:
            columns["payload"] = records.payload
        return Memory(columns, locate="joints", roles=_ROLES)

    def fit(self, memory: Memory, *, rounds: int, theta0: NDArray, omega0: Any = None) -> dict[str, Any]:
        """Solve the free labels of ``memory`` in at most ``rounds`` rounds, then fit every component.

        Parameters
        ----------
        memory : Memory
            Columns joints, rotation, tau_input, labels, known (exact labels), and the roles tau,
            omega0, nu.
            Its labels are updated and its refit schedule restarted.
        rounds : int
        theta0 : ndarray, shape (3,), rad
        omega0 : estimator, optional
            A fitted Omega_0 to keep (its learning suspended); it labels the free records.

        Returns
        -------
        dict
            The fitted attributes ``tau_``, ``omega0_``, ``phi0_``, ``phi0_inverse_``, ``consistency_``.
        """
        joints, rotation, known = memory["joints"], memory["rotation"], memory["known"]
        teaches_omega0, teaches_nu = memory["omega0"], memory["nu"]
        theta, nu = joints[:, :3], joints[:, 3:]
        free = ~known & (teaches_omega0 | teaches_nu)
        labels, consistency = memory["labels"], []
        if omega0 is not None:
            labels = labels.copy()
            labels[free] = project_to_so3(check_output(omega0.predict(theta[free]), int(free.sum()), 9, "omega0"))
        elif free.sum() > self.neighbours:
            labels, consistency = relabel(
                joints,
                rotation,
                labels,
                free=free,
                omega0=teaches_omega0,
                nu=teaches_nu,
                anchored=bool((known & teaches_omega0).any()),
                theta0=theta0,
                neighbours=self.neighbours,
                rounds=rounds,
            )
        fitted: dict[str, Any] = {"consistency_": consistency, "omega0_": omega0}
        # With the payload as an input, tau's and Omega_0's inputs take it as a last column.
        payload = memory["payload"][:, None] if self.payload_input else np.empty((len(theta), 0))
        if omega0 is None:
            theta_train = np.hstack([theta, payload])[teaches_omega0]
            label_train = labels[teaches_omega0].reshape(-1, 9)
            if free.any():
                # The bootstrap point anchors labels that are estimated; where every label is
                # exact (off-line strategies) it adds nothing and would break a sampling grid.
                theta_train = np.vstack([theta0[None], theta_train])
                label_train = np.vstack([_IDENTITY9, label_train])
            fitted["omega0_"] = self._fit("omega0", theta_train, label_train)
        tau = memory["tau"]
        fitted["tau_"] = self._fit("tau", np.hstack([memory["tau_input"], payload])[tau], theta[tau])
        reference = labels[teaches_nu] @ rotation[teaches_nu]
        fitted["phi0_"] = self._fit("phi0", orientation_features(reference, self.orientation), nu[teaches_nu])
        fitted["phi0_inverse_"] = self._fit("phi0_inverse", nu[teaches_nu], reference.reshape(-1, 9))
        memory.columns = {**memory.columns, "labels": labels}
        memory.fitted()
        return fitted

    def update(
        self,
        fitted: dict[str, Any],
        theta0: NDArray,
        theta: NDArray,
        nu: NDArray,
        rotation: NDArray,
        tau_input: NDArray,
        learn_omega0: bool,
    ) -> dict[str, Any]:
        """The paper's on-line rule for incremental components, one batch of n samples.

        Omega_0 learns phi_0^-1(nu_i) Omega_i^T with the known point (theta_0, I) presented
        every time; phi_0 and phi_0^-1 learn the reference orientation Omega_0(theta_i) Omega_i.

        Parameters
        ----------
        fitted : dict of str to estimator
            The current components, by name.
        theta0 : ndarray, shape (3,), rad
        theta, nu : ndarray, shape (n, 3), rad
        rotation : ndarray, shape (n, 3, 3)
        tau_input : ndarray, shape (n, 3), m
        learn_omega0 : bool

        Returns
        -------
        dict of str to estimator
            The updated components.
        """
        n = len(theta)
        reference = project_to_so3(check_output(fitted["phi0_inverse"].predict(nu), n, 9, "phi0_inverse"))
        targets = (reference @ np.swapaxes(rotation, 1, 2)).reshape(n, 9)
        current = project_to_so3(check_output(fitted["omega0"].predict(theta), n, 9, "omega0")) @ rotation
        pairs = {
            "tau": (tau_input, theta),
            "omega0": (np.vstack([theta0[None], theta]), np.vstack([_IDENTITY9, targets])),
            "phi0": (orientation_features(current, self.orientation), nu),
            "phi0_inverse": (nu, current.reshape(n, 9)),
        }
        if not learn_omega0:
            del pairs["omega0"]
        updated = dict(fitted)
        for name, (X, Y) in pairs.items():
            updated[name] = partial_fit_component(fitted[name], self.prototypes[name], self.normalize, X, Y, name)
        return updated
