"""``DecomposedIK`` (the paper's decomposition) and ``DirectIK`` (the standard procedure).

Both map poses X (n, 12) (position in m, then the rotation row-major) to joints (n, 6) rad and
follow scikit-learn: parameters stored as given, the user's regressor cloned in ``fit``,
fitted attributes ending in ``_``.

The decomposition (paper Sec. II, Table I), with theta = joints 1-3 and nu = joints 4-6:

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
from scipy.spatial import cKDTree
from sklearn.base import BaseEstimator, MetaEstimatorMixin, RegressorMixin
from sklearn.neighbors import KNeighborsRegressor
from sklearn.utils.validation import check_is_fitted, validate_data

from decomposition._component import Component, check_regressor
from decomposition.cross_point import nominal_offset, offset_from_samples, offset_from_sensed
from ik_env import PUMA560, geodesic_angle, orientation_five, project_to_so3

__all__ = ["DecomposedIK", "DirectIK", "orientation_features"]

_ORIENTATIONS = ("five", "matrix")
_CROSS_POINTS = ("estimated", "sensed", "nominal")
_IDENTITY9 = np.eye(3).reshape(1, 9)


def orientation_features(rotation: NDArray, orientation: str) -> NDArray[np.float64]:
    """Learner input for orientations (n, 3, 3): the paper's five elements, or all nine."""
    if orientation == "five":
        return orientation_five(rotation)
    return np.asarray(rotation).reshape(-1, 9)


def _split_poses(X: NDArray) -> tuple[NDArray, NDArray]:
    return X[:, :3], X[:, 3:].reshape(-1, 3, 3)


def _check_choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")


def _check_vector(name: str, value: Any, length: int) -> NDArray[np.float64] | None:
    if value is None:
        return None
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a finite array of shape ({length},), got {value!r}")
    return array


class _PoseRegressor(RegressorMixin, MetaEstimatorMixin, BaseEstimator):
    """What both IK estimators share: validation of poses and joints, and scoring."""

    def _validate_training(self, X: ArrayLike, y: ArrayLike, reset: bool) -> tuple[NDArray, NDArray]:
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, reset=reset, dtype=np.float64)
        if X.shape[1] != 12:
            raise ValueError(f"X must have 12 columns (position in m, then rotation row-major), got {X.shape[1]}")
        if y.ndim != 2 or y.shape[1] != 6:
            raise ValueError(f"y must be joint angles of shape (n, 6) in rad, got shape {y.shape}")
        return X, y

    def _validate_query(self, X: ArrayLike) -> NDArray:
        check_is_fitted(self)
        return validate_data(self, X, reset=False, dtype=np.float64)

    def score(self, X: ArrayLike, y: ArrayLike, sample_weight: ArrayLike | None = None) -> float:
        """R^2 of the predicted joints, as for any scikit-learn regressor (higher is better).

        Pose errors are what matter for IK: ``decomposition.evaluate`` measures those on the robot.
        """
        return super().score(X, y, sample_weight=sample_weight)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = False
        tags.target_tags.multi_output = True
        tags.target_tags.required = True
        return tags


