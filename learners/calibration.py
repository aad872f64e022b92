"""``CalibratedIK``: model-based kinematic calibration, the baseline practitioners pick over a learned IK.

The nominal arm plus a small rigid error at every fixed transform of its chain is identified
from (pose, joints) pairs by nonlinear least squares; inverse kinematics is then solved on the
calibrated model, started from the nominal arm's closed form where it has one.
"""

from __future__ import annotations

from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import Tags
from sklearn.utils.validation import check_is_fitted

from decomposition import Records, TrainingRange
from decomposition.self_check import pose_misfit
from decomposition.validation import check_hint, pose_queries, pose_training_data
from ik_env import ArmGeometry, ChainGeometry, Pose, as_joints, forward_kinematics, geodesic_angle
from ik_env.closed_form import OPWStructure
from ik_env.offset_closed_form import ParallelAxesStructure
from learners._calibrated_fast import compiled_answers
from learners._calibrated_model import (
    bounded_refinement,
    features,
    features_and_jacobian,
    identify,
)
from learners._calibrated_search import INSET, SOLVED, multi_start_answers
from learners._error_model import PARAMETER_NAMES
from learners._search import NumericInterval, levenberg_marquardt
from learners._solutions import CalibratedSolutions

__all__ = ["PARAMETER_NAMES", "CalibratedIK"]


