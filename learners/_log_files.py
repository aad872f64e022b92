"""Measurement-log files: CSV and NPZ, units declared in the names (see :mod:`learners.measurements`)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ik_env import ArmGeometry
from learners._log_checks import check_log
from learners._measurement_log import MeasurementLog

__all__ = ["read_log", "write_log"]

_AXES = ("x", "y", "z")
_ROTATION_COLUMNS = tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
_LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
_ANGLE_UNITS = {"rad": 1.0, "deg": np.pi / 180.0}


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
