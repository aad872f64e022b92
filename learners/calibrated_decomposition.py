"""``CalibratedDecomposition``: calibrate, then learn the decomposition from the calibrated model.

Issue 22 asks whether the decomposition gains by learning its components from the calibrated
model instead of the nominal one. This set-up does both on the same records: kinematic
calibration (``CalibratedIK``) identifies the rigid arm nearest the data, and the residual
decomposition (``DecomposedIK(residual=True)``, by default ``learners.residual_decomposition``)
learns each component as that calibrated arm's plus a correction
(``DecomposedIK(residual_prior=...)``: ``decomposition.residual_prior``). Where the change is
geometric the calibrated arm is the robot and the corrections have nothing left to learn; where
it is not, they learn what the calibrated model leaves out, as the residual decomposition learns
what the nominal model leaves out. ``predict`` starts the decomposition's searches from the
calibration's answers (``calibration_starts``); its answers are the decomposition's.
"""

from __future__ import annotations

import copy
from operator import methodcaller
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils import Tags
from sklearn.utils.validation import check_is_fitted

from decomposition import DecomposedIK, Records
from ik_env import ArmGeometry, ChainGeometry, Pose
from learners.calibration import CalibratedIK
from learners.recommended import residual_decomposition

__all__ = ["CalibratedDecomposition"]


