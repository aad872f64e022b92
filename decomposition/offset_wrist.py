"""``OffsetWristIK``: the decomposition for any 6R arm, offset wrists included (the UR family, CRX, GoFa).

The paper's decomposition needs the wrist centre: a point fixed in the flange whose position
depends on the arm joints alone. Offset wrists have none. What every 6R arm does have is the
split of its forward kinematics into the two halves of the chain,

    T(theta, nu) = A(theta) B(nu) = F(theta) T_0^-1 G(nu),

with F(theta) = T(theta, nu') the poses of movements holding the wrist at nu', G(nu) =
T(theta_0, nu) those of movements holding the arm at theta_0, and T_0 = T(theta_0, nu'): two
3-joint components, each a whole pose, learned from the partially overlapped strategy's two
phases exactly as the paper's Omega_0 and phi_0 are, and exact whatever the wrist.

Two ways to learn them:

- ``estimator=None``: each half is linear in the 27 products of {1, cos, sin} of its joints
  (:mod:`decomposition._product_model`), 648 coefficients in all against the 729 x 12 of the
  direct basis. Fitted by Gauss-Newton on the bilinear product, from any movements (held ones
  or arbitrary ones, on-line too), starting from and pulled towards the nominal arm, so that
  below 54 movements the data's free directions keep the nominal's values. Inverted by
  Levenberg-Marquardt from the nominal arm's closed form where it has one (OPW arms, the UR
  family), the best pairs of stored halves, the nearest stored movements and ``q_hint``.
- any regressor: F and G are learned by it (cloned) from the held movements; an answer is the
  pair (theta_i, nu_j) of training halves whose product is nearest the query
  (:class:`decomposition._offset_search.PairSearch`): n_arm + n_wrist movements cover
  n_arm x n_wrist poses. Nearest with positions and rotations standardised, as ``DirectIK``
  standardises its inputs: one scale for the positions, one for the rotation entries (their
  mean standard deviations over the training poses).

On-line (``partial_fit_records``, exact mode), each movement's prediction residual is judged by
a ``ChangeDetector`` before it is learned; when it fires, the stored movements are forgotten and
the model is refitted from the new ones, pulled towards the model before the change.
"""

from __future__ import annotations

import copy
from numbers import Integral, Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import clone
from sklearn.utils._param_validation import Interval, StrOptions

from decomposition._base import REGRESSOR, PoseRegressor
from decomposition._offset_search import WEIGHTS, PairSearch, StoredStarts, levenberg_marquardt
from decomposition._product_model import Leverage, ProductModel, homogeneous_blocks, pose_rows
from decomposition.change import ChangeDetector
from decomposition.records import Records
from decomposition.self_check import FAILURE_POLICIES, TOLERANCE, apply_failure_policy, pose_misfit
from decomposition.validation import check_hint, vector
from ik_env import ArmGeometry, geodesic_angle, nominal_closed_form, project_to_so3

__all__ = ["OffsetWristIK"]

_CANDIDATES = 256  # newest distinct halves of each kind that the exact mode's pair search starts from


def _misfit(reached: NDArray[np.float64], targets: NDArray[np.float64]) -> NDArray[np.float64]:
    """Self-check residual (n,) m of reached blocks (n, 3, 4) against target blocks."""
    position = np.linalg.norm(reached[:, :, 3] - targets[:, :, 3], axis=1)
    return pose_misfit(position, geodesic_angle(project_to_so3(reached[:, :, :3]), targets[:, :, :3]))


