"""Validators shared by the arm descriptions, perturbations and workspaces: real numbers, frozen arrays, bounds.

Every length of a geometry is bounded by :data:`MAX_LENGTH` and every angle by :data:`MAX_ANGLE`,
where PyBullet's float32 still resolves 1e-5 m and 1e-5 rad; :data:`MAX_REACH` follows from them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MAX_ANGLE",
    "MAX_LENGTH",
    "MAX_REACH",
    "check_angles",
    "check_bound",
    "check_lengths",
    "frozen_array",
    "is_real_number",
    "joint_box",
    "real_array",
]


MAX_LENGTH = 100.0
"""Bound (m) on every length of a geometry: DH ``|a_i|``, ``|d_i|``, OPW parameters, chain
translations, origin deviations and tool translation components.

PyBullet keeps the body in float32, which resolves 1e-5 m at 100 m; beyond that the simulated
poses drift from the analytic ones (1e6 m already loses centimetres, 1e39 m gives inf).
"""


MAX_ANGLE = 100.0
"""Bound (rad) on every angle of a geometry or perturbation: encoder offsets, twists, tool and
origin rotations, OPW zero offsets and joint limits.

PyBullet turns its joints in float32, which resolves 1e-5 rad only up to about 100 rad; a
joint limit of 16 turns is far beyond any arm's.
"""


MAX_REACH = 14 * np.sqrt(3.0) * MAX_LENGTH
"""Bound (m) on the reach of any geometry whose lengths respect :data:`MAX_LENGTH`: about 2425 m.

An arm's seven fixed transforms (six joint origins and the flange), its six origin deviations and
its tool each translate by at most ``sqrt(3) MAX_LENGTH``; no frame or gripper point is farther
from the base than their sum, whatever the joint angles.
"""


def is_real_number(value: object) -> bool:
    """Whether ``value`` is a real int or float scalar (Python or numpy), not a bool."""
    return not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating)


def real_array(value: ArrayLike, name: str, expected: str) -> NDArray[np.float64]:
    """``value`` as a new float64 array, refusing what only converts by accident.

    Complex numbers (their imaginary part would be dropped), strings, bools, dates and time
    deltas all convert to float64 without complaint; here they raise ``TypeError`` naming
    ``name`` and quoting ``expected``. Python and numpy int and float scalars pass.
    """
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be {expected}, got {value!r}") from error
    kind = array.dtype.kind
    # A bool among ints or floats in a list is promoted silently: only a scan of the items sees it.
    has_bool = kind in "iuf" and not isinstance(value, np.ndarray) and _holds_bool(value)
    if kind not in "iuf" or has_bool:
        shown = "bool" if has_bool else array.dtype
        raise TypeError(f"{name} must be {expected} (real numbers), got {shown} values: {value!r}")
    return np.array(array, dtype=np.float64)


def _holds_bool(value: object) -> bool:
    if isinstance(value, bool | np.bool_):
        return True
    if isinstance(value, list | tuple):
        return any(_holds_bool(item) for item in value)
    return False


def frozen_array(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Return ``value`` as a read-only finite float64 array of ``shape``, or raise naming it."""
    if not shape:
        expected = "a number"
    elif len(shape) == 1:
        expected = f"a sequence of {shape[0]} numbers"
    else:
        expected = f"an array of shape {shape}"
    array = real_array(value, name, expected)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    array.flags.writeable = False
    return array


def check_bound(vector: NDArray[np.float64], name: str, bound: float, unit: str, what: str) -> None:
    too_large = np.abs(vector) > bound
    if too_large.any():
        index = np.unravel_index(int(np.argmax(too_large)), vector.shape)
        shown = ", ".join(map(str, index))
        raise ValueError(
            f"{name}[{shown}] = {vector[index]:.6g} {unit} is beyond the {bound:g} {unit} bound on every {what} "
            f"(PyBullet's float32 keeps 1e-5 {unit} only up to there); expected |{name}[{shown}]| <= {bound:g}"
        )


def check_lengths(vector: NDArray[np.float64], name: str) -> None:
    check_bound(vector, name, MAX_LENGTH, "m", "length")


def check_angles(vector: NDArray[np.float64], name: str) -> None:
    check_bound(vector, name, MAX_ANGLE, "rad", "angle")


def joint_box(value: ArrayLike, name: str) -> NDArray[np.float64]:
    box = real_array(value, name, "a (6, 2) array of (low, high) in rad")
    if box.shape != (6, 2) or not np.all(np.isfinite(box)) or np.any(box[:, 0] >= box[:, 1]):
        raise ValueError(f"{name} must be a finite (6, 2) array of (low, high) with low < high, got {box.tolist()}")
    check_angles(box, name)
    box.flags.writeable = False
    return box
