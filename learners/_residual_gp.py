"""``ResidualGP``: a tracker calibration, then a Gaussian process on what it leaves out."""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, clone
from sklearn.utils.validation import check_is_fitted

from ik_env import as_joints
from learners._measurement_log import MeasurementLog
from learners._tracker_calibration import TrackerCalibration

__all__ = ["ResidualGP"]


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
