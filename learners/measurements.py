"""Logged measurements: joint readings with what a tracker saw of the tool, read, written and checked.

What a calibration user has is a log, not a simulator: per configuration the six joint
readings and either the tool's full pose or one to three points on the tool (laser-tracker
reflectors), all in the tracker's frame. This module defines the file format (CSV or NPZ,
units declared in the names), reads and writes it, and checks a log against the arm it was
measured on: every problem is one ``ValueError`` naming the file, the column or row and what was
expected, or a ``UserWarning`` saying which rows were dropped and why. See
``docs/measurements.md``.

CSV: a header line of column names (lines starting with ``#`` are comments), then one row per
configuration::

    q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,p1_x_mm,p1_y_mm,p1_z_mm,p2_x_mm,...

- joints: ``q1`` .. ``q6`` with the unit ``_rad`` or ``_deg`` (all six the same);
- points: ``p{k}_x``, ``p{k}_y``, ``p{k}_z`` for k = 1 .. K (K <= 3) with ``_m`` or ``_mm``;
- or full poses: ``x``, ``y``, ``z`` with ``_m`` or ``_mm``, and the rotation matrix row-major
  ``r11`` .. ``r33`` (tracker frame from tool frame).

NPZ: ``joints_rad`` or ``joints_deg`` (n, 6); ``points_m`` or ``points_mm`` (n, K, 3); or
``positions_m`` / ``positions_mm`` (n, 3) with ``rotations`` (n, 3, 3).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env import ArmGeometry

__all__ = [
    "MeasurementLog",
    "check_log",
    "read_log",
    "triad_frames",
    "write_log",
]

_AXES = ("x", "y", "z")
_ROTATION_COLUMNS = tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
_LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
_ANGLE_UNITS = {"rad": 1.0, "deg": np.pi / 180.0}
# Joint readings beyond a limit by more than this (rad) are outside it: encoders round, limits do not.
_LIMIT_TOLERANCE = 1e-3
# Measured points spread over more than this many reaches of the arm are in mm, not m (and the
# other way round): a tracker sees the tool move over at most about one reach.
_UNIT_FACTOR = 20.0
# More than this share of rows dropped by one check is a wrong log, not a few bad rows.
_MOST = 0.5
# Rows named in a message before "and N more".
_SHOWN = 8


@dataclass(frozen=True, eq=False)
class MeasurementLog:
    """Joint readings and tracker measurements of the tool, in SI units, one row per configuration.

    Exactly one of ``points`` and ``positions``/``rotations`` is given.

    Parameters
    ----------
    joints : ndarray, shape (n, 6), rad
        The joint readings (commanded angles as the controller reports them).
    points : ndarray, shape (n, K, 3), m, optional
        K = 1 to 3 points fixed on the tool (reflectors), in the tracker's frame.
    positions : ndarray, shape (n, 3), m, optional
        The tool frame's origin in the tracker's frame (full-pose logs).
    rotations : ndarray, shape (n, 3, 3), optional
        The tool frame's orientation in the tracker's frame (full-pose logs).
    rows : ndarray of int, shape (n,), optional
        Each configuration's row in its file (1-based data rows), for messages; ``1 .. n`` by default.
    source : str
        Where the log comes from (a file name), quoted in messages.
    """

    joints: NDArray[np.float64]
    points: NDArray[np.float64] | None = None
    positions: NDArray[np.float64] | None = None
    rotations: NDArray[np.float64] | None = None
    rows: NDArray[np.intp] | None = None
    source: str = field(default="log")

    def __post_init__(self) -> None:
        joints = np.asarray(self.joints, dtype=np.float64)
        if joints.ndim != 2 or joints.shape[1] != 6:
            raise ValueError(f"{self.source}: joints must have shape (n, 6) in rad, got {joints.shape}")
        n = len(joints)
        if (self.points is None) == (self.positions is None):
            raise ValueError(f"{self.source}: give either points (n, K, 3) or positions (n, 3) with rotations")
        if self.points is not None:
            points = np.asarray(self.points, dtype=np.float64)
            if points.ndim != 3 or points.shape[0] != n or points.shape[2] != 3 or not 1 <= points.shape[1] <= 3:
                raise ValueError(f"{self.source}: points must have shape ({n}, K, 3) with K 1 to 3, got {points.shape}")
            object.__setattr__(self, "points", points)
            if self.rotations is not None:
                raise ValueError(f"{self.source}: rotations go with positions, not with points")
        else:
            positions = np.asarray(self.positions, dtype=np.float64)
            if self.rotations is None:
                raise ValueError(f"{self.source}: a full-pose log needs rotations (n, 3, 3) with its positions")
            rotations = np.asarray(self.rotations, dtype=np.float64)
            if positions.shape != (n, 3) or rotations.shape != (n, 3, 3):
                raise ValueError(
                    f"{self.source}: positions must have shape ({n}, 3) and rotations ({n}, 3, 3), got "
                    f"{positions.shape} and {rotations.shape}"
                )
            object.__setattr__(self, "positions", positions)
            object.__setattr__(self, "rotations", rotations)
        rows = np.arange(1, n + 1) if self.rows is None else np.asarray(self.rows, dtype=np.intp)
        if rows.shape != (n,):
            raise ValueError(f"{self.source}: rows must have shape ({n},), got {rows.shape}")
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "rows", rows)

    def __len__(self) -> int:
        return len(self.joints)

    @property
    def kind(self) -> str:
        """``"points"`` or ``"pose"``."""
        return "points" if self.points is not None else "pose"

    @property
    def n_points(self) -> int:
        """Points measured per configuration (0 for a full-pose log)."""
        return 0 if self.points is None else self.points.shape[1]

    def subset(self, index: ArrayLike) -> MeasurementLog:
        """The configurations ``index`` (integer indices or a boolean mask) as a new log."""
        index = np.asarray(index)
        return MeasurementLog(
            self.joints[index],
            points=None if self.points is None else self.points[index],
            positions=None if self.positions is None else self.positions[index],
            rotations=None if self.rotations is None else self.rotations[index],
            rows=self.rows[index],
            source=self.source,
        )

    def as_poses(self) -> MeasurementLog:
        """This log as full poses: itself, or the frames of its marker triad (:func:`triad_frames`)."""
        if self.kind == "pose":
            return self
        if self.n_points != 3:
            raise ValueError(f"{self.source}: a tool pose needs three points per configuration, got {self.n_points}")
        T = triad_frames(self.points)
        return MeasurementLog(
            self.joints, positions=T[:, :3, 3], rotations=T[:, :3, :3], rows=self.rows, source=self.source
        )

    def measurements(self) -> NDArray[np.float64]:
        """Every measured coordinate per row, (n, 3K) for points or (n, 12) for poses (position, rotation row-major)."""
        if self.points is not None:
            return self.points.reshape(len(self), -1)
        return np.hstack([self.positions, self.rotations.reshape(-1, 9)])


def triad_frames(points: ArrayLike) -> NDArray[np.float64]:
    """The frames (n, 4, 4) m of marker triads (n, 3, 3) m: a tool pose from three points on the tool.

    Origin at the triad's centroid, x from point 1 to point 2, z normal to the triad's plane (along
    ``(p2 - p1) x (p3 - p1)``), y completing the right-handed frame.
    """
    p = np.asarray(points, dtype=np.float64)
    x = p[:, 1] - p[:, 0]
    z = np.cross(x, p[:, 2] - p[:, 0])
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    T = np.tile(np.eye(4), (len(p), 1, 1))
    T[:, :3, :3] = np.stack([x, np.cross(z, x), z], axis=-1)
    T[:, :3, 3] = p.mean(axis=1)
    return T


# --- files ---------------------------------------------------------------------------------------
def _unit(name: str, units: dict[str, float], source: str, what: str) -> tuple[str, float]:
    stem, _, unit = name.rpartition("_")
    if unit not in units:
        raise ValueError(
            f"{source}: column {name!r} must end in a unit of {what} ({', '.join('_' + u for u in units)})"
        )
    return stem, units[unit]


def _read_csv(path: Path) -> dict[str, NDArray[np.float64]]:
    with path.open() as file:
        lines = [(number, line) for number, line in enumerate(file, start=1) if line.strip() and line[0] != "#"]
    if not lines:
        raise ValueError(f"{path}: no header line of column names")
    (header_line, header), body = lines[0], lines[1:]
    names = [word.strip() for word in header.split(",")]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: line {header_line}: repeated column names in {names}")
    values = np.full((len(body), len(names)), np.nan)
    for row, (number, line) in enumerate(body):
        words = line.split(",")
        if len(words) != len(names):
            raise ValueError(f"{path}: line {number} has {len(words)} fields, the header {len(names)}")
        for column, word in enumerate(words):
            word = word.strip()
            if word.lower() in ("", "nan"):
                continue  # a missing value: the row is dropped by the checks, with a warning
            try:
                values[row, column] = float(word)
            except ValueError:
                raise ValueError(f"{path}: line {number}, column {names[column]!r}: {word!r} is not a number") from None
    return dict(zip(names, values.T, strict=True))


def _from_columns(columns: dict[str, NDArray[np.float64]], source: str) -> MeasurementLog:
    """A log from CSV columns by name, converted to rad and m."""
    joints, joint_scale = [], set()
    rest = dict(columns)
    for i in range(1, 7):
        found = [name for name in rest if name.rpartition("_")[0] == f"q{i}"]
        if len(found) != 1:
            raise ValueError(f"{source}: needs one column q{i}_rad or q{i}_deg, got {found or 'none'}")
        _, scale = _unit(found[0], _ANGLE_UNITS, source, "angle")
        joint_scale.add(scale)
        joints.append(rest.pop(found[0]))
    if len(joint_scale) != 1:
        raise ValueError(f"{source}: the six joint columns must share one unit (all _rad or all _deg)")
    q = np.stack(joints, axis=1) * joint_scale.pop()
    length = {_unit(name, _LENGTH_UNITS, source, "length")[1] for name in rest if not name.startswith("r")}
    if len(length) > 1:
        raise ValueError(f"{source}: the length columns must share one unit (all _m or all _mm)")
    scale = length.pop() if length else 1.0
    stems = {name.rpartition("_")[0] if not name.startswith("r") else name: name for name in rest}
    points = []
    for k in range(1, 4):
        wanted = [f"p{k}_{axis}" for axis in _AXES]
        present = [stem in stems for stem in wanted]
        if all(present):
            points.append(np.stack([rest.pop(stems.pop(stem)) for stem in wanted], axis=1) * scale)
        elif any(present):
            raise ValueError(f"{source}: point {k} needs the three columns {wanted} (with a unit), got part of them")
    pose = [stem for stem in (*_AXES, *_ROTATION_COLUMNS) if stem in stems]
    if points and pose:
        raise ValueError(f"{source}: a log has points or poses, not both (columns {pose})")
    if points:
        log_kwargs = {"points": np.stack(points, axis=1)}
    elif pose:
        missing = [stem for stem in (*_AXES, *_ROTATION_COLUMNS) if stem not in stems]
        if missing:
            raise ValueError(f"{source}: a full-pose log needs the columns {missing} too")
        position = np.stack([rest.pop(stems.pop(a)) for a in _AXES], axis=1) * scale
        rotation = np.stack([rest.pop(stems.pop(r)) for r in _ROTATION_COLUMNS], axis=1).reshape(-1, 3, 3)
        log_kwargs = {"positions": position, "rotations": rotation}
    else:
        raise ValueError(f"{source}: no measurement columns (p1_x_mm ... or x_mm, y_mm, z_mm, r11 .. r33)")
    if rest:
        raise ValueError(f"{source}: unknown columns {sorted(rest)}")
    return MeasurementLog(q, **log_kwargs, source=source)


def _from_npz(path: Path) -> MeasurementLog:
    source = str(path)
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: np.asarray(data[name], dtype=np.float64) for name in data.files}
    joints = [name for name in arrays if name in ("joints_rad", "joints_deg")]
    if len(joints) != 1:
        raise ValueError(f"{source}: needs one array joints_rad or joints_deg, got {sorted(arrays)}")
    q = arrays.pop(joints[0]) * _ANGLE_UNITS[joints[0].rpartition("_")[2]]
    kwargs: dict[str, NDArray[np.float64]] = {}
    for stem in ("points", "positions"):
        for unit, scale in _LENGTH_UNITS.items():
            if f"{stem}_{unit}" in arrays:
                if stem in kwargs:
                    raise ValueError(f"{source}: two arrays of {stem} ({stem}_m and {stem}_mm)")
                kwargs[stem] = arrays.pop(f"{stem}_{unit}") * scale
    if "rotations" in arrays:
        kwargs["rotations"] = arrays.pop("rotations")
    if arrays:
        raise ValueError(f"{source}: unknown arrays {sorted(arrays)}")
    return MeasurementLog(q, **kwargs, source=source)


def read_log(path: str | os.PathLike[str], geometry: ArmGeometry | None = None, **checks: float) -> MeasurementLog:
    """Read a measurement log (CSV or NPZ, see the module docstring) and check it against ``geometry``.

    Parameters
    ----------
    path : str or path-like
        A ``.csv`` or ``.npz`` file.
    geometry : ArmGeometry, optional
        The arm measured; with it the log is checked by :func:`check_log` (rows dropped with a
        warning, or ``ValueError``). Without it only the format is checked.
    **checks
        Tolerances passed to :func:`check_log`.

    Returns
    -------
    MeasurementLog
        In rad and m, the tracker's frame.

    Raises
    ------
    FileNotFoundError
        If there is no file at ``path``.
    ValueError
        Naming the file and the column, line or array at fault.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"read_log: no measurement log at {str(path)!r}")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        log = _from_columns(_read_csv(path), str(path))
    elif suffix == ".npz":
        log = _from_npz(path)
    else:
        raise ValueError(f"read_log: {str(path)!r} must be a .csv or .npz file")
    return log if geometry is None else check_log(log, geometry, **checks)


