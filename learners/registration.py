"""Calibration from a measurement log: the tracker registered to the arm, then the arm's geometry identified.

``TrackerCalibration`` estimates what a log does not give: the rigid transform from the arm's
base frame to the tracker's frame and where the measured points sit on the tool (or, for full
poses, the measured tool frame), first on the nominal arm, then jointly with the geometric
errors of :class:`learners.CalibratedIK`'s error model (:mod:`learners._error_model`), from the
points alone (one to three per configuration) or from full poses. ``ResidualGP`` adds a Gaussian
process on what the calibrated model leaves out. ``export_calibration`` writes the calibrated arm
as a URDF with corrected joint origins and the fitted model with joblib.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation
from sklearn.base import BaseEstimator, clone
from sklearn.utils.validation import check_is_fitted

from ik_env import ArmGeometry, ChainGeometry, as_joints, geodesic_angle
from ik_env.urdf import urdf_text
from learners._error_model import PARAMETER_NAMES, ErrorModel, hat, identifiable, residuals
from learners.measurements import MeasurementLog

__all__ = ["ResidualGP", "TrackerCalibration", "export_calibration", "held_out_errors"]

_TARGETS = ("points", "pose")
# A point-frame column of the error model whose part outside the flange points' span is below this
# fraction of its norm is one of them (the tool's error, against the points' own positions).
_REDUNDANT = 1e-8
_ALTERNATIONS = 10


def _rigid(rotvec: NDArray, translation: NDArray) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.array(rotvec, dtype=np.float64)).as_matrix()
    T[:3, 3] = translation
    return T


def _inverse(T: NDArray) -> NDArray[np.float64]:
    R, t = T[..., :3, :3], T[..., :3, 3]
    out = np.zeros_like(T)
    out[..., :3, :3] = np.swapaxes(R, -1, -2)
    out[..., :3, 3] = -np.einsum("...ji,...j->...i", R, t)
    out[..., 3, 3] = 1.0
    return out


def _apply(T: NDArray, x: NDArray) -> NDArray[np.float64]:
    """Points x (..., 3) mapped by the rigid transform T (4, 4)."""
    return x @ T[:3, :3].T + T[:3, 3]


def _kabsch(source: NDArray, target: NDArray) -> NDArray[np.float64]:
    """The rigid transform (4, 4) taking points source (m, 3) onto target (m, 3) in least squares."""
    a, b = source.mean(axis=0), target.mean(axis=0)
    U, _, Vt = np.linalg.svd((source - a).T @ (target - b))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, b - R @ a
    return T


def _mean_transform(T: NDArray) -> NDArray[np.float64]:
    """The rigid transform nearest the mean of transforms (n, 4, 4): mean translation, projected mean rotation."""
    U, _, Vt = np.linalg.svd(T[:, :3, :3].mean(axis=0))
    out = np.eye(4)
    out[:3, :3] = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    out[:3, 3] = T[:, :3, 3].mean(axis=0)
    return out


class TrackerCalibration(BaseEstimator):
    """Registration of a tracker to an arm and the arm's kinematic calibration, from a measurement log.

    Parameters
    ----------
    nominal : ArmGeometry
        The arm's nominal description; the measured tool is relative to its tool frame (the flange
        when it has no tool).
    target : {"points", "pose"}
        Fit the measured points (each point's position; any log of points), or full poses (a
        full-pose log, or the frames of a marker triad, :func:`learners.measurements.triad_frames`).
    calibrate : bool
        Identify the geometry after the registration; False keeps the nominal arm (registration only).
    length_scale : float > 0, m/rad
        For ``target="pose"``: weight of the orientation residuals, as for ``CalibratedIK``.
    rcond : float in (0, 1)
        Relative threshold of identifiability, as for ``CalibratedIK``.
    equations_per_parameter : float >= 1
        Fewer measured coordinates than this many per estimated parameter is too few poses: a
        ``ValueError`` before anything is fitted.

    Attributes
    ----------
    tracker_from_base_ : ndarray, shape (4, 4), m
        The arm's base frame seen from the tracker: a measured point ``m = T x`` for a point ``x``
        in the base frame. The calibrated base error is folded in.
    flange_points_ : ndarray, shape (K, 3), m
        ``target="points"``: the measured points in the nominal tool frame (the flange).
    tool_ : ndarray, shape (4, 4), m
        ``target="pose"``: the measured tool frame in the nominal tool frame, calibrated.
    parameters_ : ndarray, shape (48,)
        The geometric errors in the order of ``learners.PARAMETER_NAMES`` (m, rad); the base's are
        0 (folded into ``tracker_from_base_``), those held at nominal too.
    identifiable_ : ndarray of bool, shape (48,)
        The geometric errors estimated.
    rank_ : int
        Number of geometric errors estimated (0 without ``calibrate``).
    n_parameters_ : int
        Every parameter estimated: the registration, the points or tool, the geometric errors.
    calibrated_geometry_ : ChainGeometry
        The calibrated arm in its base frame: ``ik_env.forward_kinematics`` gives the measured tool
        frame (``target="pose"``) or the nominal tool frame (``"points"``).
    position_rms_ : float, m
        RMS of the position residuals (per point, or per tool origin) on the training log.
    n_points_ : int
        Points per configuration (0 for ``target="pose"``).
    """

    def __init__(
        self,
        nominal: ArmGeometry,
        *,
        target: str = "points",
        calibrate: bool = True,
        length_scale: float = 0.1,
        rcond: float = 1e-6,
        equations_per_parameter: float = 2.0,
    ) -> None:
        self.nominal = nominal
        self.target = target
        self.calibrate = calibrate
        self.length_scale = length_scale
        self.rcond = rcond
        self.equations_per_parameter = equations_per_parameter

    # --- fitting -------------------------------------------------------------------------------
    def _prepared(self, log: MeasurementLog) -> MeasurementLog:
        if not isinstance(self.nominal, ArmGeometry):
            raise TypeError(f"nominal must be an ArmGeometry, got {type(self.nominal).__name__}")
        if self.target not in _TARGETS:
            raise ValueError(f"target must be one of {_TARGETS}, got {self.target!r}")
        if not isinstance(log, MeasurementLog):
            raise TypeError(f"log must be a learners.measurements.MeasurementLog, got {type(log).__name__}")
        if self.target == "pose":
            return log.as_poses()
        if log.kind != "points":
            raise ValueError(f"{log.source}: target='points' needs a log of points, got full poses (use target='pose')")
        return log

    def _check_count(self, log: MeasurementLog, parameters: int, what: str) -> None:
        per_pose = 3 * log.n_points if log.kind == "points" else 6
        needed = int(np.ceil(self.equations_per_parameter * parameters / per_pose))
        if len(log) < needed:
            raise ValueError(
                f"{log.source}: too few poses: {len(log)} poses give {per_pose * len(log)} measured coordinates for "
                f"{parameters} parameters ({what}); at least {needed} poses are needed "
                f"({self.equations_per_parameter:g} coordinates per parameter)"
            )

    def fit(self, log: MeasurementLog) -> TrackerCalibration:
        """Register the tracker and (with ``calibrate``) identify the arm from ``log``; all attributes at once.

        Raises
        ------
        ValueError
            With too few poses for the parameters asked (naming the counts), a wrong target for the
            log, or a log of too few points for a pose (triad frames need three).
        """
        log = self._prepared(log)
        model = ErrorModel(self.nominal)
        q = log.joints
        K = log.n_points
        extra = 3 * K if K else 6
        self._check_count(log, 6 + extra, "the registration and the " + ("flange points" if K else "tool"))
        G, local = self._register(model, log)
        p = np.zeros(48)
        kept = np.array([], dtype=np.intp)
        if K == 0:
            model.links[5] = model.links[5] @ local
        if self.calibrate:
            p, local, kept = self._identify(model, log, G, local)
            base = np.array(model.base)
            G = G @ base @ _rigid(p[9:12], p[6:9]) @ _inverse(base)
            p[6:12] = 0.0
        fitted = {
            "tracker_from_base_": G,
            "parameters_": p,
            "identifiable_": np.isin(np.arange(48), kept),
            "rank_": len(kept),
            "n_parameters_": len(kept) + 3 * K if self.calibrate else 6 + extra,
            "n_points_": K,
            "_model": model,
        }
        if K:
            fitted["flange_points_"] = local
        else:
            flange = np.array(self.nominal.chain.links[5])
            fitted["tool_"] = _inverse(flange @ self._nominal_tool()) @ model.fixed(p)[6]
        fitted["calibrated_geometry_"] = self._geometry(model, p)
        vars(self).update(fitted)
        prediction = self._predict_world(q)
        if K:
            error = np.linalg.norm(_apply(_inverse(G), log.points) - prediction[2], axis=2)
        else:
            error = np.linalg.norm(_apply(_inverse(G), log.positions) - prediction[0], axis=1)
        self.position_rms_ = float(np.sqrt(np.mean(error**2)))
        return self

    def _nominal_tool(self) -> NDArray[np.float64]:
        return _rigid(np.asarray(self.nominal.tool_rotation), np.asarray(self.nominal.tool_translation))

    def _register(self, model: ErrorModel, log: MeasurementLog) -> tuple[NDArray, NDArray]:
        """Tracker-from-base (4, 4) and the points (K, 3) or tool (4, 4) in the tool frame, on the nominal arm."""
        P, R, _ = model.pose_jacobian(np.zeros(48), log.joints)
        if log.kind == "points":
            m = log.points
            G = _kabsch(P, m.mean(axis=1))
            for _ in range(_ALTERNATIONS):
                u = np.einsum("nji,nkj->ki", R, _apply(_inverse(G), m) - P[:, None]) / len(P)
                G = _kabsch((P[:, None] + np.einsum("nij,kj->nki", R, u)).reshape(-1, 3), m.reshape(-1, 3))

            def stack(z: NDArray) -> NDArray:
                points = P[:, None] + np.einsum("nij,kj->nki", R, z[6:].reshape(-1, 3))
                return (_apply(_rigid(z[:3], z[3:6]), points) - m).ravel()

            start = np.concatenate([Rotation.from_matrix(G[:3, :3]).as_rotvec(), G[:3, 3], u.ravel()])
            z = least_squares(stack, start, method="lm", x_scale="jac").x
            return _rigid(z[:3], z[3:6]), z[6:].reshape(-1, 3)
        F = np.tile(np.eye(4), (len(P), 1, 1))
        F[:, :3, :3], F[:, :3, 3] = R, P
        T = np.tile(np.eye(4), (len(P), 1, 1))
        T[:, :3, :3], T[:, :3, 3] = log.rotations, log.positions
        G = _kabsch(P, log.positions)
        for _ in range(_ALTERNATIONS):
            X = _mean_transform(_inverse(F) @ _inverse(G) @ T)
            G = _mean_transform(T @ _inverse(X) @ _inverse(F))
        L = float(self.length_scale)

        def pose(z: NDArray) -> NDArray:
            M = _rigid(z[:3], z[3:6]) @ F @ _rigid(z[6:9], z[9:12])
            phi = Rotation.from_matrix(T[:, :3, :3] @ np.swapaxes(M[:, :3, :3], 1, 2)).as_rotvec()
            return np.hstack([T[:, :3, 3] - M[:, :3, 3], L * phi]).ravel()

        def vector(A: NDArray) -> NDArray:
            return np.concatenate([Rotation.from_matrix(A[:3, :3]).as_rotvec(), A[:3, 3]])

        z = least_squares(pose, np.concatenate([vector(G), vector(X)]), method="lm", x_scale="jac").x
        return _rigid(z[:3], z[3:6]), _rigid(z[6:9], z[9:12])

    def _stacked(
        self, model: ErrorModel, p: NDArray, local: NDArray, log: MeasurementLog, G: NDArray
    ) -> tuple[NDArray, NDArray]:
        """Residuals and their Jacobian in the base frame over the 48 errors (then the points' 3K coordinates)."""
        q = log.joints
        if log.kind == "pose":
            back = _inverse(G)
            X = np.hstack([_apply(back, log.positions), (back[:3, :3] @ log.rotations).reshape(-1, 9)])
            return residuals(model, p, X, q, float(self.length_scale))
        P, R, J = model.pose_jacobian(p, q)
        n, K = len(q), len(local)
        lever = np.einsum("nij,kj->nki", R, local)
        residual = _apply(_inverse(G), log.points) - (P[:, None] + lever)
        Jp = J[:, None, :3, :] - hat(lever) @ J[:, None, 3:, :]  # (n, K, 3, 48)
        Ju = np.zeros((n, K, 3, 3 * K))
        for k in range(K):
            Ju[:, k, :, 3 * k : 3 * k + 3] = R
        return residual.ravel(), -np.concatenate([Jp, Ju], axis=3).reshape(n * K * 3, 48 + 3 * K)

    def _identify(
        self, model: ErrorModel, log: MeasurementLog, G: NDArray, local: NDArray
    ) -> tuple[NDArray, NDArray, NDArray]:
        """The geometric errors (48,), the refined points or tool, and the indices of the errors estimated."""
        points = log.kind == "points"
        u0 = local if points else np.zeros((0, 3))
        _, J0 = self._stacked(model, np.zeros(48), u0, log, G)
        Jg = J0[:, :48]
        norms = np.linalg.norm(Jg, axis=0)
        if points:  # what the points' own coordinates cannot explain
            Q, _ = np.linalg.qr(J0[:, 48:])
            Jg = Jg - Q @ (Q.T @ Jg)
        remaining = np.linalg.norm(Jg, axis=0)
        dead = remaining <= _REDUNDANT * np.maximum(norms, np.finfo(float).tiny)
        Jg = np.where(dead, 0.0, Jg)
        kept, _ = identifiable(Jg / np.where(dead, 1.0, remaining), float(self.rcond))
        kept = kept[~dead[kept]]
        extra = 3 * len(u0)
        self._check_count(log, len(kept) + extra, f"{len(kept)} identifiable geometric errors and the registration")
        scale = np.concatenate([np.where(norms[kept] > 0, norms[kept], 1.0), np.ones(extra)])

        def unpack(z: NDArray) -> tuple[NDArray, NDArray]:
            p = np.zeros(48)
            x = z / scale
            p[kept] = x[: len(kept)]
            return p, x[len(kept) :].reshape(-1, 3)

        columns = np.concatenate([kept, 48 + np.arange(extra)])
        start = np.concatenate([np.zeros(len(kept)), u0.ravel()]) * scale
        solution = least_squares(
            lambda z: self._stacked(model, *unpack(z), log, G)[0],
            start,
            jac=lambda z: self._stacked(model, *unpack(z), log, G)[1][:, columns] / scale,
            method="lm",
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
        )
        p, u = unpack(solution.x)
        return p, (u if points else local), kept

    def _geometry(self, model: ErrorModel, p: NDArray) -> ChainGeometry:
        """The calibrated arm in its base frame, the flange as nominal and the (measured) tool after it."""
        fixed = model.fixed(p)
        flange = np.array(self.nominal.chain.links[5])
        tool = _inverse(flange) @ fixed[6]
        return ChainGeometry(
            origins=np.stack(fixed[:6]),
            axes=np.tile([0.0, 0.0, 1.0], (6, 1)),
            flange=flange,
            joint_limits=self.nominal.joint_limits,
            theta_offset=model.theta_offset + p[:6],
            tool_translation=tool[:3, 3],
            tool_rotation=Rotation.from_matrix(tool[:3, :3]).as_rotvec(),
            name=f"{self.nominal.name}-calibrated",
            reference=self.nominal.reference,
        )

    # --- the fitted model ----------------------------------------------------------------------
    def _predict_world(self, q: NDArray) -> tuple[NDArray, NDArray, NDArray | None]:
        """Tool position (n, 3), rotation (n, 3, 3) and points (n, K, 3) in the base frame, m."""
        P, R, _ = self._model.pose_jacobian(self.parameters_, q)
        if not self.n_points_:
            return P, R, None
        return P, R, P[:, None] + np.einsum("nij,kj->nki", R, self.flange_points_)

    def residuals(self, log: MeasurementLog) -> NDArray[np.float64]:
        """What the fitted model leaves out at ``log``'s joints, in the base frame.

        Returns
        -------
        ndarray, shape (n, 3K) m for ``target="points"``, or (n, 6) for ``"pose"``
            Measured minus predicted: per point its position (m); per pose its position (m), then
            the rotation vector (rad) of ``R_measured R_predicted^T``.
        """
        check_is_fitted(self)
        log = self._prepared(log)
        P, R, points = self._predict_world(log.joints)
        back = _inverse(self.tracker_from_base_)
        if points is not None:
            return (_apply(back, log.points) - points).reshape(len(log), -1)
        measured = back[:3, :3] @ log.rotations
        phi = Rotation.from_matrix(measured @ np.swapaxes(R, 1, 2)).as_rotvec()
        return np.hstack([_apply(back, log.positions) - P, phi])

    def predict_points(self, joints: ArrayLike, correction: ArrayLike | None = None) -> NDArray[np.float64]:
        """The measured points (n, K, 3) m in the tracker's frame at joints (n, 6) rad.

        ``correction`` (n, 3K) m, in the base frame, is added first (a learned residual,
        :meth:`residuals`' layout). For ``target="pose"`` there are no points: ``ValueError``.
        """
        check_is_fitted(self)
        if not self.n_points_:
            raise ValueError("predict_points: this calibration was fitted on poses (target='pose')")
        _, _, points = self._predict_world(as_joints(joints, "joints"))
        if correction is not None:
            points = points + np.asarray(correction, dtype=np.float64).reshape(points.shape)
        return _apply(self.tracker_from_base_, points)

    def predict_pose(self, joints: ArrayLike, correction: ArrayLike | None = None) -> NDArray[np.float64]:
        """The tool frame (n, 4, 4) m in the tracker's frame at joints (n, 6) rad.

        For ``target="points"`` with three points, the frame of the predicted triad; with fewer,
        ``ValueError``. ``correction``: as for :meth:`predict_points`, or (n, 6) for ``"pose"``.
        """
        check_is_fitted(self)
        q = as_joints(joints, "joints")
        if self.n_points_:
            if self.n_points_ != 3:
                raise ValueError(f"predict_pose: the tool frame needs three points, fitted on {self.n_points_}")
            from learners.measurements import triad_frames

            return triad_frames(self.predict_points(q, correction))
        P, R, _ = self._predict_world(q)
        if correction is not None:
            c = np.asarray(correction, dtype=np.float64).reshape(len(q), 6)
            P, R = P + c[:, :3], Rotation.from_rotvec(c[:, 3:]).as_matrix() @ R
        T = np.tile(np.eye(4), (len(q), 1, 1))
        T[:, :3, :3], T[:, :3, 3] = R, P
        return self.tracker_from_base_ @ T

    @property
    def identified_(self) -> dict[str, float]:
        """``name -> estimate`` (m, rad) of the geometric errors estimated."""
        check_is_fitted(self)
        return {PARAMETER_NAMES[j]: float(self.parameters_[j]) for j in np.flatnonzero(self.identifiable_)}

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "tracker_from_base_")