class CalibratedIK(CalibratedSolutions, RegressorMixin, BaseEstimator):
    """Inverse kinematics on a calibrated model of the arm: kinematic calibration, then model-based IK.

    A learner like :class:`decomposition.DirectIK` (poses X (n, 12), joints y (n, 6) rad, and
    ``fit_records`` / ``partial_fit_records``: a ``decomposition.RecordLearner``), so it trains with
    the ``"standard"`` strategy and is evaluated like any learner.

    Parameters
    ----------
    nominal : ArmGeometry
        The arm's nominal description (``ik_env.DHGeometry``, ``ModifiedDHGeometry``,
        ``OPWGeometry``, ``ChainGeometry``); its joint limits bound every answer.
    length_scale : float > 0, m/rad
        Weight of the orientation residuals: rotation errors (rad) count as position errors of
        this length. The ratio of the position noise to the orientation noise makes the fit a
        maximum-likelihood one (0.1 m: 0.1 mm and 1 mrad).
    rcond : float in (0, 1)
        Relative threshold of identifiability (Notes): singular values of the scaled
        identification Jacobian below ``rcond`` times the largest are unidentifiable directions,
        and as many parameters are held at nominal.
    closed_form : bool
        Start each IK search from the nominal arm's closed-form solutions where it has one (OPW
        arms, the PUMA 560 among them); otherwise, and always after those, from training samples.
    n_starts : int >= 1
        Searches started from training samples (the nearest in pose, then ones with joints apart
        from the starts before) for a query not yet solved.
    max_iter : int >= 1
        Levenberg-Marquardt iterations per IK search.

    Attributes
    ----------
    parameters_ : ndarray, shape (48,)
        The identified errors in the order of :data:`PARAMETER_NAMES` (rad and m); exactly 0
        for the parameters held at nominal.
    standard_errors_ : ndarray, shape (48,)
        Their standard errors, from the Jacobian at the solution and the residual variance; 0
        for those held at nominal, NaN with fewer equations than identified parameters.
    identifiable_ : ndarray of bool, shape (48,)
        The parameters estimated (the others are held at nominal).
    identified_ : dict of str to (float, float)
        ``name -> (estimate, standard error)`` for the estimated parameters, e.g.
        ``identified_["joint_offset[1]"]``, ``identified_["tool.tz"]``.
    rank_ : int
        Number of identifiable parameters (30 for a general 6R arm measured in full pose on
        varied joints: ``4 R + 2 P + 6``).
    condition_number_ : float
        Condition number of the column-scaled identification Jacobian of the identifiable
        parameters, at nominal.
    singular_values_ : ndarray, shape (48,)
        Singular values of the column-scaled identification Jacobian of all 48, at nominal,
        descending: the redundant directions' are rounding (1e-16 of the largest).
    position_rms_, orientation_rms_ : float
        RMS residuals at the solution, m (norm per sample) and rad.
    calibrated_geometry_ : ChainGeometry
        The calibrated model as an arm description: ``ik_env.forward_kinematics`` takes it.
    closed_form_ : OPWStructure, ParallelAxesStructure or None
        The nominal arm's closed form (:func:`ik_env.nominal_closed_form`) when ``closed_form`` and it
        has one: an OPW arm, or one with axes 2 to 4 parallel and axes 5 and 6 crossing (the UR family).
    movements_ : int
        Samples (movements) learned from.
    training_range_, joint_low_, joint_high_ : decomposition.TrainingRange, ndarray (6,) rad
        The training joints' box and positions (:meth:`outside` as for ``DirectIK``); answers are
        not clipped to the box: the model holds beyond the training data, the joint limits bound.

    Notes
    -----
    Error model: a local product-of-exponentials model (Chen, Yang, Tan & Yeo, "Local POE model
    for robot kinematic calibration", Mech. Mach. Theory 36, 2001). Every fixed transform of the
    nominal chain (:mod:`ik_env.chain`: base, five links, flange with tool) is followed by an error
    transform of three translations (m) and a rotation vector (rad), and each joint gets an
    encoder offset: 48 parameters, none singular where DH is (parallel consecutive axes such as
    the PUMA's joints 2 and 3), and complete: any 6R chain near the nominal one is exactly some
    value of them. Only 30 combinations act on the tool pose (Everett, Driels & Mooring,
    "Kinematic modelling for robot calibration", ICRA 1987: ``4 R + 2 P + 6``); each joint's
    turn and slide along its axis can be traded between the transforms before and after it.

    Identifiability: at the nominal parameters, the identification Jacobian of the training
    joints (all 48 columns, each scaled to unit norm) is decomposed by SVD. Its singular values
    below ``rcond`` times the largest are the unidentifiable directions; as many parameters as
    there are identifiable ones are estimated, the others held exactly at nominal (0). Which
    ones: subset selection on the identifiable right singular vectors (Golub, Klema & Stewart,
    1976), QR with column pivoting that keeps the columns farthest from dependence, weighted to
    prefer encoder offsets, then the tool, then the link and base errors other than their
    ``tz, rz`` (the turn and slide along the next joint's axis, which a DH table does without).
    The kept set is a base parameter set in the sense of Khalil & Dombre, "Modeling,
    Identification and Control of Robots" (2002): it represents every other parameter with
    small coefficients, so the fit in its span reaches any nearby arm (choosing the kept set by
    order alone would, on the PUMA, trade the wrist's distance along axis 4 for turns of joint
    3 of 1/a_3 = 49 rad per m), and the estimates mean what their names say. ``rank_``,
    ``condition_number_`` and ``singular_values_`` report the analysis; joints held still in
    the training data, or too few samples, show as a lower rank, never as drifting parameters.

    Fit: ``scipy.optimize.least_squares`` (Levenberg-Marquardt, analytic Jacobian) on the
    residuals of position (m) and ``length_scale`` times the rotation vector of ``R_measured
    R_model^T``, from the nominal arm. With noise sigma per weighted residual the calibrated
    model's pose errors have RMS about ``sigma sqrt(rank / equations)`` per coordinate at the
    training joints (the least-squares floor); :meth:`pose_covariance` gives them at any joints.

    IK (``predict``): where the nominal arm has a closed form (Brandstötter, Angerer & Hofbaur
    2014 for spherical wrists, see :mod:`ik_env.closed_form`; the UR family's offset wrists, see
    :mod:`ik_env.offset_closed_form`; eight solutions per pose), its solutions are ordered:
    reachable and inside the joint limits first, then inside the box of the training joints (or
    least beyond it), then nearest a training sample's joints, so the training data's
    configuration branch comes first; each is then corrected twice for the calibrated model (the
    nominal arm is asked for the pose that puts the calibrated one at the query, given their
    difference at the last answer; the compiled kernel corrects a branch only when its search
    comes, as the order is the nominal solutions'). These (a solution beyond a joint limit in
    every turn once from each side of the gap, each start moved inside the limits by 1% of the
    range), then the joints of training samples near the query in pose (``n_starts``, apart from
    each other), start Levenberg-Marquardt searches on the calibrated model, inside the nominal
    joint limits, until one reaches the pose (1e-10 m) within the training joints' box widened by
    a quarter. A query no start reaches gets a bounded trust-region solve from its best answer;
    one whose position lies beyond the calibrated model's reach sphere (the base frame's origin,
    the sum of its link and tool lengths: :func:`learners._calibrated_model.reach_sphere`) cannot be
    reached by any start, and is searched from the first closed-form start and the nearest
    training sample only, unrefined (0.4 ms compiled, 65 ms numpy, where the full search took about
    1 s: ``benchmarks/bench_latency.py``): its residual (``return_residual``) says by how much it misses.
    Measured from 12 noise-free movements: every query of the PUMA's ``paper-psom`` and the OPW
    arms' reference boxes answered to 1e-10 mm; over the whole joint ranges, 11 of 48000 queries
    (next to a joint limit, or with the wrist centre near axis 1) end at a local minimum, worst
    3.7 mm. Without a closed form (``closed_form=False``, or chains of neither structure such as
    the CRX and the GoFa) the starts are the training samples only: exact on the reference boxes,
    less sure on wide ones.

    Where numba imports and the nominal arm has the OPW closed form, ``predict`` and ``predict_all``
    run these searches in compiled kernels (``learners._calibrated_fast``; ``PUMA_IK_COMPILED=0``
    keeps numpy): the same steps, answers equal to the numpy path's to 1e-9 rad
    (``tests/test_adaptive_compiled.py``), about 0.1 ms a single query on the PUMA 560
    (``benchmarks/bench_predict_all.py``).
    """

    _parameter_constraints: ClassVar[dict[str, list]] = {
        "nominal": [ArmGeometry],
        "length_scale": [NumericInterval(Real, 0, None, closed="neither")],
        "rcond": [NumericInterval(Real, 0, 1, closed="neither")],
        "closed_form": ["boolean"],
        "n_starts": [NumericInterval(Integral, 1, None, closed="left")],
        "max_iter": [NumericInterval(Integral, 1, None, closed="left")],
    }

    parameters_: NDArray[np.float64]
    standard_errors_: NDArray[np.float64]
    identifiable_: NDArray[np.bool_]
    identified_: dict[str, tuple[float, float]]
    rank_: int
    condition_number_: float
    singular_values_: NDArray[np.float64]
    position_rms_: float
    orientation_rms_: float
    calibrated_geometry_: ChainGeometry
    closed_form_: OPWStructure | ParallelAxesStructure | None
    movements_: int

    def __init__(
        self,
        nominal: ArmGeometry,
        *,
        length_scale: float = 0.1,
        rcond: float = 1e-6,
        closed_form: bool = True,
        n_starts: int = 8,
        max_iter: int = 100,
    ) -> None:
        self.nominal = nominal
        self.length_scale = length_scale
        self.rcond = rcond
        self.closed_form = closed_form
        self.n_starts = n_starts
        self.max_iter = max_iter

    # --- learning ---------------------------------------------------------------------------------
    def fit(self, X: ArrayLike, y: ArrayLike) -> CalibratedIK:
        """Identify the arm from poses X (n, 12) observed at joints y (n, 6) rad; forgets earlier fits."""
        self._validate_params()
        X, y = pose_training_data(self, X, y, reset=True)
        fitted = self._identify(X, y, start=np.zeros(48))
        self._set(fitted, TrainingRange.of(y, X[:, :3]), movements=len(X))
        return self

    def fit_records(self, records: Records, **context: Any) -> CalibratedIK:
        """``fit`` on the poses and joints of a strategy's records (``decomposition.train``; no ``context`` needed)."""
        return self.fit(records.pose.to_array(), records.joints)

    def partial_fit(self, X: ArrayLike, y: ArrayLike) -> CalibratedIK:
        """Add samples and identify again on all of them, from the current estimate (the first call is ``fit``).

        All or nothing: if it fails, every fitted attribute stays as it was.
        """
        if not self.__sklearn_is_fitted__():
            return self.fit(X, y)
        self._validate_params()
        X, y = pose_training_data(self, X, y, reset=False)
        fitted = self._identify(np.vstack([self._X, X]), np.vstack([self._joints, y]), start=self.parameters_)
        self._set(fitted, self.training_range_.extended(y, X[:, :3]), movements=self.movements_ + len(X))
        return self

    def partial_fit_records(self, records: Records) -> CalibratedIK:
        """``partial_fit`` on the poses and joints of a strategy's records (``decomposition.train`` on-line)."""
        return self.partial_fit(records.pose.to_array(), records.joints)

    def _identify(self, X: NDArray, y: NDArray, start: NDArray) -> dict[str, Any]:
        settings = {name: getattr(self, name) for name in ("length_scale", "rcond", "closed_form")}
        return identify(self.nominal, X, y, start, **settings)

    def _set(self, fitted: dict[str, Any], training: TrainingRange, movements: int) -> None:
        """Set every fitted attribute at once, when nothing is left that can fail."""
        vars(self).update(
            fitted,
            training_range_=training,
            joint_low_=training.joint_low,
            joint_high_=training.joint_high,
            movements_=movements,
        )

    # --- the calibrated model -----------------------------------------------------------------
    def pose_covariance(self, joints: ArrayLike) -> NDArray[np.float64]:
        """Covariance of the calibrated model's tool pose at ``joints`` from the parameters' uncertainty.

        Parameters
        ----------
        joints : array-like, shape (6,) or (n, 6), rad

        Returns
        -------
        ndarray, shape (n, 6, 6)
            Over the position (m) and the orientation error as a world rotation vector (rad): the
            pose errors to expect of the answers, sensor noise propagated through the fit.
        """
        check_is_fitted(self)
        q = as_joints(joints, "joints")
        _, _, J = self._model.pose_jacobian(self.parameters_, q)
        G = J[:, :, self._estimated]
        return G @ self._covariance @ np.swapaxes(G, 1, 2)

    def predict_pose(self, joints: ArrayLike) -> Pose:
        """The calibrated model's tool pose at ``joints`` (n, 6) rad: ``ik_env.Pose`` (m, rotations)."""
        check_is_fitted(self)
        return forward_kinematics(self.calibrated_geometry_, as_joints(joints, "joints"))

    def _forward(self, q: NDArray) -> tuple[NDArray, NDArray]:
        return features_and_jacobian(self.calibrated_geometry_, q, float(self.length_scale))

    # --- answering ------------------------------------------------------------------------------
    def predict(
        self, X: ArrayLike, q_hint: ArrayLike | None = None, return_residual: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad that put the calibrated model at poses X (n, 12), inside the joint limits.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        q_hint : array-like, shape (n, 6), rad, optional
            A guess of each answer, such as the previous answer in a control loop. A search starts
            there first (moved inside the joint limits as every start is); where it reaches the
            pose, its answer is the one returned, on the hint's branch whichever branch the
            training data took. A query it leaves unsolved is answered as without a hint.
        return_residual : bool
            Also return each answer's self-check by the calibrated model.

        Returns
        -------
        joints : ndarray, shape (n, 6), rad
        residual : ndarray, shape (n,), m
            Only with ``return_residual``: ``decomposition.self_check.pose_misfit`` of the
            calibrated model's pose at the answer against the query, the larger of the position
            misfit (m) and 0.1 m/rad times the orientation misfit (rad).
        """
        X = pose_queries(self, X)
        hint = check_hint(q_hint, len(X), 6, self.nominal.joint_limits)
        targets = features(X, float(self.length_scale))
        low, high = self.nominal.joint_limits[:, 0], self.nominal.joint_limits[:, 1]
        # A start beyond a limit begins just inside it: one on the limit stops at a minimum there.
        inset = INSET * (high - low)
        # The compiled kernel answers what it can (learners._calibrated_fast); numpy the rows left.
        joints, rest, refine, cost = compiled_answers(self, X, hint)
        if len(refine):
            searched = (targets[refine], joints[refine], cost[refine], low, high)
            joints[refine] = bounded_refinement(self._forward, *searched, solved=SOLVED)
        if hint is not None and len(rest):
            start = np.clip(hint[rest], low + inset, high - inset)
            s, cost = levenberg_marquardt(self._forward, targets[rest], start, low, high, **self._lm())
            reached = np.sqrt(cost) <= SOLVED
            joints[rest[reached]], rest = s[reached], rest[~reached]
        if len(rest):
            joints[rest] = multi_start_answers(self, targets[rest], X[rest], low, high, inset)
        if not return_residual:
            return joints
        reached_pose = forward_kinematics(self.calibrated_geometry_, joints)
        position = np.linalg.norm(reached_pose.position - X[:, :3], axis=1)
        return joints, pose_misfit(position, geodesic_angle(reached_pose.rotation, X[:, 3:].reshape(-1, 3, 3)))

    def _lm(self) -> dict[str, Any]:
        """The Levenberg-Marquardt settings of every IK search."""
        return {"max_iter": int(self.max_iter), "tol": 1e-13}

    def outside(self, X: ArrayLike) -> NDArray[np.bool_]:
        """Whether each pose (n, 12) lies outside what the learner was trained on, shape (n,).

        True where the position is farther from every training position than half the diagonal of
        their extent (on-line, of every sample learned from), as for ``decomposition.DirectIK``.
        The answers are not clipped for it: the calibrated model holds beyond its training data.
        """
        return self.training_range_.outside(pose_queries(self, X)[:, :3])

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "parameters_")

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = False
        tags.target_tags.multi_output = True
        return tags
