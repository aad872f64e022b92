"""``AdaptiveIK``: calibrate, then learn what the calibrated model leaves out, its complexity set by the data.

Three layers on one set of (pose, joints) samples:

1. kinematic calibration (``CalibratedIK``): the rigid 6R model nearest the data;
2. joint compliance under gravity and payload (:mod:`learners.compliance`): 90 lumped terms,
   linear, and each joint's periodic error up to ``harmonics``
   (:func:`learners._adaptive_layers.joint_harmonic_columns`), identified together with a
   first-order update of the calibrated geometry, so that the geometry does not keep the share
   of the deflections it absorbed in step 1;
3. a smooth correction of what is left, over the trigonometric basis of the joints
   (``learners.KinematicBasis``), one output at a time.

Layers 2 and 3 are ridge regressions whose penalty is chosen by cross-validation on the training
samples alone, against leaving the layer out: layer 2 by 5-fold CV over samples (a sample's six
pose rows held out together, the geometry refitted in each fold; with both groups, the simplest
pair of penalties within one standard error of the best), layer 3 by exact leave-one-out per
output. With few or noisy samples a layer that does not predict held-out samples better than
none is left out and the model is the calibration's; as samples grow the terms the data support
come in. Layer 2's geometric update is not penalised: it is the part of the joint least-squares
fit that calibration would have found with the compliance known. (The evidence of a Bayesian
ridge chose too little penalty here: with more terms than samples it fitted the 0.1 mm noise and
lost to calibration by up to 5x on held-out poses.)

IK solves the corrected model by fixed-point iteration on the calibrated one: the calibrated
model is asked for the query moved by minus the correction at the current answer, a contraction
because the correction (millimetres) changes slowly with the joints. Where ``CalibratedIK``'s
compiled kernels apply, the calibrated start and the fixed point are one compiled call
(``learners._adaptive_fast``), its answers the numpy path's to 1e-9 rad.
"""

from __future__ import annotations

from dataclasses import replace
from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import Tags
from sklearn.utils._param_validation import StrOptions
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from decomposition import Records
from decomposition.self_check import FAILURE_POLICIES, TOLERANCE, apply_failure_policy
from decomposition.validation import check_hint, pose_queries
from ik_env import ArmGeometry, Pose, forward_kinematics, rotation_from_rotvec, trig_basis
from ik_env.loads import carried_payloads
from learners._adaptive_fast import corrected_answers, fast_answers
from learners._adaptive_layers import N_COMPLIANCE, Layers
from learners._error_model import ErrorModel
from learners._ridge import free_ridge, grouped_free_ridge, loo_ridge
from learners._search import NumericInterval
from learners._solutions import AdaptiveSolutions
from learners.calibration import CalibratedIK
from learners.compliance import GRAVITY

__all__ = ["AdaptiveIK"]


