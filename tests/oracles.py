"""Test helpers: exact component functions of the decomposition as plug-in regressors, a plain
fit/predict regressor, and a pure-numpy robot.

Exact component functions:

Each solves its function from the robot's analytic kinematics: the forward ones directly, the
inverse ones by Gauss-Newton to machine precision, started at the output of the nearest
training input (so a branch of a multivalued IK is kept).
"""

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from decomposition import orientation_features
from ik_env import PUMA560, Perturbation, as_joints, cross_point, forward_kinematics, make_workspace


class _Inverse:
    def __init__(self, geometry, theta0):
        self.geometry, self.theta0 = geometry, np.asarray(theta0)

    def fit(self, X, y):
        self.tree_, self.y_ = cKDTree(X), np.asarray(y)
        return self

    def predict(self, X):
        X = np.asarray(X)
        _, nearest = self.tree_.query(X)
        out = np.empty((len(X), 3))
        for i, (x, start) in enumerate(zip(X, self.y_[nearest], strict=True)):
            solution = least_squares(
                lambda v, x=x: self.residual(v) - x, start, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15
            )
            out[i] = solution.x
        return out


class OracleTau(_Inverse):
    """X* (3,) m -> theta: the cross-point's position IK."""

    def residual(self, theta):
        return cross_point(self.geometry, np.concatenate([theta, np.zeros(3)]))[0]


class OraclePhi0(_Inverse):
    """Orientation features at theta_0 -> nu."""

    def __init__(self, geometry, theta0, orientation):
        super().__init__(geometry, theta0)
        self.orientation = orientation

    def residual(self, nu):
        rotation = forward_kinematics(self.geometry, np.concatenate([self.theta0, nu])).rotation
        return orientation_features(rotation, self.orientation)[0]


class OracleOmega0:
    """theta -> Omega_0(theta) = R(theta_0, nu) R(theta, nu)^T (any nu), 9 elements."""

    def __init__(self, geometry, theta0):
        self.geometry, self.theta0 = geometry, np.asarray(theta0)

    def fit(self, X, y):
        return self

    def predict(self, X):
        n = len(X)
        at_reference = forward_kinematics(
            self.geometry, np.hstack([np.broadcast_to(self.theta0, (n, 3)), np.zeros((n, 3))])
        )
        at_theta = forward_kinematics(self.geometry, np.hstack([X, np.zeros((n, 3))]))
        return (at_reference.rotation @ np.swapaxes(at_theta.rotation, 1, 2)).reshape(n, 9)


class OraclePhi0Inverse(OracleOmega0):
    """nu -> R(theta_0, nu), 9 elements."""

    def predict(self, X):
        n = len(X)
        return forward_kinematics(self.geometry, np.hstack([np.broadcast_to(self.theta0, (n, 3)), X])).rotation.reshape(
            n, 9
        )


class PlainNearest:
    """Not a scikit-learn estimator: only fit and predict (a 1-NN written by hand)."""

    def fit(self, X, y):
        self.X_, self.y_ = np.asarray(X), np.asarray(y)
        return self

    def predict(self, X):
        distances = ((np.asarray(X)[:, None, :] - self.X_[None]) ** 2).sum(axis=2)
        return self.y_[distances.argmin(axis=1)]


class NumpyPuma:
    """A robot that is not the PyBullet one: the analytic PUMA 560 (perturbed if asked), five members
    of ik_env.Robot and a counter."""

    def __init__(self, perturbation=None, workspace="paper-nn"):
        self.nominal_geometry = PUMA560
        self.geometry = PUMA560.perturbed(perturbation or Perturbation())
        self.workspace = make_workspace(workspace, PUMA560)
        self.movements = 0

    def move(self, joints, rng=None):
        q = as_joints(joints, "joints")
        self.movements += len(q)
        return forward_kinematics(self.geometry, q)

    def true_pose(self, joints):
        return forward_kinematics(self.geometry, as_joints(joints, "joints"))

    def perturb(self, perturbation):
        self.geometry = self.geometry.perturbed(perturbation)
