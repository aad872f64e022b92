"""``Perturbation``: a change of the robot, geometric and non-geometric, as deltas that add.

An immutable value in metres and radians (and kg, rad/(N m), movements for the non-geometric
fields); :meth:`ik_env.ArmGeometry.perturbed` adds its geometric fields to an arm description,
:class:`ik_env.SimulatedRobot` applies the rest between the commanded joints and the observed pose.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.validators import check_angles, frozen_array

__all__ = ["MAX_JOINT_COMPLIANCE", "MAX_PAYLOAD", "TABLE_FIELDS", "Perturbation"]

# Perturbation fields that change one kind of table; each description names those it has.
TABLE_FIELDS = ("a", "d", "alpha", "opw")


MAX_PAYLOAD = 1.0e4
"""Bound (kg) on ``|Perturbation.payload|``: ten tonnes, four times the heaviest payload an
industrial arm is rated for (2.3 t); a larger value is a units mistake (grams given as kg)."""


MAX_JOINT_COMPLIANCE = 1.0e-3
"""Bound (rad/(N m)) on every ``|Perturbation.joint_compliance|`` entry: a joint stiffness of
1000 N m/rad, a hundred times softer than industrial joints (1e5 to 1e7 N m/rad); a larger value
is a units mistake (a stiffness given as a compliance, micro-radians as radians)."""


def _zeros_default(shape: tuple[int, ...]) -> Any:
    """Zeros of ``shape`` as nested tuples (a float for shape ()): a default dataclasses accepts as immutable."""

    def nested(array: NDArray[np.float64]) -> Any:
        return tuple(nested(row) for row in array) if array.ndim else float(array)

    return nested(np.zeros(shape))


class _FrozenArrayField:
    """A dataclass field that takes any array-like of a fixed shape and holds it as a read-only float64 array.

    Type checkers read the constructor's parameter type from :meth:`__set__` (``ArrayLike``) and the
    attribute's from :meth:`__get__` (``NDArray[np.float64]``), so ``Perturbation(joint_offset=[0, 0.05, 0,
    0, 0, 0])`` type-checks and ``p.joint_offset`` is an array.
    """

    shape: tuple[int, ...]
    name: str
    label: str

    def __init__(self, shape: tuple[int, ...]) -> None:
        self.shape = shape

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.label = f"{owner.__name__}.{name}"

    @overload
    def __get__(self, instance: None, owner: type | None = None) -> NDArray[np.float64]: ...

    @overload
    def __get__(self, instance: object, owner: type | None = None) -> NDArray[np.float64]: ...

    def __get__(self, instance: object | None, owner: type | None = None) -> NDArray[np.float64]:
        if instance is None:  # dataclasses asks the class for the field's default
            return _zeros_default(self.shape)
        return instance.__dict__[self.name]

    def __set__(self, instance: object, value: ArrayLike) -> None:
        instance.__dict__[self.name] = frozen_array(value, self.label, self.shape)


@dataclass(frozen=True, eq=False)
class Perturbation:
    """A change of the robot: its geometry, and its non-geometric errors, as deltas added to it.

    Perturbations add (``p1 + p2``), so a schedule of them composes; the zero perturbation is
    ``Perturbation()``. The geometric fields change :attr:`SimulatedRobot.geometry`; the
    non-geometric ones (``joint_compliance``, ``payload``, ``periodic_*``, ``thermal_*``) act
    between the commanded joints and the observed pose (see :mod:`ik_env.errors`).
    ``joint_offset``, the tool, the origin deviations and the non-geometric fields apply to
    every kind of arm; ``a``, ``d`` and ``alpha`` to DH tables (standard or modified), ``opw``
    to OPW arms. A table field given to an arm without that table raises ``ValueError`` when
    applied.

    Parameters
    ----------
    joint_offset : array-like, shape (6,), rad
        Encoder shift: the true joint angle is the commanded one plus this.
    a : array-like, shape (6,), m
        Change of the DH link lengths ``a_i``. In a standard DH table a non-zero ``a[3]``
        (a_4) or ``a[4]`` (a_5) breaks the condition that the last three axes cross at one point.
    d : array-like, shape (6,), m
        Change of the DH link offsets ``d_i``. A non-zero ``d[4]`` (d_5) breaks the
        cross-point condition.
    alpha : array-like, shape (6,), rad
        Change of the DH link twists ``alpha_i``.
    opw : array-like, shape (7,), m
        Change of the OPW parameters ``(a1, a2, b, c1, c2, c3, c4)``; none breaks the wrist.
    origin_translation : array-like, shape (6, 3), m
        Shift of each joint's frame (before it turns), in that frame: row ``i`` moves joint
        ``i+1`` and everything after it.
    origin_rotation : array-like, shape (6, 3), rad
        Turn of each joint's frame about its origin, as a rotation vector in that frame; the
        joint's axis tilts with it.
    tool_translation : array-like, shape (3,), m
        Change of the gripper point, in the flange frame (a bent or longer gripper).
    tool_rotation : array-like, shape (3,), rad
        Change of the gripper orientation, as a rotation vector in the flange frame. Rotation
        vectors add as vectors, which is composition to first order.
    joint_compliance : array-like, shape (6,), rad/(N m)
        Added joint compliance (the inverse of stiffness): each joint deflects by this times
        the gravity torque it holds, in the direction gravity pulls. Each entry's magnitude is
        at most :data:`MAX_JOINT_COMPLIANCE` (1e-3), and the total must be >= 0.
    payload : float, kg
        Added point mass at the tool point (the gripper point); negative removes one. Its
        magnitude is at most :data:`MAX_PAYLOAD` (1e4 kg), and the total must be >= 0.
    periodic_amplitude, periodic_phase : array-like, shape (6, 2), rad
        Periodic joint error: joint ``i+1``'s true angle gains
        ``A[i, 0] sin(q_i + phi[i, 0]) + A[i, 1] sin(2 q_i + phi[i, 1])``. Amplitudes are
        >= 0, and a phase is set only where its amplitude is. Sums of sines of one frequency
        are one sine, so two perturbations add as phasors ``A exp(i phi)``.
    thermal_growth : float, m per m
        Relative growth of every length of the arm at saturation (negative: shrinkage).
    thermal_time_constant : float, movements
        ``tau`` of the warm-up ``length = nominal (1 + growth (1 - exp(-movements / tau)))``,
        movements counted by the robot since its start; >= 0, 0 is saturated at once. Two
        perturbations with different non-zero time constants do not add (``ValueError``).
    """

    joint_offset: _FrozenArrayField = _FrozenArrayField((6,))
    a: _FrozenArrayField = _FrozenArrayField((6,))
    d: _FrozenArrayField = _FrozenArrayField((6,))
    alpha: _FrozenArrayField = _FrozenArrayField((6,))
    tool_translation: _FrozenArrayField = _FrozenArrayField((3,))
    tool_rotation: _FrozenArrayField = _FrozenArrayField((3,))
    opw: _FrozenArrayField = _FrozenArrayField((7,))
    origin_translation: _FrozenArrayField = _FrozenArrayField((6, 3))
    origin_rotation: _FrozenArrayField = _FrozenArrayField((6, 3))
    joint_compliance: _FrozenArrayField = _FrozenArrayField((6,))
    payload: _FrozenArrayField = _FrozenArrayField(())
    periodic_amplitude: _FrozenArrayField = _FrozenArrayField((6, 2))
    periodic_phase: _FrozenArrayField = _FrozenArrayField((6, 2))
    thermal_growth: _FrozenArrayField = _FrozenArrayField(())
    thermal_time_constant: _FrozenArrayField = _FrozenArrayField(())

    def __post_init__(self) -> None:
        # Each field is converted and checked by its _FrozenArrayField as the constructor sets it.
        # Lengths are bounded where they are added to a geometry; no angle change this large makes sense.
        angles = ("joint_offset", "alpha", "tool_rotation", "origin_rotation", "periodic_amplitude", "periodic_phase")
        for name in angles:
            check_angles(getattr(self, name), f"Perturbation.{name}")
        if np.any(self.periodic_amplitude < 0):
            raise ValueError(
                "Perturbation.periodic_amplitude must be >= 0 (a negative one is a phase of pi), "
                f"got {self.periodic_amplitude.tolist()}"
            )
        if np.any((self.periodic_amplitude == 0) & (self.periodic_phase != 0)):
            raise ValueError(
                "Perturbation.periodic_phase is set where periodic_amplitude is 0 (a phase without an amplitude), "
                f"got amplitude {self.periodic_amplitude.tolist()} and phase {self.periodic_phase.tolist()}"
            )
        if abs(self.payload) > MAX_PAYLOAD:
            raise ValueError(
                f"Perturbation.payload = {float(self.payload):.6g} kg is beyond the {MAX_PAYLOAD:g} kg bound "
                f"(a units mistake? the payload is in kg); expected |payload| <= {MAX_PAYLOAD:g}"
            )
        too_soft = np.abs(self.joint_compliance) > MAX_JOINT_COMPLIANCE
        if too_soft.any():
            joint = int(np.argmax(too_soft))
            raise ValueError(
                f"Perturbation.joint_compliance[{joint}] = {self.joint_compliance[joint]:.6g} rad/(N m) is beyond the "
                f"{MAX_JOINT_COMPLIANCE:g} rad/(N m) bound (a units mistake? compliance is rad per N m, the inverse "
                f"of a stiffness); expected |joint_compliance[{joint}]| <= {MAX_JOINT_COMPLIANCE:g}"
            )
        if self.thermal_time_constant < 0:
            raise ValueError(
                f"Perturbation.thermal_time_constant must be >= 0 movements, got {float(self.thermal_time_constant)!r}"
            )

    def __reduce__(self) -> tuple[type, tuple[NDArray[np.float64], ...]]:
        # Copies and pickles go through the constructor: numpy copies come back writeable.
        return type(self), tuple(getattr(self, f.name) for f in fields(self))

    def __add__(self, other: Perturbation) -> Perturbation:
        if not isinstance(other, Perturbation):
            return NotImplemented
        plain = (f.name for f in fields(self) if f.name not in _OWN_SUM)
        summed = {name: getattr(self, name) + getattr(other, name) for name in plain}
        tau, other_tau = float(self.thermal_time_constant), float(other.thermal_time_constant)
        if tau and other_tau and tau != other_tau:
            raise ValueError(
                f"Perturbation.thermal_time_constant {tau!r} and {other_tau!r} differ: thermal growths with different "
                "time constants do not add to one; give one time constant"
            )
        amplitude, phase = _phasor_sum(self, other)
        return Perturbation(
            **summed, periodic_amplitude=amplitude, periodic_phase=phase, thermal_time_constant=tau or other_tau
        )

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
    def is_geometric(self) -> bool:
        """True when no non-geometric field (compliance, payload, periodic, thermal) is set."""
        return not any(np.any(getattr(self, name)) for name in _NONGEOMETRIC_FIELDS)

    @property
    def changes_links(self) -> bool:
        """True when a table parameter or a joint origin changes (the simulated body must be rebuilt)."""
        return any(np.any(getattr(self, name)) for name in (*TABLE_FIELDS, "origin_translation", "origin_rotation"))

    @property
    def breaks_cross_point(self) -> bool:
        """True when the change may make the last three axes miss each other.

        The rule for a standard DH table (``a_4``, ``a_5`` or ``d_5`` change) and for any arm
        (joint 5's or 6's origin shifts or turns). Whether it does on a given arm is
        ``geometry.perturbed(p).wrist_offset > 0``.
        """
        dh = self.a[3] != 0.0 or self.a[4] != 0.0 or self.d[4] != 0.0
        return bool(dh or np.any(self.origin_translation[4:]) or np.any(self.origin_rotation[4:]))


_NONGEOMETRIC_FIELDS = (
    "joint_compliance",
    "payload",
    "periodic_amplitude",
    "periodic_phase",
    "thermal_growth",
    "thermal_time_constant",
)
# Fields that do not add as plain deltas (see Perturbation.__add__).
_OWN_SUM = ("periodic_amplitude", "periodic_phase", "thermal_time_constant")


def _phasor_sum(p: Perturbation, q: Perturbation) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Amplitudes and phases of ``p``'s periodic errors plus ``q``'s, added as phasors ``A exp(i phi)``.

    Where only one of the two is set its values are kept as they are, bit for bit.
    """
    a, b = p.periodic_amplitude, q.periodic_amplitude
    total = a * np.exp(1j * p.periodic_phase) + b * np.exp(1j * q.periodic_phase)
    amplitude, phase = np.abs(total), np.angle(total)
    amplitude = np.where(b == 0, a, np.where(a == 0, b, amplitude))
    phase = np.where(b == 0, p.periodic_phase, np.where(a == 0, q.periodic_phase, phase))
    return amplitude, np.where(amplitude == 0, 0.0, phase)