class ResidualGP(BaseEstimator):
    """A calibration, then a Gaussian process on what it leaves out, joint angles in.

    The GP (scikit-learn's ``GaussianProcessRegressor``: a constant times an ARD RBF kernel over
    the six joint angles, plus a ``WhiteKernel``, targets normalised) learns the calibrated model's
    residuals on the training log (:meth:`TrackerCalibration.residuals`); its hyperparameters
    maximise the marginal likelihood of that training log alone.

    Parameters
    ----------
    calibration : TrackerCalibration
        Cloned and fitted in :meth:`fit`.
    n_restarts : int >= 0
        Restarts of the marginal-likelihood optimiser from random hyperparameters.
    random_state : int, optional
        Seeds the restarts.

    Attributes
    ----------
    calibration_ : TrackerCalibration
        The fitted calibration.
    gp_ : sklearn.gaussian_process.GaussianProcessRegressor
        The fitted GP; ``gp_.kernel_`` holds the chosen hyperparameters.
    """

    def __init__(
        self, calibration: TrackerCalibration, *, n_restarts: int = 1, random_state: int | None = None
    ) -> None:
        self.calibration = calibration
        self.n_restarts = n_restarts
        self.random_state = random_state

    def fit(self, log: MeasurementLog) -> ResidualGP:
        """Fit the calibration, then the GP on its residuals at ``log``'s joints."""
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

        calibration = clone(self.calibration).fit(log)
        kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(6), (1e-2, 1e2)) + WhiteKernel(0.1, (1e-5, 1e1))
        gp = GaussianProcessRegressor(
            kernel, normalize_y=True, n_restarts_optimizer=self.n_restarts, random_state=self.random_state
        )
        with warnings.catch_warnings():
            # A length scale at its upper bound is a joint the residuals do not depend on: expected, not a failure.
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(log.joints, calibration.residuals(log))
        self.calibration_, self.gp_ = calibration, gp
        return self

    def _correction(self, joints: ArrayLike) -> tuple[NDArray, NDArray]:
        check_is_fitted(self)
        q = as_joints(joints, "joints")
        return q, self.gp_.predict(q).reshape(len(q), -1)

    def predict_points(self, joints: ArrayLike) -> NDArray[np.float64]:
        """The measured points (n, K, 3) m in the tracker's frame, the GP's correction added."""
        return self.calibration_.predict_points(*self._correction(joints))

    def predict_pose(self, joints: ArrayLike) -> NDArray[np.float64]:
        """The tool frame (n, 4, 4) m in the tracker's frame, the GP's correction added."""
        return self.calibration_.predict_pose(*self._correction(joints))

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "gp_")