def write_log(path: str | os.PathLike[str], log: MeasurementLog, *, unit: str = "mm", angles: str = "deg") -> Path:
    """Write ``log`` as CSV or NPZ (by the suffix of ``path``) with lengths in ``unit`` and joints in ``angles``.

    Parameters
    ----------
    path : str or path-like
        Ends in ``.csv`` or ``.npz``.
    log : MeasurementLog
    unit : {"mm", "m"}
        Unit of the lengths written.
    angles : {"deg", "rad"}
        Unit of the joint angles written.

    Returns
    -------
    Path
        The file written; :func:`read_log` reads it back to the same values (to float64 rounding).
    """
    if unit not in _LENGTH_UNITS or angles not in _ANGLE_UNITS:
        raise ValueError(f"unit must be 'm' or 'mm' and angles 'rad' or 'deg', got {unit!r} and {angles!r}")
    path = Path(path)
    q = log.joints / _ANGLE_UNITS[angles]
    length = 1.0 / _LENGTH_UNITS[unit]
    if path.suffix.lower() == ".npz":
        arrays = {f"joints_{angles}": q}
        if log.points is not None:
            arrays[f"points_{unit}"] = log.points * length
        else:
            arrays[f"positions_{unit}"] = log.positions * length
            arrays["rotations"] = log.rotations
        np.savez(path, **arrays)
        return path
    if path.suffix.lower() != ".csv":
        raise ValueError(f"write_log: {str(path)!r} must end in .csv or .npz")
    names = [f"q{i}_{angles}" for i in range(1, 7)]
    if log.points is not None:
        names += [f"p{k}_{axis}_{unit}" for k in range(1, log.n_points + 1) for axis in _AXES]
        values = np.hstack([q, log.points.reshape(len(log), -1) * length])
    else:
        names += [f"{axis}_{unit}" for axis in _AXES] + list(_ROTATION_COLUMNS)
        values = np.hstack([q, log.positions * length, log.rotations.reshape(-1, 9)])
    np.savetxt(path, values, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    return path


# --- checks --------------------------------------------------------------------------------------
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
