"""``DecomposedIK``: the paper's decomposition of the IK into four 3-input component learners.

Poses X (n, 12) (position in m, then the rotation row-major) map to joints (n, 6) rad, with
theta = joints 1-3 and nu = joints 4-6 (paper Sec. II, Table I):

- tau: X* -> theta, the position IK of the cross-point X* = X - DeltaX(Omega);
- Omega_0: theta -> rotation taking the gripper's orientation at (theta, nu) to (theta_0, nu);
- phi_0: Omega -> nu, the orientation IK with theta frozen at theta_0;
- phi_0^-1: nu -> Omega, its forward, which the fully overlapped (on-line) scheme needs.

Operation (Fig. 7): theta = tau(X - Omega t); nu = phi_0(Omega_0(theta) Omega).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from decomposition._base import PoseRegressor, split_poses
from decomposition._compiled import compiled_answer, numpy_answer
from decomposition._decomposed_params import CONSTRAINTS, CROSS_POINTS
from decomposition._decomposed_solutions import SolutionQueries
from decomposition._fast import KernelCache
from decomposition._fitting import COMPONENTS
from decomposition._update import update_decomposition
from decomposition.first_fit import fit_decomposition
from decomposition.payload import SUPPORTED, check_payload, payload_answer, payload_pose
from decomposition.records import Records
from decomposition.self_check import TOLERANCE, apply_failure_policy
from decomposition.training_range import TrainingRange
from decomposition.validation import check_hint, sensed_cross_points, vector
from ik_env import PUMA560, ArmGeometry, Pose, as_joints

__all__ = ["COMPONENTS", "CROSS_POINTS", "DecomposedIK"]


class DecomposedIK(KernelCache, SolutionQueries, PoseRegressor):
    """The paper's decomposition of the IK into four 3-input component learners.

    Parameters
    ----------
    estimator : regressor, default 1-nearest neighbour
        Prototype cloned into every component; any object with ``fit`` and ``predict``.
    tau, omega0, phi0, phi0_inverse : regressor, optional
        Override the prototype for one component.
    cross_point : {"estimated", "sensed", "nominal"}
        How the offset t of DeltaX(Omega) = Omega t is found: from the movements that hold the
        arm at theta_0 (``train`` spends three, the paper's procedure), or by least squares
        over arbitrary samples when there are none; from a cross-point sensor; or from the
        nominal geometry, spending nothing.
    orientation : {"five", "matrix"}
        Orientation inputs: the paper's five rotation-matrix elements, or all nine. Rotation
        outputs (Omega_0, phi_0^-1) are always nine elements projected onto SO(3).
    theta0 : array-like, shape (3,), rad, optional
        Reference arm configuration of Omega_0 and phi_0; default the workspace centre
        (``train``) or the centre of the joint box spanned by the samples (``fit``).
    nu_ref : array-like, shape (3,), rad, optional
        Wrist configuration nu' held while the arm moves (independent and partially overlapped
        strategies); default as ``theta0``.
    normalize : bool
        Standardise each component's input and output columns; ``False`` keeps natural units.
    nominal_geometry : ArmGeometry, optional
        Source of the nominal offset; default the robot's (``train``), else the PUMA 560.
    residual : bool
        Learn from the nominal model: each component is the nominal arm's (closed form, at
        theta_0) plus a correction the regressor learns, so that a small change of the arm needs
        few movements (``decomposition.residual``). Needs an arm with a closed-form IK. Answers
        to poses ``outside`` the training data are then the nominal arm's corrected, not clipped.
    residual_prior : ArmGeometry, optional
        With ``residual``, the arm near the nominal one learned from instead (``decomposition.residual_prior``).
    learn_omega0 : bool or "auto"
        On-line, keep learning Omega_0 (paper Sec. III-C; ``decomposition.check_omega0``); "auto":
        suspend it once its residual stops falling, resume once it rises (``decomposition.online``).
    max_rounds : int
        Fully overlapped labelling: at most this many rounds (``decomposition.labels``).
    neighbours : int
        Fully overlapped labelling: how many theta- and nu-neighbours each label agrees with.
    memory : int or None
        On-line: at most this many newest records are kept.
    forget_radius : float, rad
        On-line: an older record whose theta (for tau, Omega_0) or nu (for phi_0, phi_0^-1) lies
        within this distance of a newer one's stops training those components: the newest wins.
    refit_every : float
        On-line: components are refitted once the new records reach this fraction of the memory.
    change_threshold : float > 0 or None
        Joint solve: forget on a prediction residual above this many noise sd (``decomposition.change``).
    contradiction : float >= 1 or None
        On-line: a record whose cross-point a new one contradicts, beyond this many times the noise
        estimated from their neighbours, stops training tau (``decomposition.online``, ``Memory.add``).
    omega0_tolerance : float > 1
        ``learn_omega0="auto"`` resumes when the residual exceeds this times its level at suspension.
    on_failure : {"warn", "raise", "nan"}
        What ``predict`` does with answers whose self-check (``predict(X, return_residual=True)``)
        exceeds ``self_check_tolerance`` after the second search (``decomposition.branches``): keep
        the most consistent answer found and warn once a call (``SelfCheckWarning``), raise
        ``SelfCheckError``, or return NaN rows. Answers without a self-check (NaN: a tau with no
        forward model) never fail.
    self_check_tolerance : float > 0, m
        The residual above which an answer fails (``decomposition.self_check``: 1e-3 is 1 mm and 0.01 rad).
    payload_input : bool
        tau learns (X*, w) -> theta and Omega_0 (theta, w) -> rotation, w the payload (kg) of each record
        (``Records.payload``); ``predict`` then needs each query's (``decomposition.payload``: independent and
        partially overlapped strategies, ``residual=False``).

    Attributes
    ----------
    tau_, omega0_, phi0_, phi0_inverse_ : estimator
        The fitted components (clones of the regressors, standardised when ``normalize``).
    tool_offset_ : ndarray, shape (3,), m
        t in the gripper frame.
    wrist_residual_ : float or None, m
        How far the movements that held the arm are from sharing one cross-point (RMS); None without
        three of them. A systematic misfit beyond the noise (``decomposition.wrist``), or a nominal
        ``wrist_offset``, warns (``WristOffsetWarning``): the decomposition is then approximate.
    theta0_, nu_ref_ : ndarray, shape (3,), rad
    nominal_geometry_ : ArmGeometry
        The nominal description used (the offset's source, and the nominal arm of ``residual``).
    memory_ : Memory or None
        The records kept for on-line learning; None when every component learns incrementally.
    consistency_ : list of float
        Fully overlapped: mean disagreement (rad) of the labels after each labelling round.
    solve_, changes_ : JointSolve or None, list of int
        The joint solve (``decomposition.joint_solve``; None on the label solver's road), and the
        movements (counted from 0) at which it detected a change of the robot.
    movements_ : int
        Movements (samples) the current fit has learned from.
    payload_input_ : bool
        Whether ``predict`` takes the payload (``decomposition.evaluate`` then tells it each query's).
    omega0_residual_ : list of float, rad
        On-line: each update's median angle between Omega_0(theta_i) Omega_i and phi_0^-1(nu_i).
    omega0_events_ : list of dict
        ``learn_omega0="auto"``: suspensions, resumptions (``update``, ``movement``, ``state``, ``residual_rad``).
    training_range_ : TrainingRange
        What it was trained within: the box of the joints and tau's inputs (``outside``).
    joint_low_, joint_high_ : ndarray, shape (6,), rad
        The box of the joints trained on; answers to poses ``outside`` are clipped to it (``DirectIK``'s Notes).
    """

    _parameter_constraints: dict = CONSTRAINTS  # sklearn's convention (``decomposition._decomposed_params``)

    def __init__(
        self,
        estimator: Any = None,
        *,
        tau: Any = None,
        omega0: Any = None,
        phi0: Any = None,
        phi0_inverse: Any = None,
        cross_point: str = "estimated",
        orientation: str = "five",
        theta0: ArrayLike | None = None,
        nu_ref: ArrayLike | None = None,
        normalize: bool = True,
        nominal_geometry: ArmGeometry | None = None,
        residual: bool = False,
        residual_prior: ArmGeometry | None = None,
        learn_omega0: bool | str = True,
        max_rounds: int = 50,
        neighbours: int = 6,
        memory: int | None = None,
        forget_radius: float = 0.02,
        refit_every: float = 0.1,
        change_threshold: float | None = 8.0,
        contradiction: float | None = 4.0,
        omega0_tolerance: float = 2.0,
        on_failure: str = "warn",
        self_check_tolerance: float = TOLERANCE,
        payload_input: bool = False,
    ) -> None:
        self.estimator = estimator
        self.tau = tau
        self.omega0 = omega0
        self.phi0 = phi0
        self.phi0_inverse = phi0_inverse
        self.cross_point = cross_point
        self.orientation = orientation
        self.theta0 = theta0
        self.nu_ref = nu_ref
        self.normalize = normalize
        self.nominal_geometry = nominal_geometry
        self.residual = residual
        self.residual_prior = residual_prior
        self.learn_omega0 = learn_omega0
        self.max_rounds = max_rounds
        self.neighbours = neighbours
        self.memory = memory
        self.forget_radius = forget_radius
        self.refit_every = refit_every
        self.change_threshold = change_threshold
        self.contradiction = contradiction
        self.omega0_tolerance = omega0_tolerance
        self.on_failure = on_failure
        self.self_check_tolerance = self_check_tolerance
        self.payload_input = payload_input

    # --- what strategies ask before they move the robot ------------------------------------------
    def references(self, default: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """theta_0 and nu' (3,) rad: the parameters where given, else the halves of ``default`` (6,) rad.

        Parameters
        ----------
        default : array-like, shape (6,), rad
            Stands in for ``theta0`` and ``nu_ref`` where they are None (``train``: the workspace centre).

        Returns
        -------
        theta0 : ndarray, shape (3,), rad
            The arm configuration the strategies hold while the wrist moves (Omega_0 is I there).
        nu_ref : ndarray, shape (3,), rad
            The wrist configuration nu' held while the arm moves.
        """
        default = vector("default", default, 6)
        theta0 = default[:3] if self.theta0 is None else vector("theta0", self.theta0, 3)
        nu_ref = default[3:] if self.nu_ref is None else vector("nu_ref", self.nu_ref, 3)
        return theta0, nu_ref

    # --- fitting ----------------------------------------------------------------------------------
    def fit(self, X: ArrayLike, y: ArrayLike, cross_points: ArrayLike | None = None) -> DecomposedIK:
        """Learn from arbitrary (pose, joints) samples by the fully overlapped scheme.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Observed poses: position (m), then rotation row-major.
        y : array-like, shape (n, 6), rad
            The joints that produced them.
        cross_points : array-like, shape (n, 3), m, optional
            Sensed cross-points, for ``cross_point="sensed"``.

        Returns
        -------
        self
        """
        return self.fit_records(self._records(X, y, cross_points, reset=True))

    def fit_records(
        self, records: Records, *, reference: ArrayLike | None = None, nominal_geometry: ArmGeometry | None = None
    ) -> DecomposedIK:
        """Learn from a strategy's records; forgets what was learned before.

        Omega_0's labels are exact where a movement held the arm at theta_0 (I) or the wrist at
        nu' (from phi_0^-1's estimate of the reference orientation Omega(theta_0, nu')); the
        others are solved for by the fully overlapped label solver, or, with Omega_0 and phi_0^-1
        linear in their parameters, all at once (``decomposition.joint_solve``). All or nothing: if a
        component's fit fails, the learner is left as it was.

        Parameters
        ----------
        records : Records
        reference : array-like, shape (6,), rad, optional
            (theta_0, nu') the strategy's movements used (from :meth:`references`; a grid moves
            nu' to its nearest node); default the parameters, else the centre of the records'
            joint box.
        nominal_geometry : ArmGeometry, optional
            The robot's nominal geometry, for ``cross_point="nominal"``.

        Returns
        -------
        self
        """
        self._check_params()
        if not isinstance(records, Records):
            raise TypeError(f"records must be decomposition.Records, got {type(records).__name__}")
        self._validate_training(records.pose.to_array(), records.joints, reset=True)
        if reference is None:
            theta0, nu_ref = self.references(0.5 * (records.joints.min(axis=0) + records.joints.max(axis=0)))
        else:
            reference = vector("reference", reference, 6)
            theta0, nu_ref = reference[:3], reference[3:]
        records.check_held(theta0, nu_ref)
        nominal = self.nominal_geometry or nominal_geometry or PUMA560
        fitted = fit_decomposition(self.get_params(deep=False), records, theta0=theta0, nu_ref=nu_ref, nominal=nominal)
        self._assign(fitted)
        return self

    def partial_fit(self, X: ArrayLike, y: ArrayLike, cross_points: ArrayLike | None = None) -> DecomposedIK:
        """Learn on-line from new (pose, joints) samples (paper Fig. 10); the first call is ``fit``.

        When every component's regressor has ``partial_fit``, each is updated with the new samples
        labelled by the current components (the paper's rule, (theta_0, I) presented with every update).
        Otherwise the records are kept in ``memory_`` and the components refitted, after two labelling
        rounds over it, once the new records reach ``refit_every`` of it: a bounded cost per sample
        (``decomposition.online``; ``decomposition.joint_solve`` where the fit used the joint solve).

        Parameters
        ----------
        X, y, cross_points
            As for :meth:`fit`.

        Returns
        -------
        self
        """
        if not hasattr(self, "tau_"):
            return self.fit(X, y, cross_points)
        return self.partial_fit_records(self._records(X, y, cross_points, reset=False))

    def partial_fit_records(self, records: Records) -> DecomposedIK:
        """``partial_fit`` on a strategy's records (their roles are those of arbitrary movements).

        Parameters
        ----------
        records : Records

        Returns
        -------
        self
        """
        if not hasattr(self, "tau_"):
            return self.fit_records(records)
        self._check_params()
        if getattr(self, "payload_input_", False):
            raise ValueError(f"payload_input=True supports {SUPPORTED}: partial_fit cannot update it")
        self._validate_training(records.pose.to_array(), records.joints, reset=False)
        # By the joint solve where the fit used it (``solve_``), else by the label solver's on-line learning.
        changes = update_decomposition(self.get_params(deep=False), vars(self), self.fitted_decomposition(), records)
        self._assign(changes)
        return self

    def _records(self, X: ArrayLike, y: ArrayLike, cross_points: ArrayLike | None, reset: bool) -> Records:
        """(pose, joints) samples, validated, as records of arbitrary movements (``fit``, ``partial_fit``)."""
        X, y = self._validate_training(X, y, reset=reset)
        position, rotation = split_poses(X)
        cross = None if cross_points is None else sensed_cross_points(cross_points, len(X))
        return Records.observed(y, Pose(position, rotation, cross))

    # --- internals --------------------------------------------------------------------------------
    def _assign(self, fitted: dict[str, Any]) -> None:
        """Set fitted attributes at once (a collaborator's answer), ``joint_low_``, ``joint_high_`` from the range."""
        training: TrainingRange = fitted["training_range_"]
        self.__dict__.update(fitted, joint_low_=training.joint_low, joint_high_=training.joint_high)

    def _ask(self, name: str, X: NDArray[np.float64], width: int, hint: NDArray | None = None) -> NDArray[np.float64]:
        return self._component_kernels().ask(name, getattr(self, f"{name}_"), X, width, hint)

    def _kept(self, joints: NDArray[np.float64], outside: NDArray[np.bool_], part: slice) -> NDArray[np.float64]:
        # Beyond the training data the nominal arm still answers: clipping would only make it worse.
        return joints if self.residual else self.training_range_.clip(joints, outside, part)

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "tau_")

    def predict_pose(self, joints: ArrayLike, payload: ArrayLike | None = None) -> Pose:
        """The pose (n,) its own forward models predict at joints (n, 6) rad (at ``payload`` (n,) kg as ``predict``)."""
        fitted, joints = self.fitted_decomposition(), as_joints(joints, "joints")
        mass = check_payload(payload, len(joints), getattr(self, "payload_input_", False))
        return fitted.predict_pose(joints) if mass is None else payload_pose(fitted, joints, mass)

    # --- operation --------------------------------------------------------------------------------
    def predict(
        self,
        X: ArrayLike,
        q_hint: ArrayLike | None = None,
        return_residual: bool = False,
        payload: ArrayLike | None = None,
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad for poses X (n, 12) by the operation module (Fig. 7), each answer self-checked.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        q_hint : array-like, shape (n, 6), rad, optional
            The previous answer in a control loop, inside the nominal joint limits: the answer is the one on
            its branch where tau's and phi_0's forward models reach the pose from it (``branches.answer``).
        return_residual : bool
            Also return each answer's self-check.
        payload : float or array-like, shape (n,), kg, optional
            With ``payload_input`` (and only then): what the arm carries at each query.

        Returns
        -------
        joints : ndarray, shape (n, 6), rad
            Clipped to the training box for poses ``outside`` it, but not a hint's; one whose self-check fails
            is searched again (``decomposition.branches``), then dealt with by ``on_failure``.
        residual : ndarray, shape (n,), m
            With ``return_residual``: the pose misfit the decomposition's own forward models predict
            for each answer (``decomposition.self_check``; ``FittedDecomposition.check``); NaN where
            tau has no forward model (a nearest-neighbour table, a PSOM).
        """
        takes = bool(getattr(self, "payload_input_", False))
        if payload is not None and not takes and self.__sklearn_is_fitted__():
            check_payload(payload, 0, takes)  # refused by a fit blind to it
        # The compiled kernels take three-input components: a payload-aware fit answers by numpy.
        fast = None if takes else compiled_answer(self, X, q_hint, self._component_kernels(), self._kept)
        if fast is None:
            X = self._validate_query(X)
            hint = check_hint(q_hint, len(X), 6, self.nominal_geometry_.joint_limits)
            mass = check_payload(payload, len(X), takes)
            fast = (
                numpy_answer(self, X, hint, self._kept)
                if mass is None
                else payload_answer(self, X, mass, hint, self._kept)
            )
        joints, residual = fast
        joints = apply_failure_policy(joints, residual, self.self_check_tolerance, self.on_failure, type(self).__name__)
        return (joints, residual) if return_residual else joints