class AdaptiveIK(AdaptiveSolutions, RegressorMixin, BaseEstimator):
    """Calibration, then a learned correction of what the calibrated model leaves out.

    A learner like ``CalibratedIK``: poses X (n, 12), joints y (n, 6) rad, ``fit_records`` for
    ``decomposition.train``'s ``"standard"`` strategy, and an optional ``payload`` (n,) kg known
    per sample in ``fit``, ``predict`` and ``predict_pose`` (``Records.payload`` in
    ``fit_records``: what ``ik_env.SimulatedRobot`` carried, with a ``payload_range``).

    Parameters
    ----------
    nominal : ArmGeometry
        The arm's nominal description; its joint limits bound every answer.
    compliance : bool
        Identify joint compliance under gravity and payload (layer 2).
    harmonics : int >= 0
        Also identify in layer 2 each joint's periodic error up to this harmonic (gears,
        encoders: 12 terms a harmonic, kept only where cross-validation says they predict); 0: none.
    use_payload : bool
        Take the payload as an input (layer 2's payload terms). False: blind to it, as a learner
        that is not told: records' payloads are ignored, and ``fit`` or ``predict`` given one raise.
    correction : bool
        Learn a smooth correction of the remaining pose errors over the joints (layer 3).
    degree : int >= 1
        Harmonics of layer 3's basis (``(2 degree + 1)**6`` terms per output).
    length_scale : float > 0, m/rad
        Orientation residuals count as position residuals of this length (as ``CalibratedIK``).
    gravity : tuple of 3 floats, m/s^2
        Gravity in the robot's base frame.
    on_failure : {"warn", "raise", "nan"}
        What an answer whose model misses its query by more than ``self_check_tolerance`` does.
    self_check_tolerance : float > 0, m
        As ``decomposition.DecomposedIK``'s (1e-3: 1 mm and 0.01 rad).
    calibration : dict, optional
        Parameters of the inner ``CalibratedIK`` (``rcond``, ``closed_form``, ``n_starts``,
        ``max_iter``); ``length_scale`` is this learner's.

    Attributes
    ----------
    calibration_ : CalibratedIK
        Layer 1, fitted.
    geometry_update_ : ndarray, shape (48,)
        Layer 2's first-order update of the calibrated parameters (0 where not identifiable).
    compliance_coef_ : ndarray, shape (90,)
        Layer 2's lumped terms (see :func:`learners.compliance.compliance_columns`), 0 without it.
    harmonic_coef_ : ndarray, shape (6, harmonics, 2)
        Layer 2's periodic joint errors: per joint and harmonic k, the sin and cos amplitudes (rad).
    correction_coef_ : ndarray, shape ((2 degree + 1)**6, 6) or None
        Layer 3's coefficients, per output: position (m), then ``length_scale`` times rotation;
        None when it is off or cross-validation left every output out.
    position_rms_, orientation_rms_ : float
        RMS training residuals of the full model, m and rad.
    payload_input_ : bool
        Whether ``predict`` takes the payload (``use_payload``): ``decomposition.evaluate`` then
        passes each query's.
    """

    _parameter_constraints: ClassVar[dict[str, list]] = {
        "nominal": [ArmGeometry],
        "compliance": ["boolean"],
        "harmonics": [NumericInterval(Integral, 0, None, closed="left")],
        "use_payload": ["boolean"],
        "correction": ["boolean"],
        "degree": [NumericInterval(Integral, 1, None, closed="left")],
        "length_scale": [NumericInterval(Real, 0, None, closed="neither")],
        "gravity": ["array-like"],
        "on_failure": [StrOptions(set(FAILURE_POLICIES))],
        "self_check_tolerance": [NumericInterval(Real, 0, None, closed="neither")],
        "calibration": [None, dict],
    }

    def __init__(
        self,
        nominal: ArmGeometry,
        *,
        compliance: bool = True,
        harmonics: int = 2,
        use_payload: bool = True,
        correction: bool = True,
        degree: int = 1,
        length_scale: float = 0.1,
        gravity: tuple[float, float, float] = tuple(GRAVITY),
        on_failure: str = "warn",
        self_check_tolerance: float = TOLERANCE,
        calibration: dict[str, Any] | None = None,
    ) -> None:
        self.nominal = nominal
        self.compliance = compliance
        self.harmonics = harmonics
        self.use_payload = use_payload
        self.correction = correction
        self.degree = degree
        self.length_scale = length_scale
        self.gravity = gravity
        self.on_failure = on_failure
        self.self_check_tolerance = self_check_tolerance
        self.calibration = calibration

    # --- learning ---------------------------------------------------------------------------------
    def fit(self, X: ArrayLike, y: ArrayLike, payload: ArrayLike | None = None) -> AdaptiveIK:
        """Learn the three layers from poses X (n, 12) observed at joints y (n, 6) rad.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Observed tool poses: position (m), then rotation row-major.
        y : array-like, shape (n, 6), rad
            The joints commanded.
        payload : array-like, shape (n,), kg, optional
            The payload carried at each sample; None: none.

        Returns
        -------
        AdaptiveIK
            self, fitted. All or nothing: if a layer fails, nothing of an earlier fit changes.
        """
        self._validate_params()
        calibration = CalibratedIK(self.nominal, length_scale=self.length_scale, **(self.calibration or {}))
        calibration.fit(X, y)  # validates X and y, naming them
        X, y = np.asarray(X, dtype=np.float64), np.asarray(y, dtype=np.float64)
        mass = self._payload(payload, len(X), self.use_payload)
        residual = self._residual(calibration.calibrated_geometry_, X, y)
        layers = Layers(
            calibration,
            ErrorModel(self.nominal),
            np.zeros(48),
            None,
            None,
            int(self.degree),
            float(self.length_scale),
            np.asarray(self.gravity, dtype=np.float64),
            bool(self.compliance),
            int(self.harmonics),
        )
        # One BLAS thread: these SVDs of a few thousand rows ran 70x slower with OpenBLAS's threads
        # on a loaded 2-core machine (1.1 s against 0.016 s for 2400 x 84) and gain nothing idle.
        with threadpool_limits(limits=1):
            if self.compliance or self.harmonics:
                layers = self._layer2(layers, y, mass, residual)
            if self.correction:  # what layers 1-2 leave
                layers = replace(layers, correction=self._layer3(y, residual - layers.delta(y, mass)))
        left = residual - layers.delta(y, mass)
        width = N_COMPLIANCE * bool(self.compliance) + 12 * int(self.harmonics)
        structured = np.zeros(width) if layers.structured is None else layers.structured
        # Every attribute at once, when nothing is left that can fail.
        vars(self).update(
            _layers=layers,
            _training=(X, y, mass),
            payload_input_=bool(self.use_payload),
            calibration_=calibration,
            geometry_update_=layers.update,
            compliance_coef_=structured[:N_COMPLIANCE] if self.compliance else np.zeros(N_COMPLIANCE),
            harmonic_coef_=structured[N_COMPLIANCE * self.compliance :].reshape(6, int(self.harmonics), 2),
            correction_coef_=layers.correction,
            position_rms_=float(np.sqrt(np.mean(np.sum(left[:, :3] ** 2, axis=1)))),
            orientation_rms_=float(np.sqrt(np.mean(np.sum(left[:, 3:] ** 2, axis=1)))) / self.length_scale,
        )
        return self

    def fit_records(self, records: Records, **context: Any) -> AdaptiveIK:
        """``fit`` on a strategy's records (``decomposition.train``; no ``context`` needed)."""
        return self.fit(records.pose.to_array(), records.joints, records.payload if self.use_payload else None)

    def partial_fit(self, X: ArrayLike, y: ArrayLike, payload: ArrayLike | None = None) -> AdaptiveIK:
        """Add samples and learn again on all of them (the first call is ``fit``)."""
        if not self.__sklearn_is_fitted__():
            return self.fit(X, y, payload)
        X_old, y_old, m_old = self._training
        X = np.vstack([X_old, np.asarray(X, dtype=np.float64)])
        y_new = np.asarray(y, dtype=np.float64)
        mass = np.concatenate([m_old, self._payload(payload, len(y_new), self.use_payload)])
        return self.fit(X, np.vstack([y_old, y_new]), mass)

    def partial_fit_records(self, records: Records) -> AdaptiveIK:
        """``partial_fit`` on a strategy's records (``decomposition.train`` on-line)."""
        return self.partial_fit(records.pose.to_array(), records.joints, records.payload if self.use_payload else None)

    @staticmethod
    def _payload(payload: ArrayLike | None, n: int, takes: bool) -> NDArray[np.float64]:
        if payload is not None and not takes:
            raise ValueError(f"payload was given to an AdaptiveIK blind to it (use_payload=False): {payload!r}")
        mass = carried_payloads(payload, n)
        return np.zeros(n) if mass is None else mass

    def _residual(self, geometry: ArmGeometry, X: NDArray, y: NDArray) -> NDArray[np.float64]:
        """Weighted pose residuals (n, 6) of the observations against a model: position (m), L rotation vector."""
        model = forward_kinematics(geometry, y)
        rotation = X[:, 3:].reshape(-1, 3, 3) @ np.swapaxes(model.rotation, 1, 2)
        turn = Rotation.from_matrix(rotation).as_rotvec()
        return np.concatenate([X[:, :3] - model.position, self.length_scale * turn], axis=1)

    def _layer2(self, layers: Layers, y: NDArray, mass: NDArray, residual: NDArray) -> Layers:
        """Layer 2: the geometry update (48,) and the structured terms, fitted jointly on the residuals.

        With both the compliance and the periodic joint terms, each group has a penalty of its own
        (``grouped_free_ridge``): one shared penalty let the periodic terms cost the compliance fit
        at 16 movements (0.00049 against 0.00009 mm on compliance 2 kg), and fitting the groups one
        after the other let the compliance terms take a share of periodic errors (0.0048 against
        1e-5 mm at 400).
        """
        identifiable = layers.calibration.identifiable_
        A = layers.geometric(y)[:, :, identifiable].reshape(-1, int(identifiable.sum()))
        columns = layers.structured_columns(y, mass)
        F = columns.reshape(-1, columns.shape[2])
        r = residual.reshape(-1)
        coef = np.zeros(F.shape[1])
        norms = np.linalg.norm(F, axis=0)
        kept = norms > 1e-12 * max(float(norms.max()), 1e-300)
        width = N_COMPLIANCE if self.compliance else 0
        # The groups' places among the kept columns; a group none of whose columns is kept drops out.
        blocks = [slice(int(kept[:start].sum()), int(kept[:stop].sum())) for start, stop in ((0, width), (width, None))]
        blocks = [b for b in blocks if b.stop > b.start]
        if kept.any():
            groups, unit = np.arange(len(r)) // 6, F[:, kept] / norms[kept]
            if len(blocks) == 1:
                w = free_ridge(A, unit, r, groups=groups)
            else:
                w = grouped_free_ridge(A, unit, r, groups, blocks)
            if w is not None:
                coef[kept] = w / norms[kept]
        update = np.zeros(48)
        update[identifiable], *_ = np.linalg.lstsq(A, r - F @ coef, rcond=None)
        return replace(layers, update=update, structured=coef)

    def _layer3(self, y: NDArray, left: NDArray) -> NDArray[np.float64] | None:
        """Layer 3's coefficients (terms, 6) on what layers 1-2 leave; None where no output gains."""
        basis = trig_basis(y, int(self.degree))
        norms = np.linalg.norm(basis, axis=0)
        coef = np.stack([loo_ridge(basis / norms, left[:, k]) for k in range(6)], axis=1) / norms[:, None]
        return coef if np.any(coef) else None

    # --- the model --------------------------------------------------------------------------------
    def predict_pose(self, joints: ArrayLike, payload: ArrayLike | None = None) -> Pose:
        """The model's tool pose at joints (n, 6) rad: the calibrated arm's, corrected.

        Parameters
        ----------
        joints : array-like, shape (n, 6), rad
        payload : array-like, shape (n,), kg, optional

        Returns
        -------
        Pose
            ``position`` (n, 3) m, ``rotation`` (n, 3, 3); ``cross_point`` the calibrated arm's.
        """
        check_is_fitted(self)
        q = np.atleast_2d(np.asarray(joints, dtype=np.float64))
        if q.ndim != 2 or q.shape[1] != 6:
            raise ValueError(f"joints must be of shape (n, 6) in rad, got shape {np.shape(joints)}")
        return self._corrected(q, self._layers.delta(q, self._payload(payload, len(q), self.payload_input_)))

    def _corrected(self, q: NDArray, delta: NDArray) -> Pose:
        """The calibrated arm's pose at joints q (n, 6) rad moved by the weighted correction delta (n, 6)."""
        base = forward_kinematics(self.calibration_.calibrated_geometry_, q)
        turn = rotation_from_rotvec(delta[:, 3:] / self.length_scale)
        return Pose(base.position + delta[:, :3], turn @ base.rotation, base.cross_point)

    def predict(
        self,
        X: ArrayLike,
        payload: ArrayLike | None = None,
        q_hint: ArrayLike | None = None,
        return_residual: bool = False,
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad that put the corrected model at poses X (n, 12).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Query poses: position (m), then rotation row-major.
        payload : array-like, shape (n,), kg, optional
            The payload each answer is for.
        q_hint : array-like, shape (n, 6), rad, optional
            A guess of each answer (the previous one along a path), as ``CalibratedIK``'s.
        return_residual : bool
            Also return each answer's self-check by this model (m, ``decomposition.pose_misfit``).

        Returns
        -------
        joints : ndarray, shape (n, 6), rad
        residual : ndarray, shape (n,), m
            Only with ``return_residual``.
        """
        answered = fast_answers(self, X, payload, q_hint)  # a valid query in one compiled call
        if answered is None:
            check_is_fitted(self)
            X = pose_queries(self.calibration_, X)  # CalibratedIK.predict's checks, naming the arguments
            hint = check_hint(q_hint, len(X), 6, self.nominal.joint_limits)
            mass = self._payload(payload, len(X), self.payload_input_)
            answered = corrected_answers(self, X, hint, mass)
        joints, residual = answered
        joints = apply_failure_policy(
            joints, residual, float(self.self_check_tolerance), self.on_failure, type(self).__name__
        )
        return (joints, residual) if return_residual else joints

    def outside(self, X: ArrayLike) -> NDArray[np.bool_]:
        """Whether each query pose (n, 12) is outside the training data (``CalibratedIK.outside``)."""
        check_is_fitted(self)
        return self.calibration_.outside(X)

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "calibration_")

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = False
        tags.target_tags.multi_output = True
        tags.target_tags.required = True
        return tags
