"""``TrackerCalibration``: the tracker registered to the arm, then the arm's geometry identified, from a log.

The estimator: its parameters, the checks of the log and target, the fitted attributes and the
predictions in the tracker's frame. The fitting maths is :mod:`learners._tracker_fit`'s.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from ik_env import ArmGeometry, ChainGeometry, as_joints
from ik_env.closed_form import homogeneous, invert
from learners._error_model import PARAMETER_NAMES, ErrorModel
from learners._measurement_log import MeasurementLog, triad_frames
from learners._rigid import apply, rigid
from learners._tracker_fit import check_count, identify, register

__all__ = ["TrackerCalibration"]

_TARGETS = ("points", "pose")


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
        what = "the registration and the " + ("flange points" if K else "tool")
        check_count(log, 6 + extra, what, self.equations_per_parameter)
        G, local = register(model, log, self.length_scale)
        p = np.zeros(48)
        kept = np.array([], dtype=np.intp)
        if K == 0:
            model.links[5] = model.links[5] @ local
        if self.calibrate:
            p, local, kept = identify(
                model,
                log,
                G,
                local,
                length_scale=self.length_scale,
                rcond=self.rcond,
                equations_per_parameter=self.equations_per_parameter,
            )
            base = np.array(model.base)
            G = G @ base @ rigid(p[9:12], p[6:9]) @ invert(base)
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
            fitted["tool_"] = invert(flange @ self._nominal_tool()) @ model.fixed(p)[6]
        fitted["calibrated_geometry_"] = self._geometry(model, p)
        vars(self).update(fitted)
        prediction = self._predict_world(q)
        if K:
            error = np.linalg.norm(apply(invert(G), log.points) - prediction[2], axis=2)
        else:
            error = np.linalg.norm(apply(invert(G), log.positions) - prediction[0], axis=1)
        self.position_rms_ = float(np.sqrt(np.mean(error**2)))
        return self

    def _nominal_tool(self) -> NDArray[np.float64]:
        return rigid(np.asarray(self.nominal.tool_rotation), np.asarray(self.nominal.tool_translation))

    def _geometry(self, model: ErrorModel, p: NDArray) -> ChainGeometry:
        """The calibrated arm in its base frame, the flange as nominal and the (measured) tool after it."""
        fixed = model.fixed(p)
        flange = np.array(self.nominal.chain.links[5])
        tool = invert(flange) @ fixed[6]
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
        back = invert(self.tracker_from_base_)
        if points is not None:
            return (apply(back, log.points) - points).reshape(len(log), -1)
        measured = back[:3, :3] @ log.rotations
        phi = Rotation.from_matrix(measured @ np.swapaxes(R, 1, 2)).as_rotvec()
        return np.hstack([apply(back, log.positions) - P, phi])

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
        return apply(self.tracker_from_base_, points)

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
            return triad_frames(self.predict_points(q, correction))
        P, R, _ = self._predict_world(q)
        if correction is not None:
            c = np.asarray(correction, dtype=np.float64).reshape(len(q), 6)
            P, R = P + c[:, :3], Rotation.from_rotvec(c[:, 3:]).as_matrix() @ R
        return self.tracker_from_base_ @ homogeneous(P, R)

    @property
    def identified_(self) -> dict[str, float]:
        """``name -> estimate`` (m, rad) of the geometric errors estimated."""
        check_is_fitted(self)
        return {PARAMETER_NAMES[j]: float(self.parameters_[j]) for j in np.flatnonzero(self.identifiable_)}

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "tracker_from_base_")
