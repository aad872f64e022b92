"""The translation offset DeltaX(Omega) = Omega t: the cross-point seen from the gripper.

For an arm whose last three axes cross at X*, the gripper point is X = X* + Omega t with t a
constant vector in the gripper frame (paper eq. 1). Three ways to get t:

- ``offset_from_three_observations``: the paper's procedure (Sec. III). Observe a pose, step
  nu_3 alone, then nu_2 alone; each step gives that joint's axis; X* is the midpoint of the
  shortest segment between the two axes.
- ``offset_from_sensed``: least squares over poses observed with a cross-point sensor.
- ``nominal_offset``: from a geometry's wrist centre and tool, spending nothing.

``offset_from_records`` picks among them for a learner's records.

The wrist check: where the last three axes miss each other (``geometry.wrist_offset > 0``, as
on a UR5), no constant t makes X - Omega t independent of the wrist joints, and the
decomposition becomes approximate. ``fixed_arm_residual`` and ``wrist_residual`` measure that
from the data (the misfit of the least-squares t with the arm held), ``wrist_warning`` words it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from decomposition.records import Records
from ik_env import ArmGeometry, Pose, rotation_from_rotvec, trig_basis

__all__ = [
    "axis_of_rotation_step",
    "changed_offset",
    "closest_point_between_lines",
    "cross_point_inputs",
    "fixed_arm_residual",
    "nominal_offset",
    "offset_from_fixed_arm",
    "offset_from_records",
    "offset_from_samples",
    "offset_from_sensed",
    "offset_from_three_observations",
]


def nominal_offset(geometry: ArmGeometry) -> NDArray[np.float64]:
    """The offset t (3,) m, in the gripper frame, of a geometry taken at its word.

    The wrist centre seen from the tool frame, negated: ``X* = X - Omega t``. Any arm
    description works (``geometry.wrist_centre_flange`` is constant in the flange frame).

    Parameters
    ----------
    geometry : ArmGeometry
        The arm's description: its wrist centre in the flange frame and its tool (translation, m;
        rotation vector, rad).

    Returns
    -------
    ndarray, shape (3,), m
        t in the gripper (tool) frame.
    """
    tool_R = rotation_from_rotvec(geometry.tool_rotation)[0]
    return tool_R.T @ (geometry.tool_translation - geometry.wrist_centre_flange)


def offset_from_sensed(
    position: ArrayLike, rotation: NDArray[np.float64], cross_point: ArrayLike
) -> NDArray[np.float64]:
    """Least-squares t from gripper poses and sensed cross-points: mean of Omega^T (X - X*).

    Parameters
    ----------
    position : array-like, shape (n, 3), m
    rotation : ndarray, shape (n, 3, 3)
    cross_point : array-like, shape (n, 3), m

    Returns
    -------
    ndarray, shape (3,), m
    """
    local = np.einsum("nji,nj->ni", rotation, np.asarray(position) - np.asarray(cross_point))
    return local.mean(axis=0)


def axis_of_rotation_step(
    p0: NDArray[np.float64], R0: NDArray[np.float64], p1: NDArray[np.float64], R1: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The fixed axis of the rigid motion that took pose (p0, R0) to (p1, R1).

    Parameters
    ----------
    p0, p1 : ndarray, shape (3,), m
        The gripper's positions before and after the step of one joint.
    R0, R1 : ndarray, shape (3, 3)
        Its orientations before and after.

    Returns
    -------
    point : ndarray, shape (3,), m
        The point of the axis nearest to the midpoint of p0 and p1.
    direction : ndarray, shape (3,)
        Unit direction of the axis.

    Raises
    ------
    ValueError
        When the step did not rotate the gripper (no axis to find).
    """
    R = R1 @ R0.T  # world-frame rotation of the step
    skew = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    norm = np.linalg.norm(skew)
    if norm < 1e-9:
        raise ValueError("the step did not rotate the gripper: cannot find the joint axis (use a larger step)")
    direction = skew / norm
    # Points c of the axis satisfy (I - R) c = p1 - R p0; the minimum-norm solution plus a shift
    # along the axis to the point nearest the two observations.
    c, *_ = np.linalg.lstsq(np.eye(3) - R, p1 - R @ p0, rcond=None)
    middle = 0.5 * (p0 + p1)
    return c + direction * np.dot(middle - c, direction), direction