class OffsetWristIK(PoseRegressor):
    """Inverse kinematics of any 6R arm from two learned halves of its forward kinematics.

    Parameters
    ----------
    estimator : regressor or None
        None: each half in the 27-term kinematic basis, fitted jointly (exact). Otherwise any
        object with ``fit(X, y)`` and ``predict(X)``, cloned for each half (3 joints -> 12 pose
        entries) and fitted on the held movements of the partially overlapped strategy.
    nominal : ArmGeometry or None
        The robot's nominal description; None takes the one ``train`` gives. The exact mode
        starts from it (and ``fit(X, y)`` needs it).
    theta0, nu_ref : array-like, shape (3,), rad, or None
        The references the strategies hold (None: the workspace centre's halves).
    memory : int >= 60
        Exact mode: the movements kept and fitted on (spread over a fit's records; on-line the newest).
    change_threshold : float > 0 or None
        Exact mode, on-line: forget on a prediction residual above this many noise standard
        deviations (``decomposition.change``); None never forgets.
    n_starts : int >= 1
        Exact mode: best pairs of stored halves that start searches, beside the closed form's.
    on_failure : {"warn", "raise", "nan"}
        What ``predict`` does with answers whose self-check exceeds ``self_check_tolerance``.
    self_check_tolerance : float > 0, m
        The self-check residual above which an answer fails (1e-3: 1 mm and 0.01 rad).

    Attributes
    ----------
    model_ : ProductModel
        Exact mode: the fitted halves.
    arm_, wrist_ : regressor
        Regressor mode: the fitted halves F (theta -> pose) and G (nu -> pose).
    structure_ : str
        The arm structure found in the nominal arm, which decides the IK's starts:
        ``"spherical wrist (OPW closed form)"``, ``"parallel axes 2-4, axes 5 and 6 crossing
        (closed form)"``, or ``"general 6R (starts from stored movements only)"``.
    changes_ : list of int
        On-line: the movements (counted from the first fit) at which a change was detected.
    movements_ : int
        Movements learned from.
    """

    _parameter_constraints: dict = {  # noqa: RUF012 - sklearn's convention
        "estimator": REGRESSOR,
        "nominal": [None, ArmGeometry],
        "theta0": [None, "array-like"],
        "nu_ref": [None, "array-like"],
        "memory": [Interval(Integral, 60, None, closed="left")],
        "change_threshold": [None, Interval(Real, 0, None, closed="neither")],
        "n_starts": [Interval(Integral, 1, None, closed="left")],
        "on_failure": [StrOptions(set(FAILURE_POLICIES))],
        "self_check_tolerance": [Interval(Real, 0, None, closed="neither")],
    }

    def __init__(
        self,
        estimator: Any = None,
        *,
        nominal: ArmGeometry | None = None,
        theta0: ArrayLike | None = None,
        nu_ref: ArrayLike | None = None,
        memory: int = 1000,
        change_threshold: float | None = 8.0,
        n_starts: int = 4,
        on_failure: str = "warn",
        self_check_tolerance: float = TOLERANCE,
    ) -> None:
        self.estimator = estimator
        self.nominal = nominal
        self.theta0 = theta0
        self.nu_ref = nu_ref
        self.memory = memory
        self.change_threshold = change_threshold
        self.n_starts = n_starts
        self.on_failure = on_failure
        self.self_check_tolerance = self_check_tolerance

    cross_point = "nominal"
    """The strategies spend no movements on a cross-point: it needs none."""

    def references(self, default: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """theta_0 and nu' (3,) rad: the parameters where given, else the halves of ``default`` (6,) rad.

        Parameters
        ----------
        default : array-like, shape (6,), rad
            The workspace centre (``train``).

        Returns
        -------
        theta0, nu_ref : ndarray, shape (3,), rad
        """
        default = vector("default", default, 6)
        theta0 = default[:3] if self.theta0 is None else vector("theta0", self.theta0, 3)
        nu_ref = default[3:] if self.nu_ref is None else vector("nu_ref", self.nu_ref, 3)
        return theta0, nu_ref

    # --- fitting ----------------------------------------------------------------------------------
    def fit(self, X: ArrayLike, y: ArrayLike) -> OffsetWristIK:
        """Learn from arbitrary (pose, joints) samples (exact mode; needs ``nominal``).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Observed poses: position (m), then rotation row-major.
        y : array-like, shape (n, 6), rad
            The joints that produced them.

        Returns
        -------
        self

        Raises
        ------
        ValueError
            In regressor mode (its halves learn from held movements: ``train`` with the
            partially overlapped strategy), or without ``nominal``.
        """
        self._check_params()
        X, y = self._validate_training(X, y, reset=True)
        if self.estimator is not None:
            raise ValueError(
                "OffsetWristIK with a regressor learns its two halves from movements that hold the arm and the "
                "wrist: train it with strategy='partially-overlapped' (fit_records), not fit(X, y)"
            )
        return self._fit_exact(y, pose_rows(X), self._nominal(None))

    def fit_records(
        self, records: Records, *, reference: ArrayLike | None = None, nominal_geometry: ArmGeometry | None = None
    ) -> OffsetWristIK:
        """Learn from a strategy's records, forgetting what was learned before.

        Parameters
        ----------
        records : Records
        reference : array-like, shape (6,), rad, optional
            The (theta_0, nu') the held movements held.
        nominal_geometry : ArmGeometry, optional
            The robot's nominal description (used where ``nominal`` is None).

        Returns
        -------
        self
        """
        self._check_params()
        X, y = self._validate_training(records.pose.to_array(), records.joints, reset=True)
        nominal = self._nominal(nominal_geometry)
        if self.estimator is None:
            return self._fit_exact(y, pose_rows(X), nominal)
        return self._fit_halves(records, X, y, reference, nominal)

    def _nominal(self, given: ArmGeometry | None) -> ArmGeometry:
        nominal = self.nominal if self.nominal is not None else given
        if not isinstance(nominal, ArmGeometry):
            raise ValueError(
                "OffsetWristIK needs the robot's nominal description: nominal=ArmGeometry, or train(...) "
                f"which hands over the robot's; got {nominal!r}"
            )
        return nominal

    def _describe(self, nominal: ArmGeometry) -> None:
        self.nominal_ = nominal
        self.closed_form_ = nominal_closed_form(nominal)
        if self.closed_form_ is None:
            self.structure_ = "general 6R (starts from stored movements only)"
        elif nominal.has_cross_point:
            self.structure_ = "spherical wrist (OPW closed form)"
        else:
            self.structure_ = "parallel axes 2-4, axes 5 and 6 crossing (closed form)"

    def _fit_exact(self, joints: NDArray, poses: NDArray, nominal: ArmGeometry) -> OffsetWristIK:
        prior = ProductModel.of_geometry(nominal)
        kept = np.unique(np.linspace(0, len(joints) - 1, min(len(joints), self.memory)).astype(int))  # all phases
        joints, poses = joints[kept], poses[kept]
        model, _ = prior.fitted(joints, poses, WEIGHTS)
        self._describe(nominal)
        self.model_, self.prior_ = model, prior
        self._joints, self._poses = joints.copy(), poses.copy()
        self._leverage = Leverage(model, joints, WEIGHTS)
        self._stored = StoredStarts(model.arm_at, model.wrist_at, self._joints, self._poses, _CANDIDATES)
        self.detector_ = ChangeDetector()
        self.changes_: list[int] = []
        self.movements_ = len(joints)
        return self

    def _fit_halves(
        self, records: Records, X: NDArray, y: NDArray, reference: ArrayLike | None, nominal: ArmGeometry
    ) -> OffsetWristIK:
        arm_rows, wrist_rows = records.held == "wrist", records.held == "arm"
        if not arm_rows.any() or not wrist_rows.any():
            raise ValueError(
                "OffsetWristIK with a regressor needs movements holding the wrist at nu' and movements holding "
                f"the arm at theta_0 (strategy='partially-overlapped'); got {arm_rows.sum()} and {wrist_rows.sum()}"
            )
        centre = np.concatenate([y[wrist_rows][0, :3], y[arm_rows][0, 3:]])  # theta_0 and nu' as held
        theta0, nu_ref = self.references(centre if reference is None else reference)
        records.check_held(theta0, nu_ref)
        arm = clone(self.estimator).fit(y[arm_rows, :3], X[arm_rows])
        wrist = clone(self.estimator).fit(y[wrist_rows, 3:], X[wrist_rows])
        self._describe(nominal)
        self.arm_, self.wrist_ = arm, wrist
        theta, nu = y[arm_rows, :3], y[wrist_rows, 3:]
        T0 = self._half(wrist, nu_ref[None])[0]
        self._arm_halves = self._half(arm, theta) @ np.linalg.inv(T0)  # A_i = F(theta_i) T_0^-1
        self._wrist_halves = self._half(wrist, nu)  # B_j = G(nu_j)
        self._theta, self._nu = theta, nu
        scale = np.mean(np.std(X[:, :3], axis=0)) / max(np.mean(np.std(X[:, 3:], axis=0)), 1e-12)  # m
        self._search = PairSearch(self._arm_halves, self._wrist_halves, np.array([scale] * 3 + [1.0]))
        self.movements_ = len(y)
        return self

    @staticmethod
    def _half(regressor: Any, joints: NDArray) -> NDArray[np.float64]:
        """A fitted half's poses (n, 4, 4) at its joints (n, 3) rad, rotations projected onto SO(3)."""
        predicted = np.asarray(regressor.predict(joints), dtype=np.float64)
        blocks = pose_rows(predicted)
        blocks[:, :, :3] = project_to_so3(blocks[:, :, :3])
        return homogeneous_blocks(blocks)

    def partial_fit_records(self, records: Records) -> OffsetWristIK:
        """Learn new movements on-line (exact mode), each judged by the change detector first.

        Parameters
        ----------
        records : Records

        Returns
        -------
        self

        Raises
        ------
        ValueError
            In regressor mode, which learns only from ``fit_records``.
        """
        if not hasattr(self, "movements_"):
            return self.fit_records(records)
        if self.estimator is not None:
            raise ValueError("OffsetWristIK with a regressor learns from fit_records only (no on-line updates)")
        self._check_params()
        X, y = self._validate_training(records.pose.to_array(), records.joints, reset=False)
        poses = pose_rows(X)
        predicted = self.model_.pose(y)
        leverage = self._leverage.at(y)
        # All or nothing: the detector, the changes and the memory are kept only once the refit succeeded.
        detector, changes, first_kept = copy.deepcopy(self.detector_), list(self.changes_), 0
        stored_joints, stored_poses = self._joints, self._poses
        for i in range(len(y)):
            error = predicted[i] - poses[i]
            mean_square = np.array([np.mean(error[:, 3] ** 2), np.mean(error[:, :3] ** 2)])
            if detector.observe(mean_square, leverage[i], self.change_threshold):
                changes.append(self.movements_ + i)
                first_kept, stored_joints, stored_poses = i, np.empty((0, 6)), np.empty((0, 3, 4))
                # Until the new movements determine the model, nothing is judged (leverage 1 / lambda).
                leverage[i:] = np.inf
        joints = np.vstack([stored_joints, y[first_kept:]])[-self.memory :]
        kept = np.concatenate([stored_poses, poses[first_kept:]])[-self.memory :]
        model, _ = self.model_.fitted(joints, kept, WEIGHTS)
        leverage_model = Leverage(model, joints, WEIGHTS)
        stored = StoredStarts(model.arm_at, model.wrist_at, joints, kept, _CANDIDATES)
        self.model_, self._leverage, self.detector_, self.changes_ = model, leverage_model, detector, changes
        self._joints, self._poses, self._stored = joints, kept, stored
        self.movements_ += len(y)
        return self

    # --- answering --------------------------------------------------------------------------------
    def predict(
        self, X: ArrayLike, q_hint: ArrayLike | None = None, return_residual: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad for poses X (n, 12).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        q_hint : array-like, shape (n, 6), rad, optional
            Exact mode: a first start for each search (the previous answer in a control loop).
        return_residual : bool
            Also return each answer's self-check: the misfit of the learned halves' pose at the
            answer to the query (m, with 0.01 rad counted as 1 mm).

        Returns
        -------
        joints : ndarray, shape (n, 6), rad
        residual : ndarray, shape (n,), m
            With ``return_residual``.
        """
        X = self._validate_query(X)
        hint = check_hint(q_hint, len(X), 6)
        targets = pose_rows(X)
        if self.estimator is None:
            joints, reached = self._search_exact(targets, hint)
        else:
            arm, wrist = self._search.nearest(homogeneous_blocks(targets))
            arm, wrist = arm[:, 0], wrist[:, 0]
            joints = np.hstack([self._theta[arm], self._nu[wrist]])
            reached = (self._arm_halves[arm] @ self._wrist_halves[wrist])[:, :3]
        residual = _misfit(reached, targets)
        joints = apply_failure_policy(joints, residual, self.self_check_tolerance, self.on_failure, type(self).__name__)
        return (joints, residual) if return_residual else joints

    def _starts(self, targets: NDArray, hint: NDArray | None) -> NDArray[np.float64]:
        """Search starts (n, s, 6) rad: the hint, the closed form's eight, stored pairs, stored movements."""
        starts = [] if hint is None else [hint[:, None]]
        if self.closed_form_ is not None:
            solutions, _ = self.closed_form_.solve(targets[:, :, 3], targets[:, :, :3])
            starts.append(solutions)
        starts.append(self._stored.starts(homogeneous_blocks(targets), int(self.n_starts)))
        return np.concatenate(starts, axis=1)

    def _search_exact(self, targets: NDArray, hint: NDArray | None) -> tuple[NDArray, NDArray]:
        starts = self._starts(targets, hint)
        n, s = starts.shape[:2]
        q, cost = levenberg_marquardt(self.model_.pose_and_jacobian, starts.reshape(-1, 6), np.repeat(targets, s, 0))
        q, cost = q.reshape(n, s, 6), cost.reshape(n, s)
        # Whole turns towards the middle of the limits; then the best fit, a tie (rounding) going to
        # the first start inside the limits.
        low, high = self.nominal_.joint_limits[:, 0], self.nominal_.joint_limits[:, 1]
        middle = (low + high) / 2.0
        q = q + 2.0 * np.pi * np.round((middle - q) / (2.0 * np.pi))
        inside = np.all((q >= low) & (q <= high), axis=2)
        settled = cost <= np.min(cost, axis=1, keepdims=True) * 4.0 + 1e-20
        best = np.argmax(settled & inside, axis=1)
        best = np.where((settled & inside).any(axis=1), best, np.argmin(cost, axis=1))
        joints = q[np.arange(n), best]
        return joints, self.model_.pose(joints)

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "movements_")
