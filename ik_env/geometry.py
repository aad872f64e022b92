"""Denavit-Hartenberg geometry of a 6R arm and the perturbations applied to it.

Both are immutable values in metres and radians. The nominal robot is the PUMA 560 in the
convention of Fu, Gonzalez & Lee (1987), standard DH:
``A_i = Rz(theta_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MAX_LENGTH", "PUMA560", "DHGeometry", "Perturbation", "is_real_number", "real_array"]

_PERTURBATION_LENGTHS = {
    "joint_offset": 6,
    "a": 6,
    "d": 6,
    "alpha": 6,
    "tool_translation": 3,
    "tool_rotation": 3,
}


MAX_LENGTH = 100.0
"""Bound (m) on every ``|a_i|``, ``|d_i|`` and tool translation component of a geometry.

PyBullet keeps the body in float32, which resolves 1e-5 m at 100 m; beyond that the simulated
poses drift from the analytic ones (1e6 m already loses centimetres, 1e39 m gives inf).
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


def _frozen_vector(value: ArrayLike, name: str, length: int) -> NDArray[np.float64]:
    """Return ``value`` as a read-only float64 vector of ``length``, or raise naming it."""
    array = real_array(value, name, f"a sequence of {length} numbers")
    if array.shape != (length,):
        raise ValueError(f"{name} must have shape ({length},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    array.flags.writeable = False
    return array


def _check_lengths(vector: NDArray[np.float64], name: str) -> None:
    too_long = np.abs(vector) > MAX_LENGTH
    if too_long.any():
        i = int(np.argmax(too_long))
        raise ValueError(
            f"{name}[{i}] = {vector[i]:.6g} m is beyond the {MAX_LENGTH:g} m bound on every length "
            f"(PyBullet's float32 keeps 1e-5 m only up to there); expected |{name}[{i}]| <= {MAX_LENGTH:g}"
        )


@dataclass(frozen=True, eq=False)
class Perturbation:
    """A change of the robot's geometry, as deltas added to the nominal values.

    Perturbations add (``p1 + p2``), so a schedule of them composes; the zero perturbation is
    ``Perturbation()``.

    Parameters
    ----------
    joint_offset : array-like, shape (6,), rad
        Encoder shift: the true joint angle is the commanded one plus this.
    a : array-like, shape (6,), m
        Change of the DH link lengths ``a_i``. A non-zero ``a[3]`` (a_4) breaks the
        condition that the last three axes cross at one point.
    d : array-like, shape (6,), m
        Change of the DH link offsets ``d_i``. A non-zero ``d[4]`` (d_5) breaks the
        cross-point condition.
    alpha : array-like, shape (6,), rad
        Change of the DH link twists ``alpha_i``.
    tool_translation : array-like, shape (3,), m
        Change of the gripper point, in the flange frame (a bent or longer gripper).
    tool_rotation : array-like, shape (3,), rad
        Change of the gripper orientation, as a rotation vector in the flange frame. Rotation
        vectors add as vectors, which is composition to first order.
    """

    joint_offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    a: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    d: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    alpha: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    tool_translation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    tool_rotation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name, length in _PERTURBATION_LENGTHS.items():
            vector = _frozen_vector(getattr(self, name), f"Perturbation.{name}", length)
            object.__setattr__(self, name, vector)

    def __reduce__(self) -> tuple[type, tuple[NDArray[np.float64], ...]]:
        # Copies and pickles go through the constructor: numpy copies come back writeable.
        return type(self), tuple(getattr(self, f.name) for f in fields(self))

    def __add__(self, other: Perturbation) -> Perturbation:
        if not isinstance(other, Perturbation):
            return NotImplemented
        return Perturbation(**{f.name: getattr(self, f.name) + getattr(other, f.name) for f in fields(self)})

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Perturbation):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    def __hash__(self) -> int:
        return hash(tuple(getattr(self, f.name).tobytes() for f in fields(self)))

    def __repr__(self) -> str:
        changed = [f"{f.name}={getattr(self, f.name).tolist()}" for f in fields(self) if np.any(getattr(self, f.name))]
        return f"Perturbation({', '.join(changed)})"

    @property
    def is_zero(self) -> bool:
        """True when the perturbation changes nothing."""
        return not any(np.any(getattr(self, f.name)) for f in fields(self))

    @property
    def changes_links(self) -> bool:
        """True when ``a``, ``d`` or ``alpha`` change (the simulated body must be rebuilt)."""
        return bool(np.any(self.a) or np.any(self.d) or np.any(self.alpha))

    @property
    def breaks_cross_point(self) -> bool:
        """True when ``a_4`` or ``d_5`` change, so the last three axes no longer cross."""
        return bool(self.a[3] != 0.0 or self.d[4] != 0.0)


