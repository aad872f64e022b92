"""A measurement log checked against the arm it was measured on: bad rows dropped with a warning, wrong logs refused.

Every problem is one ``ValueError`` naming the file, the column or row and what was expected, or
a ``UserWarning`` saying which rows were dropped and why.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from ik_env import ArmGeometry
from learners._measurement_log import MeasurementLog

__all__ = ["check_log"]

# Joint readings beyond a limit by more than this (rad) are outside it: encoders round, limits do not.
_LIMIT_TOLERANCE = 1e-3
# Measured points spread over more than this many reaches of the arm are in mm, not m (and the
# other way round): a tracker sees the tool move over at most about one reach.
_UNIT_FACTOR = 20.0
# More than this share of rows dropped by one check is a wrong log, not a few bad rows.
_MOST = 0.5
# Rows named in a message before "and N more".
_SHOWN = 8


def _rows_text(rows: NDArray[np.intp]) -> str:
    shown = ", ".join(map(str, rows[:_SHOWN]))
    return shown + (f" and {len(rows) - _SHOWN} more" if len(rows) > _SHOWN else "")


def _drop(log: MeasurementLog, bad: NDArray[np.bool_], reason: str, dropped: list[str]) -> MeasurementLog:
    """``log`` without the ``bad`` rows, noting why; ``ValueError`` when most rows are bad (a wrong log)."""
    if not bad.any():
        return log
    if bad.mean() > _MOST:
        raise ValueError(
            f"{log.source}: {bad.sum()} of {len(log)} rows {reason} (rows {_rows_text(log.rows[bad])}): "
            "that is the log, not a few bad rows"
        )
    dropped.append(f"{bad.sum()} row(s) {reason} (rows {_rows_text(log.rows[bad])})")
    return log.subset(~bad)


def check_log(
    log: MeasurementLog,
    geometry: ArmGeometry,
    *,
    triad_tolerance: float = 1e-3,
    limit_tolerance: float = _LIMIT_TOLERANCE,
) -> MeasurementLog:
    """Check ``log`` against the arm measured: the log without its bad rows, a warning naming them.

    Dropped with one ``UserWarning`` listing each reason and the rows (1-based data rows of the
    file): rows with a NaN; rows whose measurement is all zeros, or with a point at exactly (0,
    0, 0) (a tracker that lost its reflector); exact repeats of an earlier row; joints outside
    the arm's limits by more than ``limit_tolerance``; marker triads whose three distances differ
    from their medians by more than ``triad_tolerance``.

    Parameters
    ----------
    log : MeasurementLog
    geometry : ArmGeometry
        The arm measured: its joint limits and reach.
    triad_tolerance : float, m
        How far each of a triad's three distances may be from its median over the log.
    limit_tolerance : float, rad
        How far beyond a joint limit a reading may be.

    Returns
    -------
    MeasurementLog

    Raises
    ------
    ValueError
        When a check drops most rows (more than half: a wrong log rather than bad rows); when the
        joints look like degrees declared as rad (beyond 2 pi) or radians declared as deg (every
        angle within 2 pi deg); when the measured points spread over more than 20 reaches of
        the arm (mm declared as m) or less than a 20th of one (m declared as mm); when a full
        pose's rotation is not a rotation.
    """
    source, dropped = log.source, []
    values = np.hstack([log.joints, log.measurements()])
    log = _drop(log, np.isnan(values).any(axis=1), "with a missing value (NaN)", dropped)
    if log.points is not None:
        zero = np.all(log.points == 0.0, axis=2).any(axis=1)
    else:
        zero = np.all(log.positions == 0.0, axis=1) | np.all(log.rotations == 0.0, axis=(1, 2))
    log = _drop(log, zero, "with a measurement of all zeros (the tracker lost the tool)", dropped)
    values = np.hstack([log.joints, log.measurements()])
    seen: set[bytes] = set()
    repeat = np.zeros(len(log), dtype=bool)
    for i, row in enumerate(values):
        repeat[i] = (key := row.tobytes()) in seen
        seen.add(key)
    log = _drop(log, repeat, "repeating an earlier row exactly", dropped)
    if len(log) == 0:
        raise ValueError(f"{source}: no rows left to check")

    _check_angle_unit(log)
    low, high = geometry.joint_limits[:, 0], geometry.joint_limits[:, 1]
    outside = (log.joints < low - limit_tolerance) | (log.joints > high + limit_tolerance)
    if outside.any():
        joints = ", ".join(f"q{j + 1}" for j in np.flatnonzero(outside.any(axis=0)))
        log = _drop(log, outside.any(axis=1), f"with joints outside {geometry.name}'s limits ({joints})", dropped)
    _check_length_unit(log, geometry)
    if log.n_points == 3:
        log = _drop(log, _not_rigid(log.points, triad_tolerance), _triad_reason(triad_tolerance), dropped)
    if log.rotations is not None:
        R = log.rotations
        error = np.abs(R @ np.swapaxes(R, 1, 2) - np.eye(3)).max(axis=(1, 2))
        bad = (error > 1e-6) | (np.linalg.det(R) < 0)
        if bad.any():
            raise ValueError(
                f"{source}: rows {_rows_text(log.rows[bad])}: r11 .. r33 are not a rotation matrix "
                f"(R R^T differs from the identity by up to {error.max():.2g}, or det R < 0)"
            )
    if dropped:
        warnings.warn(f"{source}: dropped {'; '.join(dropped)}; {len(log)} rows kept", UserWarning, stacklevel=2)
    return log


def _triad_reason(tolerance: float) -> str:
    return (
        "whose marker triad is not rigid (a distance between its points off its median by more than "
        f"{tolerance * 1e3:g} mm)"
    )


def _not_rigid(points: NDArray[np.float64], tolerance: float) -> NDArray[np.bool_]:
    """Rows (n,) whose triad distances differ from their medians by more than ``tolerance`` m."""
    distances = np.stack([np.linalg.norm(points[:, a] - points[:, b], axis=1) for a, b in ((0, 1), (0, 2), (1, 2))], 1)
    return np.any(np.abs(distances - np.median(distances, axis=0)) > tolerance, axis=1)


def _check_angle_unit(log: MeasurementLog) -> None:
    largest = float(np.abs(log.joints).max())
    if largest > 2 * np.pi + 0.5:
        row = log.rows[np.abs(log.joints).max(axis=1).argmax()]
        raise ValueError(
            f"{log.source}: row {row}: a joint angle of {largest:.4g} rad is beyond a full turn: the joints look "
            "like degrees (name the columns q1_deg .. q6_deg, or the array joints_deg)"
        )
    if len(log) >= 10 and largest < np.radians(2 * np.pi):
        raise ValueError(
            f"{log.source}: every joint angle is within {np.degrees(largest):.3g} deg: the joints look like radians "
            "declared as degrees (name the columns q1_rad .. q6_rad, or the array joints_rad)"
        )


def _check_length_unit(log: MeasurementLog, geometry: ArmGeometry) -> None:
    measured = log.points.reshape(-1, 3) if log.points is not None else log.positions
    spread = float(np.linalg.norm(measured - measured.mean(axis=0), axis=1).max())
    reach = float(geometry.chain.lengths.sum() + np.linalg.norm(geometry.tool_translation))
    if spread > _UNIT_FACTOR * reach:
        raise ValueError(
            f"{log.source}: the measured tool moves over {spread:.4g} m, more than {_UNIT_FACTOR:g} times "
            f"{geometry.name}'s reach of {reach:.3g} m: the lengths look like mm declared as m"
        )
    if len(log) >= 10 and spread < reach / _UNIT_FACTOR:
        raise ValueError(
            f"{log.source}: the measured tool moves over {spread * 1e3:.4g} mm only, less than 1/{_UNIT_FACTOR:g} of "
            f"{geometry.name}'s reach of {reach:.3g} m: the lengths look like m declared as mm"
        )
