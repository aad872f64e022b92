"""``DecomposedIK``'s every solution, and its answer on the branch of a ``q_hint``.

The decomposition's own forward models (tau's theta -> cross-point, phi_0's nu -> orientation
features, ``decomposition.fitted``) are solved again from starts on every branch: tau from the
nominal arm's four closed-form arm configurations of the cross-point (two shoulders, two elbows),
phi_0, for each arm configuration reached, from the nominal wrist's two flips. Where the nominal
arm has no closed form, tau starts from its own answer and the octants of the training box, phi_0
from its own answer. A component without a forward model (a nearest-neighbour table, a PSOM)
answers once, as in ``predict``.

With a ``q_hint`` the same forward models are solved from the hint itself (a damped Newton step
from the previous answer along a path stays on its branch); an answer that does not reach the
pose inside the joint limits that way is left to the operation's own search.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.utils.validation import check_is_fitted

from decomposition._base import orientation_features, split_poses
from decomposition.fitted import FittedDecomposition, forward_model
from decomposition.residual import closed_form, nominal_component
from decomposition.solutions import Solutions, box_starts, collect, damped_least_squares
from decomposition.validation import check_hint
from decomposition.weighted import check_weights, search_starts, split_query, weighted_answer

__all__ = ["SolutionQueries", "decomposition_solutions", "differentiable", "tracked"]

Model = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]
Solver = Callable[[NDArray[np.float64], NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]

_ROOT = 1e-9  # m: tau's forward model reaches a cross-point when its search ends this close
_STEP = 1e-5  # rad: central differences of a forward model err by 1e-11 of its curvature and rounding


def differentiable(component: Any) -> Model | None:
    """f(y) (n, d) and df/dy (n, d, k) of a fitted inverse component's forward model, or None.

    The Jacobian by central differences of step 1e-5 rad, all 2k + 1 evaluations in one call.

    Parameters
    ----------
    component : fitted estimator
        ``DecomposedIK.tau_`` or ``phi0_``.

    Returns
    -------
    callable or None
        None where the component has no forward model (``decomposition.fitted.forward_model``).
    """
    forward = forward_model(component)
    if forward is None:
        return None

    def model(Y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n, k = Y.shape
        shifts = _STEP * np.eye(k)
        stacked = np.concatenate([Y, (Y[:, None] + shifts).reshape(-1, k), (Y[:, None] - shifts).reshape(-1, k)])
        values = forward(stacked)
        plus, minus = values[n : n + n * k].reshape(n, k, -1), values[n + n * k :].reshape(n, k, -1)
        return values[:n], np.swapaxes(plus - minus, 1, 2) / (2.0 * _STEP)

    return model


def _solved(
    model: Model | None, own: Callable[[], NDArray], targets: NDArray, seeds: NDArray | None, solve: Solver | None
) -> tuple[NDArray, NDArray]:
    """Each row's candidates (n, s, 3) and their misfits (n, s): the seeds (n, s, 3) solved on ``model``
    (by ``solve`` where given: the compiled search), or the component's own answer (misfit 0: nothing to
    judge it by)."""
    if model is None or seeds is None:
        answer = own()[:, None]
        return answer, np.zeros(answer.shape[:2])
    n, s, _ = seeds.shape
    targets, starts = np.repeat(targets, s, axis=0), seeds.reshape(n * s, -1)
    solution, misfit = damped_least_squares(model, targets, starts) if solve is None else solve(targets, starts)
    return solution.reshape(n, s, -1), misfit.reshape(n, s)


def decomposition_solutions(
    fitted: FittedDecomposition,
    position: NDArray[np.float64],
    rotation: NDArray[np.float64],
    *,
    limits: NDArray[np.float64],
    tolerance: float,
    hint: NDArray[np.float64] | None,
    reference: NDArray[np.float64],
    starts: NDArray[np.float64],
    solvers: dict[str, Solver] | None = None,
) -> Solutions:
    """Every configuration (theta, nu) whose self-check is within ``tolerance`` of each pose (module docstring).

    Parameters
    ----------
    fitted : FittedDecomposition
    position, rotation : ndarray, shape (n, 3) m and (n, 3, 3)
        The poses.
    limits : ndarray, shape (6, 2), rad
        The joint limits that ``inside_limits`` judges.
    tolerance : float, m
        The self-check residual up to which a configuration reaches its pose.
    hint : ndarray, shape (n, 6), rad, or None
    reference : ndarray, shape (6,), rad
        The centre of the training joints: where angles are turned to without a hint.
    starts : ndarray, shape (m, 3), rad
        tau's starts where the nominal arm has no closed form.
    solvers : dict, optional
        Compiled solves of tau's and phi_0's forward models (``decomposition._compiled.compiled_solvers``),
        used instead of the numpy damped least squares.

    Returns
    -------
    Solutions
    """
    n = len(position)
    cross = position - rotation @ fitted.tool_offset
    nominal = closed_form(fitted.nominal) is not None
    tau, phi0 = differentiable(fitted.tau), differentiable(fitted.phi0)
    seeds = None
    if tau is not None and nominal:
        seeds = nominal_component(fitted.nominal, "tau", fitted.theta0)(cross)
    elif tau is not None:
        seeds = np.concatenate([fitted.ask("tau", cross, 3)[:, None], np.broadcast_to(starts, (n, *starts.shape))], 1)
    solvers = solvers or {}
    theta, misfit = _solved(tau, lambda: fitted.ask("tau", cross, 3), cross, seeds, solvers.get("tau"))
    a = theta.shape[1]
    theta = theta.reshape(n * a, 3)
    turned = np.repeat(rotation, a, axis=0)
    omega0 = fitted.rotation_to_reference(theta)
    features = orientation_features(omega0 @ turned, fitted.orientation)
    wrist = None
    if phi0 is not None and nominal:
        wrist = nominal_component(fitted.nominal, "phi0", fitted.theta0, fitted.orientation)(features)
    elif phi0 is not None:
        wrist = fitted.ask("phi0", features, 3)[:, None]
    nu, _ = _solved(phi0, lambda: fitted.ask("phi0", features, 3), features, wrist, solvers.get("phi0"))
    b = nu.shape[1]
    theta_all = np.repeat(theta, b, axis=0)
    residual, _ = fitted.check(
        theta_all,
        nu.reshape(-1, 3),
        np.repeat(position, a * b, axis=0),
        np.repeat(turned, b, axis=0),
        np.repeat(omega0, b, axis=0),
    )
    joints = np.hstack([theta_all, nu.reshape(-1, 3)]).reshape(n, a * b, 6)
    residual = residual.reshape(n, a * b)
    # tau's forward model maps 3 joints to 3 coordinates: where the cross-point is within reach its
    # search ends at a root (1e-15 m); a least-squares minimum short of it is another branch's
    # reach ending. Without a position model (NaN) every candidate stands: the learner cannot tell.
    root = np.repeat(misfit.reshape(-1) <= _ROOT, b).reshape(n, a * b)
    reached = root & (np.isnan(residual) | (residual <= tolerance))
    return collect(joints, residual, reached, limits, hint, reference)


def tracked(
    fitted: FittedDecomposition,
    position: NDArray[np.float64],
    rotation: NDArray[np.float64],
    hint: NDArray[np.float64],
    *,
    limits: NDArray[np.float64],
    tolerance: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]] | None:
    """Answers on the branch of ``hint`` (n, 6) rad: tau's and phi_0's forward models solved from it.

    Parameters
    ----------
    fitted : FittedDecomposition
    position, rotation : ndarray, shape (n, 3) m and (n, 3, 3)
    hint : ndarray, shape (n, 6), rad
    limits : ndarray, shape (6, 2), rad
    tolerance : float, m
        The self-check residual up to which an answer reaches its pose.

    Returns
    -------
    joints : ndarray, shape (n, 6), rad
    residual : ndarray, shape (n,), m
    kept : ndarray of bool, shape (n,)
        The answers that reach their pose inside ``limits``; the others are to be searched otherwise.
    None
        Where tau or phi_0 has no forward model.
    """
    tau, phi0 = differentiable(fitted.tau), differentiable(fitted.phi0)
    if tau is None or phi0 is None:
        return None
    cross = position - rotation @ fitted.tool_offset
    theta, _ = damped_least_squares(tau, cross, hint[:, :3])
    omega0 = fitted.rotation_to_reference(theta)
    nu, _ = damped_least_squares(phi0, orientation_features(omega0 @ rotation, fitted.orientation), hint[:, 3:])
    residual, _ = fitted.check(theta, nu, position, rotation, omega0)
    joints = np.hstack([theta, nu])
    inside = np.all((joints >= limits[:, 0]) & (joints <= limits[:, 1]), axis=1)
    return joints, residual, inside & (residual <= tolerance)


def _blind_only(estimator: Any, method: str) -> None:
    if getattr(estimator, "payload_input_", False):
        raise ValueError(
            f"{method} answers for no payload: a DecomposedIK(payload_input=True) answers by predict(X, payload=...)"
        )


class SolutionQueries:
    """``DecomposedIK.predict_all`` (every configuration its components reach), ``predict_weighted``, ``outside``."""

    def fitted_decomposition(self) -> FittedDecomposition:
        """What the fit has learned, as a value: the components, t, theta_0 and the nominal arm.

        Returns
        -------
        FittedDecomposition
            The fitted components themselves, not copies: it answers as the estimator does now.
        """
        check_is_fitted(self)
        return FittedDecomposition.of(self, self._component_kernels())

    def predict_all(self, X: ArrayLike, q_hint: ArrayLike | None = None) -> Solutions:
        """Every configuration the learned decomposition reaches each pose (n, 12) with.

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.
        q_hint : array-like, shape (n, 6), rad, optional
            A guess of each answer (the previous one along a path), inside the joint limits of
            ``nominal_geometry_``: the solutions are ordered by their distance to it, nearest first.

        Returns
        -------
        Solutions
            Per pose the configurations whose self-check is within ``self_check_tolerance``
            (up to 8: both shoulders, both elbows, both wrist flips), their residuals (m) and
            whether they lie inside the joint limits of ``nominal_geometry_``. Complete where the
            nominal arm has a closed form (``ik_env.opw_structure``) and tau and phi_0 have
            forward models (``learners.exact_decomposition``); a component without one (a
            nearest-neighbour table) gives its one answer.
        """
        # Imported here: decomposition._compiled imports the branch search, which imports this module.
        from decomposition._compiled import compiled_solvers
        from decomposition._compiled_solutions import compiled_solutions

        fast = compiled_solutions(self, X, q_hint, self._component_kernels()) if hasattr(self, "tau_") else None
        if fast is not None:
            return fast
        X = self._validate_query(X)
        _blind_only(self, "predict_all")
        limits = self.nominal_geometry_.joint_limits
        hint = check_hint(q_hint, len(X), 6, limits)
        position, rotation = split_poses(X)
        return decomposition_solutions(
            self.fitted_decomposition(),
            position,
            rotation,
            limits=limits,
            tolerance=float(self.self_check_tolerance),
            hint=hint,
            reference=(self.joint_low_ + self.joint_high_) / 2.0,
            starts=box_starts(self.joint_low_[:3], self.joint_high_[:3]),
            solvers=compiled_solvers(self, self._component_kernels()),
        )

    def predict_weighted(
        self,
        X: ArrayLike,
        weights: ArrayLike | None = None,
        q_hint: ArrayLike | None = None,
        return_residual: bool = False,
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joints (n, 6) rad minimising a weighted misfit of poses (n, 12), or of positions (n, 3) alone.

        The misfit is the decomposition's own forward models' (``predict_pose``): ``w_pos |p(q) -
        p|^2 + w_ori (0.1 m/rad)^2 |R(q) - R|_F^2``, minimised inside the joint limits of
        ``nominal_geometry_`` by damped least squares (``decomposition.weighted``).

        Parameters
        ----------
        X : array-like, shape (n, 12) or (n, 3)
            Poses (position in m, then rotation row-major), or positions (m) alone: the
            orientation is then free and stays near the start's.
        weights : (float, float), optional
            (w_pos, w_ori), both >= 0 and not both 0; default (1, 1) for poses, (1, 0) for
            positions (a position-only query takes no orientation weight).
        q_hint : array-like, shape (n, 6), rad, optional
            Where the search starts (the previous answer along a path), inside the joint limits;
            default the first of ``predict_all``'s solutions for poses; for positions (and poses
            out of reach) the centre of the training joints, then the centres of the octants of
            the arm joints' limits (the first that does best: ``decomposition.weighted``).
        return_residual : bool
            Also return each answer's misfit: the position's (m) for positions, the self-check
            (``decomposition.pose_misfit``, m) for poses.

        Returns
        -------
        joints : ndarray, shape (n, 6), rad
        residual : ndarray, shape (n,), m
            Only with ``return_residual``.

        Raises
        ------
        ValueError
            For a tau without a forward model (a nearest-neighbour table): there is nothing to minimise.
        """
        check_is_fitted(self)
        _blind_only(self, "predict_weighted")
        X = split_query(X, self)
        w = check_weights(weights, X.shape[1] == 3)
        limits = self.nominal_geometry_.joint_limits
        hint = check_hint(q_hint, len(X), 6, limits)
        fitted = self.fitted_decomposition()
        if forward_model(fitted.tau) is None:
            raise ValueError(
                f"predict_weighted needs a tau with a forward model (learners.InverseByForward), got "
                f"{type(fitted.tau).__name__}: predict_all or predict answer without one"
            )
        reference = (self.joint_low_ + self.joint_high_) / 2.0
        start = search_starts(X, hint, reference, limits, self.predict_all)

        def pose_at(q: NDArray[np.float64], rows: NDArray[np.int_]) -> tuple[NDArray, NDArray]:
            pose = fitted.predict_pose(q)
            return pose.position, pose.rotation

        joints, residual = weighted_answer(pose_at, X, w, start, limits, hint)
        return (joints, residual) if return_residual else joints

    def outside(self, X: ArrayLike) -> NDArray[np.bool_]:
        """Whether each pose (n, 12) lies outside what the learner was trained on, shape (n,).

        Parameters
        ----------
        X : array-like, shape (n, 12)
            Poses: position (m), then rotation row-major.

        Returns
        -------
        ndarray of bool, shape (n,)
            True where the cross-point X - Omega t, tau's input, is farther from every one tau was
            trained on than half the diagonal of their extent (``DirectIK``'s Notes). The
            orientation is not judged: which ones are reachable depends on theta.
        """
        position, rotation = split_poses(self._validate_query(X))
        return self.training_range_.outside(position - rotation @ self.tool_offset_)