def closest_point_between_lines(
    p1: NDArray[np.float64], u1: NDArray[np.float64], p2: NDArray[np.float64], u2: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Midpoint of the shortest segment between lines p1 + s u1 and p2 + t u2 (unit u).

    Parameters
    ----------
    p1, p2 : ndarray, shape (3,), m
        A point of each line.
    u1, u2 : ndarray, shape (3,)
        The lines' unit directions.

    Returns
    -------
    ndarray, shape (3,), m
        The point nearest to both lines (where they cross, if they do).

    Raises
    ------
    ValueError
        When the lines are parallel.
    """
    w = p1 - p2
    b = np.dot(u1, u2)
    denominator = 1.0 - b * b
    if denominator < 1e-12:
        raise ValueError("the two axes are parallel: cannot locate the cross-point")
    s = (b * np.dot(u2, w) - np.dot(u1, w)) / denominator
    t = (np.dot(u2, w) - b * np.dot(u1, w)) / denominator
    return 0.5 * ((p1 + s * u1) + (p2 + t * u2))


def offset_from_three_observations(
    position: ArrayLike, rotation: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The paper's estimate of the cross-point from three observed poses.

    Parameters
    ----------
    position : array-like, shape (3, 3), m
        Gripper positions at a configuration, after a step of nu_3 alone, then of nu_2 alone.
    rotation : array-like, shape (3, 3, 3)
        The three orientations.

    Returns
    -------
    offset : ndarray, shape (3,), m
        t in the gripper frame, averaged over the three observations.
    cross_point : ndarray, shape (3,), m
        The estimated X* (it does not move when only wrist joints move).
    """
    p, R = np.asarray(position, dtype=np.float64), np.asarray(rotation, dtype=np.float64)
    if p.shape != (3, 3) or R.shape != (3, 3, 3):
        raise ValueError(f"need 3 positions (3, 3) and 3 rotations (3, 3, 3), got {p.shape} and {R.shape}")
    axis6 = axis_of_rotation_step(p[0], R[0], p[1], R[1])
    axis5 = axis_of_rotation_step(p[1], R[1], p[2], R[2])
    x_star = closest_point_between_lines(*axis6, *axis5)
    offset = np.einsum("nji,nj->ni", R, p - x_star).mean(axis=0)
    return offset, x_star


def _fixed_arm_fit(
    position: ArrayLike, rotation: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Least squares of X_i = X* + Omega_i t: (t, X*, residual vectors (n, 3) m)."""
    p, R = np.asarray(position, dtype=np.float64), np.asarray(rotation, dtype=np.float64)
    n = len(p)
    design = np.zeros((3 * n, 6))
    design[:, :3] = np.tile(np.eye(3), (n, 1))
    design[:, 3:] = R.reshape(3 * n, 3)
    solution, _, rank, _ = np.linalg.lstsq(design, p.reshape(-1), rcond=None)
    if rank < 6:
        raise ValueError(f"the {n} wrist movements do not determine the cross-point (rank {rank} of 6)")
    return solution[3:], solution[:3], (p.reshape(-1) - design @ solution).reshape(n, 3)


def offset_from_fixed_arm(position: ArrayLike, rotation: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares t and X* from poses observed with the arm joints fixed and the wrist moving.

    With theta fixed the cross-point does not move, so X_i = X* + Omega_i t for every
    observation: six unknowns, linear. It needs at least three observations whose
    orientations differ about two axes (the paper's three steps are the minimum) and averages
    sensor noise over all of them.

    Parameters
    ----------
    position : array-like, shape (n, 3), m
    rotation : array-like, shape (n, 3, 3)

    Returns
    -------
    offset : ndarray, shape (3,), m
    cross_point : ndarray, shape (3,), m
    """
    offset, cross, _ = _fixed_arm_fit(position, rotation)
    return offset, cross


def fixed_arm_residual(position: ArrayLike, rotation: ArrayLike) -> float:
    """How far poses with the arm held are from having one cross-point: RMS misfit (m).

    The root mean square, over the observations, of the distance between the observed
    gripper point X_i and X* + Omega_i t with the least-squares X* and t
    (:func:`offset_from_fixed_arm`). 0 (to rounding) for a spherical wrist without noise; of
    the order of the wrist's offset (``geometry.wrist_offset``) when the last three axes miss
    each other and the movements turn all three wrist joints.

    Parameters
    ----------
    position : array-like, shape (n, 3), m
        Gripper positions, n >= 3, with theta fixed and the wrist moving.
    rotation : array-like, shape (n, 3, 3)

    Returns
    -------
    float, m
    """
    _, _, residual = _fixed_arm_fit(position, rotation)
    return float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))