class DirectIK(_PoseRegressor):
    """The paper's standard procedure: one regressor learns (X, Omega) -> joints directly.

    Parameters
    ----------
    estimator : regressor, default 1-nearest neighbour
        Any object with ``fit(X, y)`` and ``predict(X)``; cloned in ``fit``.
    orientation : {"five", "matrix"}
        Orientation input: the paper's five rotation-matrix elements, or all nine.
    normalize : bool
        Standardise each input and output column before the regressor sees it.
    memory : int or None
        On-line learning (``partial_fit``) keeps at most this many newest samples.
    forget_radius : float, rad
        On-line, a stored sample whose joints lie within this distance of a new sample's is
        dropped: the newest wins.
    refit_every : float
        On-line, a memory-based regressor is refitted once the samples added since the last fit
        reach this fraction of the memory, so the cost per sample stays bounded.

    Attributes
    ----------
    model_ : the fitted component (``model_.regressor`` is the fitted clone)
    movements_ : int
        Movements spent by ``decomposition.train``.
    """

    def __init__(
        self, estimator=None, *, orientation="five", normalize=True, memory=None, forget_radius=0.02, refit_every=0.1
    ):
        self.estimator = estimator
        self.orientation = orientation
        self.normalize = normalize
        self.memory = memory
        self.forget_radius = forget_radius
        self.refit_every = refit_every

    def _prototype(self) -> Any:
        _check_choice("orientation", self.orientation, _ORIENTATIONS)
        estimator = KNeighborsRegressor(n_neighbors=1) if self.estimator is None else self.estimator
        check_regressor(estimator, "estimator")
        return estimator

    def _inputs(self, X: NDArray) -> NDArray:
        position, rotation = _split_poses(X)
        return np.hstack([position, orientation_features(rotation, self.orientation)])

    def fit(self, X: ArrayLike, y: ArrayLike) -> DirectIK:
        """Learn poses X (n, 12) -> joints y (n, 6) rad."""
        prototype = self._prototype()
        X, y = self._validate_training(X, y, reset=True)
        self.memory_ = (X, y)
        self.model_ = Component(prototype, self.normalize).fit(self._inputs(X), y)
        self._since_fit = 0
        return self

    def partial_fit(self, X: ArrayLike, y: ArrayLike) -> DirectIK:
        """Add samples on-line; memory-based regressors are refitted on a bounded schedule."""
        if not hasattr(self, "model_"):
            return self.fit(X, y)
        X, y = self._validate_training(X, y, reset=False)
        if self.model_.incremental:
            self.model_.partial_fit(self._inputs(X), y)
            return self
        old_X, old_y = self.memory_
        if self.forget_radius and len(old_y):
            hits = cKDTree(old_y).query_ball_point(y, self.forget_radius)
            stale = np.unique(np.concatenate([np.asarray(h, dtype=int) for h in hits]))
            keep = np.setdiff1d(np.arange(len(old_y)), stale)
            old_X, old_y = old_X[keep], old_y[keep]
        stored_X, stored_y = np.vstack([old_X, X]), np.vstack([old_y, y])
        if self.memory is not None:
            stored_X, stored_y = stored_X[-self.memory :], stored_y[-self.memory :]
        self.memory_ = (stored_X, stored_y)
        self._since_fit += len(X)
        if self._since_fit >= self.refit_every * len(stored_X):
            self.model_ = Component(self._prototype(), self.normalize).fit(self._inputs(stored_X), stored_y)
            self._since_fit = 0
        return self

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Joints (n, 6) rad for poses X (n, 12)."""
        X = self._validate_query(X)
        return self.model_.predict(self._inputs(X))


class DecomposedIK(_PoseRegressor):
    """The paper's decomposition of the IK into four 3-input component learners.

    Parameters
    ----------
    estimator : regressor, default 1-nearest neighbour
        Prototype cloned into every component; any object with ``fit`` and ``predict``.
    tau, omega0, phi0, phi0_inverse : regressor, optional
        Override the prototype for one component.
    cross_point : {"estimated", "sensed", "nominal"}
        How the offset t of DeltaX(Omega) = Omega t is found: ``train`` spends three movements
        (the paper's procedure) and ``fit`` solves for it from the samples; from a cross-point
        sensor (``fit(..., cross_points=...)``); or from the nominal geometry, spending nothing.
    orientation : {"five", "matrix"}
        Orientation inputs: the paper's five rotation-matrix elements, or all nine. Rotation
        outputs (Omega_0, phi_0^-1) are always nine elements projected onto SO(3).
    theta0 : array-like, shape (3,), rad, optional
        Reference arm configuration of Omega_0 and phi_0; default the workspace centre
        (``train``) or the centre of the joint box spanned by the samples (``fit``).
    nu_ref : array-like, shape (3,), rad, optional
        Wrist configuration nu' held while the arm moves (independent and partially overlapped
        strategies); default the workspace centre.
    normalize : bool
        Standardise each component's input and output columns; ``False`` keeps natural units.
    nominal_geometry : DHGeometry, optional
        Source of the nominal offset; default the PUMA 560 (``train`` uses the env's).
    learn_omega0 : bool
        On-line, keep learning Omega_0. Set ``False`` after damage to the last links when
        Omega_0 is still accurate (paper Sec. III-C; see ``decomposition.check_omega0``).
    max_rounds : int
        Fully overlapped labelling: at most this many rounds of relabelling.
    neighbours : int
        Fully overlapped labelling: how many theta- and nu-neighbours each record's Omega_0
        label is made to agree with.
    memory : int or None
        On-line: at most this many newest samples are kept.
    forget_radius : float, rad
        On-line: an older sample whose theta (for tau, Omega_0) or nu (for phi_0, phi_0^-1) lies
        within this distance of a newer one's stops training those components: the newest wins.
    refit_every : float
        On-line: components are refitted once the new samples reach this fraction of the memory.

    Attributes
    ----------
    tau_, omega0_, phi0_, phi0_inverse_ : fitted components (``.regressor`` is the fitted clone)
    tool_offset_ : ndarray, shape (3,), m
        t in the gripper frame.
    theta0_, nu_ref_ : ndarray, shape (3,), rad
    consistency_ : list of float
        Fully overlapped: mean angle (rad) between Omega_0(theta_i) Omega_i and phi_0^-1(nu_i) on
        held-out samples after each labelling round.
    movements_ : int
        Movements spent by ``decomposition.train``.
    """

    def __init__(
        self,
        estimator=None,
        *,
        tau=None,
        omega0=None,
        phi0=None,
        phi0_inverse=None,
        cross_point="estimated",
        orientation="five",
        theta0=None,
        nu_ref=None,
        normalize=True,
        nominal_geometry=None,
        learn_omega0=True,
        max_rounds=50,
        neighbours=6,
        memory=None,
        forget_radius=0.02,
        refit_every=0.1,
    ):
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
        self.learn_omega0 = learn_omega0
        self.max_rounds = max_rounds
        self.neighbours = neighbours
        self.memory = memory
        self.forget_radius = forget_radius
        self.refit_every = refit_every

    # --- set-up --------------------------------------------------------------------------------
    def _prototypes(self) -> dict[str, Any]:
        _check_choice("cross_point", self.cross_point, _CROSS_POINTS)
        _check_choice("orientation", self.orientation, _ORIENTATIONS)
        default = KNeighborsRegressor(n_neighbors=1) if self.estimator is None else self.estimator
        check_regressor(default, "estimator")
        prototypes = {}
        for name in ("tau", "omega0", "phi0", "phi0_inverse"):
            override = getattr(self, name)
            if override is not None:
                check_regressor(override, name)
            prototypes[name] = default if override is None else override
        if not isinstance(self.neighbours, int | np.integer) or self.neighbours < 1:
            raise ValueError(f"neighbours must be an int >= 1, got {self.neighbours!r}")
        if not isinstance(self.max_rounds, int | np.integer) or self.max_rounds < 1:
            raise ValueError(f"max_rounds must be an int >= 1, got {self.max_rounds!r}")
        return prototypes

    def _component(self, name: str, X: NDArray, Y: NDArray) -> Component:
        return Component(self._prototypes_[name], self.normalize).fit(X, Y)

    def _features(self, rotation: NDArray) -> NDArray:
        return orientation_features(rotation, self.orientation)

    def _resolve_references(self, y: NDArray, theta0=None, nu_ref=None) -> None:
        middle = 0.5 * (y.min(axis=0) + y.max(axis=0))
        given_theta0 = _check_vector("theta0", self.theta0, 3)
        given_nu_ref = _check_vector("nu_ref", self.nu_ref, 3)
        self.theta0_ = next(v for v in (given_theta0, theta0, middle[:3]) if v is not None)
        self.nu_ref_ = next(v for v in (given_nu_ref, nu_ref, middle[3:]) if v is not None)

    def _resolve_offset(self, y: NDArray, position: NDArray, rotation: NDArray, cross_points, given=None) -> None:
        if given is not None:
            self.tool_offset_ = np.asarray(given, dtype=np.float64)
        elif self.cross_point == "sensed":
            if cross_points is None:
                raise ValueError(
                    "cross_point='sensed' needs cross_points (n, 3) in m, from the env's cross-point sensor"
                )
            self.tool_offset_ = offset_from_sensed(position, rotation, cross_points)
        elif self.cross_point == "nominal":
            self.tool_offset_ = nominal_offset(self.nominal_geometry or PUMA560)
        else:
            self.tool_offset_ = offset_from_samples(y, position, rotation)

    @staticmethod
    def _check_cross_points(cross_points, n: int) -> NDArray | None:
        if cross_points is None:
            return None
        c = np.asarray(cross_points, dtype=np.float64)
        if c.shape != (n, 3) or not np.all(np.isfinite(c)):
            raise ValueError(f"cross_points must be finite with shape ({n}, 3) in m, got shape {c.shape}")
        return c

    def _cross_point_inputs(self, position, rotation, cross_points) -> NDArray:
        if self.cross_point == "sensed" and cross_points is not None:
            return cross_points
        return position - rotation @ self.tool_offset_

    # --- records: every movement the learner has seen, with the roles it plays ---------------------
    def _new_records(self, joints, rotation, tau_input, labels, *, known, tau, omega0, nu) -> dict[str, NDArray]:
        """Records of movements: ``labels`` are Omega_0(theta_i); ``known`` ones are exact and fixed.

        ``tau``, ``omega0`` and ``nu`` say which components a record teaches: tau, Omega_0, and
        phi_0 with phi_0^-1. The fully overlapped scheme's records teach all; the off-line
        strategies' phases teach some.
        """
        n = len(joints)
        flag = lambda value: np.full(n, bool(value))  # noqa: E731 - local shorthand
        return {
            "joints": np.asarray(joints, dtype=np.float64),
            "rotation": np.asarray(rotation, dtype=np.float64),
            "tau_input": np.asarray(tau_input, dtype=np.float64),
            "labels": np.asarray(labels, dtype=np.float64),
            "known": flag(known),
            "tau": flag(tau),
            "omega0": flag(omega0),
            "nu": flag(nu),
        }

    def _begin(self, X: ArrayLike, y: ArrayLike, cross_points, reset: bool) -> tuple[NDArray, ...]:
        X, y = self._validate_training(X, y, reset=reset)
        cross_points = self._check_cross_points(cross_points, len(X))
        position, rotation = _split_poses(X)
        return y, position, rotation, cross_points

    def _fit_records(self, records: dict[str, NDArray], *, tool_offset, theta0, nu_ref) -> DecomposedIK:
        """Fit from the records of an off-line strategy, whose Omega_0 labels are all known."""
        self._prototypes_ = self._prototypes()
        self.n_features_in_ = 12
        self.tool_offset_, self.theta0_, self.nu_ref_ = tool_offset, theta0, nu_ref
        self._records = records
        self.consistency_ = []
        self._refit(rounds=0)
        return self

    # --- the fully overlapped scheme -------------------------------------------------------------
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
        return self._fit(X, y, cross_points)

    def _fit(self, X, y, cross_points=None, *, tool_offset=None, theta0=None, nu_ref=None) -> DecomposedIK:
        """``fit``, with the offset and references that ``train`` knows from the robot."""
        self._prototypes_ = self._prototypes()
        y, position, rotation, cross_points = self._begin(X, y, cross_points, reset=True)
        self._resolve_references(y, theta0, nu_ref)
        self._resolve_offset(y, position, rotation, cross_points, tool_offset)
        identity = np.broadcast_to(np.eye(3), (len(y), 3, 3)).copy()
        tau_input = self._cross_point_inputs(position, rotation, cross_points)
        self._records = self._new_records(y, rotation, tau_input, identity, known=False, tau=True, omega0=True, nu=True)
        self.consistency_ = []
        self._refit(self.max_rounds)
        return self

    def partial_fit(self, X: ArrayLike, y: ArrayLike, cross_points: ArrayLike | None = None) -> DecomposedIK:
        """Learn on-line from new (pose, joints) samples (paper Fig. 10).

        New samples are labelled with the current components and kept; the components are
        refitted, after two labelling rounds over the memory, once the new samples reach
        ``refit_every`` of it, so the cost per sample stays bounded. The first call fits from
        scratch.
        """
        if not hasattr(self, "_records"):
            return self.fit(X, y, cross_points)
        y, position, rotation, cross_points = self._begin(X, y, cross_points, reset=False)
        tau_input = self._cross_point_inputs(position, rotation, cross_points)
        labels = project_to_so3(self.omega0_.predict(y[:, :3]))
        self._add_records(
            self._new_records(y, rotation, tau_input, labels, known=False, tau=True, omega0=True, nu=True)
        )
        if self._since_fit >= self.refit_every * len(self._records["joints"]):
            self._refit(rounds=2)
        return self

    def _add_records(self, new: dict[str, NDArray]) -> None:
        records = {key: np.concatenate([self._records[key], new[key]]) for key in self._records}
        self._forget(records, len(new["joints"]))
        if self.memory is not None:
            records = {key: value[-self.memory :] for key, value in records.items()}
        self._records = records
        self._since_fit += len(new["joints"])

    def _forget(self, records: dict[str, NDArray], n_new: int) -> None:
        """Newest wins: older records near a new one stop teaching the components it teaches."""
        old = len(records["joints"]) - n_new
        if not self.forget_radius or old == 0:
            return
        for flags, columns in ((("tau", "omega0"), slice(0, 3)), (("nu",), slice(3, 6))):
            new_rows = np.flatnonzero(np.logical_or.reduce([records[f][old:] for f in flags]))
            if not len(new_rows):
                continue
            tree = cKDTree(records["joints"][:old, columns])
            hits = tree.query_ball_point(records["joints"][old + new_rows, columns], self.forget_radius)
            stale = np.unique(np.concatenate([np.asarray(h, dtype=int) for h in hits]))
            for f in flags:
                records[f][stale] = False

    def _refit(self, rounds: int) -> None:
        """Relabel the unknown Omega_0 labels in rounds, then fit every component on the records."""
        r = self._records
        theta, nu, rotation = r["joints"][:, :3], r["joints"][:, 3:], r["rotation"]
        free = ~r["known"] & (r["omega0"] | r["nu"])
        if not self.learn_omega0 and hasattr(self, "omega0_"):
            r["labels"][free] = project_to_so3(self.omega0_.predict(theta[free]))
        elif free.sum() > self.neighbours:
            r["labels"] = self._relabel(theta, nu, rotation, r["labels"], free, rounds)
        labels = r["labels"]
        if self.learn_omega0 or not hasattr(self, "omega0_"):
            use = r["omega0"]
            theta_train, label_train = theta[use], labels[use].reshape(-1, 9)
            if free.any():
                # The bootstrap point anchors labels that are estimated; where every label is
                # exact (off-line strategies) it adds nothing and would break a sampling grid.
                theta_train = np.vstack([self.theta0_[None], theta_train])
                label_train = np.vstack([_IDENTITY9, label_train])
            self.omega0_ = self._component("omega0", theta_train, label_train)
        self.tau_ = self._component("tau", r["tau_input"][r["tau"]], theta[r["tau"]])
        reference = labels[r["nu"]] @ rotation[r["nu"]]
        self.phi0_ = self._component("phi0", self._features(reference), nu[r["nu"]])
        self.phi0_inverse_ = self._component("phi0_inverse", nu[r["nu"]], reference.reshape(-1, 9))
        self._since_fit = 0

    def _relabel(self, theta, nu, rotation, labels, free, rounds) -> NDArray:
        """The fully overlapped feedback loop between Omega_0 and phi_0^-1, solved over the records.

        The unknown labels G_i = Omega_0(theta_i) must agree with their neighbours in theta
        (Omega_0 is a function of theta: G_i ~ G_k) and, through phi_0^-1, in nu (the reference
        orientation is a function of nu: G_i Omega_i ~ G_j Omega_j). Each round replaces every
        free label by the projected sum of what its ``neighbours`` theta- and nu-neighbours imply,
        with the known points held fixed: the bootstrap (theta_0, I) and exact labels from
        off-line phases. Without exact labels the set is then re-anchored so that it
        interpolates to I at theta_0 (agreement alone leaves a common rotation free, which one
        bootstrap point would pin only slowly). Rounds stop when the mean disagreement in nu
        (``consistency_``) stops improving. A neighbour rule labels, not the user's regressor:
        a memory-based regressor asked at its own points returns its own labels, which locks
        the loop at Omega_0 = I.
        """
        r = self._records
        free_rows = np.flatnonzero(free)
        scale_theta, scale_nu = theta.std(axis=0) + 1e-12, nu.std(axis=0) + 1e-12
        pool_rows = np.flatnonzero(r["omega0"])
        pool_ids = np.concatenate([[-1], pool_rows])  # -1: the bootstrap point
        tree = cKDTree(np.vstack([self.theta0_[None], theta[pool_rows]]) / scale_theta)
        _, theta_nbrs = tree.query(theta[free_rows] / scale_theta, k=min(self.neighbours + 1, len(pool_ids)))
        theta_nbrs = theta_nbrs.reshape(len(free_rows), -1)
        theta_keep = (pool_ids[theta_nbrs] != free_rows[:, None])[:, :, None, None]
        nu_rows = np.flatnonzero(r["nu"])
        _, nu_nbrs = cKDTree(nu[nu_rows] / scale_nu).query(
            nu[free_rows] / scale_nu, k=min(self.neighbours + 1, len(nu_rows))
        )
        nu_nbrs = nu_rows[nu_nbrs.reshape(len(free_rows), -1)]
        nu_keep = nu_nbrs != free_rows[:, None]
        anchored = bool((r["known"] & r["omega0"]).any())
        near_theta0 = np.atleast_1d(
            pool_ids[tree.query(self.theta0_ / scale_theta, k=min(self.neighbours + 1, len(pool_ids)))[1]]
        )
        near_theta0 = near_theta0[near_theta0 >= 0]
        anchored = anchored or not len(near_theta0)
        rotation_free_T = np.swapaxes(rotation[free_rows], 1, 2)
        best = np.inf
        labels = labels.copy()
        for _ in range(rounds):
            pool = np.concatenate([np.eye(3)[None], labels[pool_rows]])
            from_theta = (pool[theta_nbrs] * theta_keep).sum(axis=1)
            references = labels[nu_nbrs] @ rotation[nu_nbrs]
            from_nu = (references * nu_keep[:, :, None, None]).sum(axis=1) @ rotation_free_T
            updated = project_to_so3(from_theta + from_nu)
            labels[free_rows] = updated
            if not anchored:
                gauge = project_to_so3(labels[near_theta0].sum(axis=0))[0]
                labels[free_rows] = gauge.T @ labels[free_rows]
            own = np.repeat((labels[free_rows] @ rotation[free_rows]), nu_nbrs.shape[1], axis=0)
            disagreement = geodesic_angle(own, (labels[nu_nbrs] @ rotation[nu_nbrs]).reshape(-1, 3, 3))
            residual = float(disagreement[nu_keep.reshape(-1)].mean())
            self.consistency_.append(residual)
            if residual >= best * (1.0 - 1e-4):
                break
            best = residual
        return labels

    # --- operation -----------------------------------------------------------------------------
    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Joints (n, 6) rad for poses X (n, 12), by the operation module (paper Fig. 7)."""
        X = self._validate_query(X)
        position, rotation = _split_poses(X)
        theta = self.tau_.predict(position - rotation @ self.tool_offset_)
        omega0 = project_to_so3(self.omega0_.predict(theta))
        nu = self.phi0_.predict(self._features(omega0 @ rotation))
        return np.hstack([theta, nu])