@dataclass(frozen=True, eq=False)
class DHGeometry:
    """Standard Denavit-Hartenberg geometry of a 6R arm with a tool, in metres and radians.

    Parameters
    ----------
    alpha, a, d : array-like, shape (6,)
        Link twists (rad), link lengths (m) and link offsets (m). ``d[5]`` is the flange
        distance from the wrist (d_6).
    joint_limits : array-like, shape (6, 2), rad
        Lower and upper limit of each commanded joint angle.
    theta_offset : array-like, shape (6,), rad
        Added to each commanded joint angle (encoder offsets); zero for the nominal robot.
    tool_translation : array-like, shape (3,), m
        Gripper point in the flange frame (frame 6).
    tool_rotation : array-like, shape (3,), rad
        Gripper orientation relative to the flange frame, as a rotation vector.

    Raises
    ------
    TypeError
        For complex, string, bool or time values in any field.
    ValueError
        For wrong shapes, non-finite values, joint limits without low < high, and any
        ``|a_i|``, ``|d_i|`` or tool translation component beyond :data:`MAX_LENGTH` (100 m).
    """

    alpha: NDArray[np.float64]
    a: NDArray[np.float64]
    d: NDArray[np.float64]
    joint_limits: NDArray[np.float64]
    theta_offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    tool_translation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    tool_rotation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("alpha", "a", "d", "theta_offset"):
            object.__setattr__(self, name, _frozen_vector(getattr(self, name), f"DHGeometry.{name}", 6))
        for name in ("tool_translation", "tool_rotation"):
            object.__setattr__(self, name, _frozen_vector(getattr(self, name), f"DHGeometry.{name}", 3))
        for name in ("a", "d", "tool_translation"):
            _check_lengths(getattr(self, name), f"DHGeometry.{name}")
        limits = real_array(self.joint_limits, "DHGeometry.joint_limits", "a (6, 2) array of (low, high) in rad")
        if limits.shape != (6, 2) or not np.all(np.isfinite(limits)) or np.any(limits[:, 0] >= limits[:, 1]):
            raise ValueError(
                f"DHGeometry.joint_limits must be a finite (6, 2) array of (low, high) with low < high, "
                f"got {limits.tolist()}"
            )
        limits.flags.writeable = False
        object.__setattr__(self, "joint_limits", limits)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DHGeometry):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    def __hash__(self) -> int:
        return hash(tuple(getattr(self, f.name).tobytes() for f in fields(self)))

    def __reduce__(self) -> tuple[type, tuple[NDArray[np.float64], ...]]:
        # Copies and pickles go through the constructor: numpy copies come back writeable.
        return type(self), tuple(getattr(self, f.name) for f in fields(self))

    def perturbed(self, perturbation: Perturbation) -> DHGeometry:
        """Return this geometry with ``perturbation`` added to it.

        Parameters
        ----------
        perturbation : Perturbation
            The deltas to add.

        Returns
        -------
        DHGeometry
            A new geometry; ``g.perturbed(p1).perturbed(p2) == g.perturbed(p1 + p2)``.
        """
        if not isinstance(perturbation, Perturbation):
            raise TypeError(f"perturbation must be an ik_env.Perturbation, got {type(perturbation).__name__}")
        p = perturbation
        return DHGeometry(
            alpha=self.alpha + p.alpha,
            a=self.a + p.a,
            d=self.d + p.d,
            joint_limits=self.joint_limits,
            theta_offset=self.theta_offset + p.joint_offset,
            tool_translation=self.tool_translation + p.tool_translation,
            tool_rotation=self.tool_rotation + p.tool_rotation,
        )

    def same_links(self, other: DHGeometry) -> bool:
        """True when ``alpha``, ``a`` and ``d`` equal those of ``other`` (same body)."""
        return (
            np.array_equal(self.alpha, other.alpha)
            and np.array_equal(self.a, other.a)
            and np.array_equal(self.d, other.d)
        )

    @property
    def has_cross_point(self) -> bool:
        """True when the last three joint axes cross at one point (a_4 = d_5 = 0)."""
        return bool(self.a[3] == 0.0 and self.d[4] == 0.0)

    @property
    def reach(self) -> float:
        """Upper bound of the distance of any frame origin or the gripper from the base (m)."""
        return float(np.sum(np.abs(self.a)) + np.sum(np.abs(self.d)) + np.linalg.norm(self.tool_translation))


PUMA560 = DHGeometry(
    alpha=np.radians([-90.0, 0.0, 90.0, -90.0, 90.0, 0.0]),
    a=[0.0, 0.4318, -0.02032, 0.0, 0.0, 0.0],
    d=[0.0, 0.14909, 0.0, 0.43307, 0.0, 0.05625],
    joint_limits=np.radians(
        [[-160.0, 160.0], [-225.0, 45.0], [-45.0, 225.0], [-110.0, 170.0], [-100.0, 100.0], [-266.0, 266.0]]
    ),
)
"""The nominal PUMA 560 (Fu, Gonzalez & Lee 1987), no tool: the gripper point is the flange."""