def cross_point_inputs(pose: Pose, offset: NDArray[np.float64], *, sensed: bool) -> NDArray[np.float64]:
    """The cross-points X* (n, 3) m of observed poses: sensed where asked and reported, else X - Omega t.

    Parameters
    ----------
    pose : Pose
        Observed poses: positions (n, 3) m, rotations (n, 3, 3) and, with a sensor, cross-points (n, 3) m.
    offset : ndarray, shape (3,), m
        t in the gripper frame.
    sensed : bool
        Use the sensed cross-points where the poses carry them.

    Returns
    -------
    ndarray, shape (n, 3), m
        tau's inputs.
    """
    if sensed and pose.cross_point is not None:
        return pose.cross_point
    return pose.position - pose.rotation @ offset


def offset_from_samples(
    joints: NDArray[np.float64], position: NDArray[np.float64], rotation: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Least-squares t from arbitrary (joints, pose) samples of a rigid arm.

    The cross-point X*(theta) is a combination of the 27 products of {1, cos, sin} of theta_1..3
    (``ik_env.trig_basis``), so ``X_i = Phi(theta_i) C + Omega_i t`` is linear in (C, t); one
    solve identifies t exactly from noise-free samples whose wrist joints vary.

    Parameters
    ----------
    joints : ndarray, shape (n, 6), rad
    position : ndarray, shape (n, 3), m
    rotation : ndarray, shape (n, 3, 3)

    Returns
    -------
    ndarray, shape (3,), m
    """
    n = len(joints)
    basis = trig_basis(np.asarray(joints)[:, :3])
    k = basis.shape[1]
    if 3 * n < 3 * k + 3 + 3:
        raise ValueError(
            f"cross_point='estimated' from samples needs at least {k + 2} samples with varying wrist joints, got {n}; "
            "use train() (three movements), cross_point='sensed' or cross_point='nominal'"
        )
    design = np.zeros((3 * n, 3 * k + 3))
    for c in range(3):
        design[c::3, c * k : (c + 1) * k] = basis
        design[c::3, 3 * k :] = rotation[:, c, :]
    # Columns of the basis can be nearly collinear on a small workspace; t is still determined when
    # Omega t does not lie in their span, which the residual of t's columns after projection shows.
    scale = np.linalg.norm(design, axis=0)
    scale[scale == 0] = 1.0
    U, S, _ = np.linalg.svd(design[:, : 3 * k] / scale[: 3 * k], full_matrices=False)
    span = U[:, S > S[0] * 1e-10]
    t_columns = design[:, 3 * k :]
    residual = t_columns - span @ (span.T @ t_columns)
    if np.linalg.svd(residual, compute_uv=False)[-1] < 1e-6 * np.sqrt(n):
        raise ValueError(
            "cross_point='estimated' cannot separate the offset from the arm's position in these samples (are the "
            "wrist joints held fixed?); use train(), cross_point='sensed' or cross_point='nominal'"
        )
    t, *_ = np.linalg.lstsq(
        residual, np.asarray(position).reshape(-1) - span @ (span.T @ np.asarray(position).reshape(-1)), rcond=None
    )
    return t


def changed_offset(
    joints: NDArray[np.float64],
    position: NDArray[np.float64],
    rotation: NDArray[np.float64],
    offset: NDArray[np.float64],
    *,
    factor: float = 2.0,
) -> NDArray[np.float64] | None:
    """A new offset t (3,) m when samples of the arm say it changed, else None.

    The samples are fitted by ``X = Phi(theta) C + Omega t`` twice: with t held at ``offset``
    and with t free (:func:`offset_from_samples`). A changed tool (a bent gripper, a changed last
    link) leaves a misfit with the old t that depends on the wrist; t is taken as changed when the
    RMS misfit with it held exceeds ``factor`` times the free fit's (plus 1e-9 m for rounding).

    Parameters
    ----------
    joints : ndarray, shape (n, 6), rad
    position : ndarray, shape (n, 3), m
    rotation : ndarray, shape (n, 3, 3)
        The samples: commanded joints and the observed poses.
    offset : ndarray, shape (3,), m
        The current t, in the gripper frame.
    factor : float
        How many times the free fit's RMS misfit the held fit's must exceed.

    Returns
    -------
    ndarray, shape (3,), m, or None
        The free fit's t where t changed; None where it did not, or where the samples cannot
        separate t (too few, or the wrist held).
    """
    basis = trig_basis(np.asarray(joints)[:, :3])
    try:
        free = offset_from_samples(joints, position, rotation)
    except ValueError:
        return None

    def misfit(t: NDArray[np.float64]) -> float:
        target = position - rotation @ t
        coefficients, *_ = np.linalg.lstsq(basis, target, rcond=None)
        return float(np.sqrt(np.mean((target - basis @ coefficients) ** 2)))

    return free if misfit(offset) > factor * misfit(free) + 1e-9 else None


def offset_from_records(records: Records, source: str, nominal_geometry: ArmGeometry) -> NDArray[np.float64]:
    """The offset t (3,) m for a learner's records, from the source it is configured with.

    Parameters
    ----------
    records : Records
    source : {"estimated", "sensed", "nominal"}
        ``"estimated"``: from the movements that hold the arm at theta_0 (the wrist alone moves,
        so the cross-point stays put): the paper's three determine it, more of them one
        least-squares fit (which averages sensor noise); with none, by least squares over the
        arbitrary samples. ``"sensed"``: from the records' cross-points. ``"nominal"``: from
        ``nominal_geometry``.
    nominal_geometry : ArmGeometry

    Returns
    -------
    ndarray, shape (3,), m
    """
    pose = records.pose
    if source == "nominal":
        return nominal_offset(nominal_geometry)
    if source == "sensed":
        if pose.cross_point is None:
            raise ValueError("cross_point='sensed' needs cross_points (n, 3) in m, from a cross-point sensor")
        return offset_from_sensed(pose.position, pose.rotation, pose.cross_point)
    arm = np.flatnonzero(records.held == "arm")
    if len(arm) == 3:
        return offset_from_three_observations(pose.position[arm], pose.rotation[arm])[0]
    if len(arm) > 3:
        return offset_from_fixed_arm(pose.position[arm], pose.rotation[arm])[0]
    if len(arm):
        raise ValueError(f"cross_point='estimated' needs 3 or more movements of the wrist alone, got {len(arm)}")
    return offset_from_samples(records.joints, pose.position, pose.rotation)