class CalibratedDecomposition(RegressorMixin, BaseEstimator):
    """The residual decomposition learned from the calibrated model of the arm.

    A learner of the decomposition's strategies like ``decomposition.DecomposedIK`` (it holds
    one): ``decomposition.train`` with ``"partially-overlapped"`` (or ``"independent"``,
    ``"fully-overlapped"``) feeds it records; ``fit(X, y)`` takes arbitrary (pose, joints) samples.
    Each fit calibrates on the records (``CalibratedIK(nominal)``), then fits a clone of
    ``decomposition`` on the same records with the calibrated arm as its prior
    (``residual_prior``) and ``nominal`` as its nominal arm, whose closed form starts the prior's
    inverses and the searches.

    Parameters
    ----------
    nominal : ArmGeometry
        The arm's nominal description, with a closed-form IK (``ik_env.opw_structure``: the PUMA
        560 and the OPW arms of ``ik_env.ROBOTS``).
    decomposition : DecomposedIK, optional
        The residual decomposition to fit (``residual=True``, its ``residual_prior`` and
        ``nominal_geometry`` unset: this learner sets them); default
        ``learners.residual_decomposition(nominal.joint_limits)``.
    calibration : dict, optional
        Parameters of the ``CalibratedIK`` (``length_scale``, ``rcond``, ``closed_form``,
        ``n_starts``, ``max_iter``).
    calibration_starts : bool
        ``predict`` without a ``q_hint`` gives the calibration's answers as the hints: the
        decomposition's searches start there (``DecomposedIK.predict``'s ``q_hint``), and where its
        own forward models reach the pose from them, its answer is the one on their branch. The
        answers are the decomposition's, self-checked by its models. False: its searches start from
        its training samples only, which below the 40 movements the exact basis needs on
        ``paper-psom`` miss 41-99% of the queries (``docs/results.md``).

    Attributes
    ----------
    calibration_ : CalibratedIK
        The calibration, fitted on the records.
    calibrated_geometry_ : ChainGeometry
        Its calibrated arm: the decomposition's prior.
    decomposition_ : DecomposedIK
        The residual decomposition, fitted with that prior.
    movements_ : int
        Movements (samples) learned from.
    """

    _parameter_constraints: ClassVar[dict[str, list]] = {
        "nominal": [ArmGeometry],
        "decomposition": [None, DecomposedIK],
        "calibration": [None, dict],
        "calibration_starts": ["boolean"],
    }

    calibration_: CalibratedIK
    calibrated_geometry_: ChainGeometry
    decomposition_: DecomposedIK
    movements_: int

    def __init__(
        self,
        nominal: ArmGeometry,
        *,
        decomposition: DecomposedIK | None = None,
        calibration: dict[str, Any] | None = None,
        calibration_starts: bool = True,
    ) -> None:
        self.nominal = nominal
        self.decomposition = decomposition
        self.calibration = calibration
        self.calibration_starts = calibration_starts

    # --- what the strategies ask ------------------------------------------------------------------
    def _prototype(self) -> DecomposedIK:
        """The unfitted decomposition, checked: a residual one whose prior and nominal this learner sets."""
        self._validate_params()
        if self.decomposition is None:
            return residual_decomposition(self.nominal.joint_limits)
        given = self.decomposition
        if not given.residual:
            raise ValueError(
                "decomposition must be a residual decomposition (DecomposedIK(residual=True)): its components "
                f"learn from the calibrated model, got residual={given.residual!r}"
            )
        for name in ("residual_prior", "nominal_geometry"):
            if getattr(given, name) is not None:
                raise ValueError(
                    f"decomposition.{name} must be None: CalibratedDecomposition sets it (the calibrated arm, the "
                    f"nominal), got {getattr(given, name).name!r}"
                )
        return given

    @property
    def cross_point(self) -> str:
        """How the decomposition finds the cross-point (``DecomposedIK.cross_point``); the strategies ask."""
        return self._prototype().cross_point

    def references(self, default: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """theta_0 and nu' (3,) rad the strategies hold: the decomposition's (``DecomposedIK.references``).

        Parameters
        ----------
        default : array-like, shape (6,), rad
            The workspace centre.

        Returns
        -------
        theta0, nu_ref : ndarray, shape (3,), rad
        """
        return self._prototype().references(default)

    # --- learning ---------------------------------------------------------------------------------
    def _fitted(self, calibration: CalibratedIK, learn: Any, **kept: Any) -> None:
        """Fit the decomposition with ``calibration``'s arm as prior (``learn(decomposition)``), then set all
        (and ``kept``: the records a later ``partial_fit_records`` adds to)."""
        geometry = calibration.calibrated_geometry_
        decomposition = clone(self._prototype()).set_params(residual_prior=geometry, nominal_geometry=self.nominal)
        learn(decomposition)
        vars(self).update(
            calibration_=calibration,
            calibrated_geometry_=geometry,
            decomposition_=decomposition,
            movements_=int(decomposition.movements_),
            **kept,
        )

    def _calibration(self) -> CalibratedIK:
        return CalibratedIK(self.nominal, **(self.calibration or {}))

    def fit(self, X: ArrayLike, y: ArrayLike) -> CalibratedDecomposition:
        """Calibrate on poses X (n, 12) observed at joints y (n, 6) rad, then fit the decomposition on them.

        The decomposition learns by the fully overlapped scheme (``DecomposedIK.fit``). All or
        nothing: if either fit fails, an earlier fit is left as it was.

        Returns
        -------
        self
        """
        calibration = self._calibration().fit(X, y)
        learn = methodcaller("fit", X, y)
        self._fitted(calibration, learn, _records=None, _reference=None)
        return self

    def fit_records(
        self, records: Records, *, reference: ArrayLike | None = None, nominal_geometry: ArmGeometry | None = None
    ) -> CalibratedDecomposition:
        """Calibrate on a strategy's records, then fit the decomposition on them (``decomposition.train``).

        Parameters
        ----------
        records : Records
        reference : array-like, shape (6,), rad, optional
            The (theta_0, nu') the strategy's movements held (``DecomposedIK.fit_records``).
        nominal_geometry : ArmGeometry, optional
            The robot's nominal description as ``train`` gives it; this learner's ``nominal`` is used.

        Returns
        -------
        self
        """
        if not isinstance(records, Records):
            raise TypeError(f"records must be decomposition.Records, got {type(records).__name__}")
        calibration = self._calibration().fit(records.pose.to_array(), records.joints)
        learn = methodcaller("fit_records", records, reference=reference)
        self._fitted(calibration, learn, _records=records, _reference=reference)
        return self

    def partial_fit_records(self, records: Records) -> CalibratedDecomposition:
        """Add a strategy's records: calibrate again from the current estimate, refit the decomposition on all.

        The first call is :meth:`fit_records`. All or nothing, as ``fit``.

        Returns
        -------
        self
        """
        if not self.__sklearn_is_fitted__():
            return self.fit_records(records)
        if not isinstance(records, Records):
            raise TypeError(f"records must be decomposition.Records, got {type(records).__name__}")
        if self._records is None:
            raise ValueError("partial_fit_records continues a fit_records fit; this one was fitted by fit(X, y)")
        calibration = copy.copy(self.calibration_)  # partial_fit replaces its attributes, never changes them
        calibration.partial_fit(records.pose.to_array(), records.joints)
        every, reference = Records.concatenate([self._records, records]), self._reference
        learn = methodcaller("fit_records", every, reference=reference)
        self._fitted(calibration, learn, _records=every, _reference=reference)
        return self

    # --- answering --------------------------------------------------------------------------------
    def predict(
        self, X: ArrayLike, q_hint: ArrayLike | None = None, return_residual: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad for poses X (n, 12): the decomposition's answers (``DecomposedIK.predict``).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        q_hint : array-like, shape (n, 6), rad, optional
            The previous answer in a control loop; default the calibration's answers where
            ``calibration_starts``.
        return_residual : bool
            Also return each answer's self-check by the decomposition's own forward models (m).

        Returns
        -------
        joints : ndarray, shape (n, 6), rad
        residual : ndarray, shape (n,), m
            Only with ``return_residual``.
        """
        check_is_fitted(self)
        if q_hint is None and self.calibration_starts:
            q_hint = self.calibration_.predict(X)  # validates X, naming it
        return self.decomposition_.predict(X, q_hint=q_hint, return_residual=return_residual)

    def predict_pose(self, joints: ArrayLike) -> Pose:
        """The pose (n,) the decomposition's forward models predict at joints (n, 6) rad (m, rotations)."""
        check_is_fitted(self)
        return self.decomposition_.predict_pose(joints)

    def outside(self, X: ArrayLike) -> NDArray[np.bool_]:
        """Whether each pose (n, 12) lies outside the training data (``DecomposedIK.outside``), shape (n,)."""
        check_is_fitted(self)
        return self.decomposition_.outside(X)

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "decomposition_")

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = False
        tags.target_tags.multi_output = True
        tags.target_tags.required = True
        return tags