def held_out_errors(model: Any, log: MeasurementLog, target: str) -> dict[str, NDArray[np.float64]]:
    """A fitted model's errors on ``log``: position (n,) m and, where a tool frame exists, orientation (n,) rad.

    ``target="points"``: the mean over the points of their position errors, and for three points
    the angle between the measured and predicted triad frames; ``"pose"``: the tool frame's origin
    and orientation errors (for a log of points, of their triad frames).
    """
    if target == "points":
        predicted = model.predict_points(log.joints)
        errors = {"position": np.linalg.norm(predicted - log.points, axis=2).mean(axis=1)}
        if log.n_points == 3:
            from learners.measurements import triad_frames

            errors["orientation"] = geodesic_angle(triad_frames(predicted)[:, :3, :3], log.as_poses().rotations)
        return errors
    poses = log.as_poses()
    predicted = model.predict_pose(poses.joints)
    return {
        "position": np.linalg.norm(predicted[:, :3, 3] - poses.positions, axis=1),
        "orientation": geodesic_angle(predicted[:, :3, :3], poses.rotations),
    }


def export_calibration(calibration: TrackerCalibration, folder: str | os.PathLike[str]) -> dict[str, Path]:
    """Write the calibrated arm as ``calibrated.urdf`` and the fitted calibration as ``calibration.joblib``.

    The URDF (:func:`ik_env.urdf.urdf_text`, primitive shapes) has the calibrated joint origins,
    the encoder offsets folded into them (a reading of 0 is the calibrated zero), and a fixed link
    ``tool0`` at the measured tool frame (``target="pose"``; the flange otherwise): loaded with
    ``ik_env.load_urdf`` its forward kinematics is the calibrated model's, in the arm's base frame.
    The joblib file holds the whole estimator (registration, points, parameters).

    Returns
    -------
    dict of str to Path
        ``{"urdf": ..., "model": ...}``.
    """
    from joblib import dump

    check_is_fitted(calibration)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    g = calibration.calibrated_geometry_
    origins, _, flange = np.array(g.origins), None, np.array(g.flange)
    for i in range(6):
        c, s = np.cos(g.theta_offset[i]), np.sin(g.theta_offset[i])
        turn = np.eye(4)
        turn[:2, :2] = [[c, -s], [s, c]]
        origins[i] = origins[i] @ turn
    zeroed = ChainGeometry(
        origins=origins, axes=np.tile([0.0, 0.0, 1.0], (6, 1)), flange=flange, joint_limits=g.joint_limits, name=g.name
    )
    tool = _rigid(np.asarray(g.tool_rotation), np.asarray(g.tool_translation))
    text = urdf_text(zeroed)
    rpy = Rotation.from_matrix(tool[:3, :3]).as_euler("xyz")
    joint = (
        '<link name="tool0"/>\n<joint name="tool0_joint" type="fixed"><parent link="frame6"/><child link="tool0"/>'
        f'<origin xyz="{" ".join(f"{float(v):.17g}" for v in tool[:3, 3])}" '
        f'rpy="{" ".join(f"{float(v):.17g}" for v in rpy)}"/></joint>\n'
    )
    text = text.replace("</robot>", joint + "</robot>")
    paths = {"urdf": folder / "calibrated.urdf", "model": folder / "calibration.joblib"}
    paths["urdf"].write_text(text)
    dump(calibration, paths["model"])
    return paths
