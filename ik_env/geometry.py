"""Arm descriptions and the perturbations applied to them: immutable values in metres and radians.

Every description (standard DH here; modified DH, OPW and URDF chains in :mod:`ik_env.arms`)
is an :class:`ArmGeometry`: a table of its own kind plus what every arm has (joint limits,
encoder offsets, a tool, small deviations of each joint's origin, a name and optionally a
reference workspace), reduced once to a :class:`ik_env.chain.JointChain` that the forward
kinematics, the PyBullet body and the wrist check all use.

The nominal robot is the PUMA 560 in the convention of Fu, Gonzalez & Lee (1987), standard DH:
``A_i = Rz(theta_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any, ClassVar, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.chain import JointChain, rotation_about, transform

__all__ = [
    "MAX_ANGLE",
    "MAX_JOINT_COMPLIANCE",
    "MAX_LENGTH",
    "MAX_PAYLOAD",
    "MAX_REACH",
    "PUMA560",
    "ArmGeometry",
    "DHGeometry",
    "Perturbation",
    "is_real_number",
    "real_array",
]

# Perturbation fields that change one kind of table; each description names those it has.
_TABLE_FIELDS = ("a", "d", "alpha", "opw")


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


MAX_PAYLOAD = 1.0e4
"""Bound (kg) on ``|Perturbation.payload|``: ten tonnes, four times the heaviest payload an
industrial arm is rated for (2.3 t); a larger value is a units mistake (grams given as kg)."""


MAX_JOINT_COMPLIANCE = 1.0e-3
"""Bound (rad/(N m)) on every ``|Perturbation.joint_compliance|`` entry: a joint stiffness of
1000 N m/rad, a hundred times softer than industrial joints (1e5 to 1e7 N m/rad); a larger value
is a units mistake (a stiffness given as a compliance, micro-radians as radians)."""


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


def _frozen_array(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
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


def _check_bound(vector: NDArray[np.float64], name: str, bound: float, unit: str, what: str) -> None:
    too_large = np.abs(vector) > bound
    if too_large.any():
        index = np.unravel_index(int(np.argmax(too_large)), vector.shape)
        shown = ", ".join(map(str, index))
        raise ValueError(
            f"{name}[{shown}] = {vector[index]:.6g} {unit} is beyond the {bound:g} {unit} bound on every {what} "
            f"(PyBullet's float32 keeps 1e-5 {unit} only up to there); expected |{name}[{shown}]| <= {bound:g}"
        )


def _check_lengths(vector: NDArray[np.float64], name: str) -> None:
    _check_bound(vector, name, MAX_LENGTH, "m", "length")


def _check_angles(vector: NDArray[np.float64], name: str) -> None:
    _check_bound(vector, name, MAX_ANGLE, "rad", "angle")


def _joint_box(value: ArrayLike, name: str) -> NDArray[np.float64]:
    box = real_array(value, name, "a (6, 2) array of (low, high) in rad")
    if box.shape != (6, 2) or not np.all(np.isfinite(box)) or np.any(box[:, 0] >= box[:, 1]):
        raise ValueError(f"{name} must be a finite (6, 2) array of (low, high) with low < high, got {box.tolist()}")
    _check_angles(box, name)
    box.flags.writeable = False
    return box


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

    def __init__(self, shape: tuple[int, ...]) -> None:
        self.shape = shape

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.label = f"{owner.__name__}.{name}"

    @overload
    def __get__(self, instance: None, owner: type | None = None) -> Any: ...

    @overload
    def __get__(self, instance: object, owner: type | None = None) -> NDArray[np.float64]: ...

    def __get__(self, instance: object | None, owner: type | None = None) -> Any:
        if instance is None:  # dataclasses asks the class for the field's default
            return _zeros_default(self.shape)
        return instance.__dict__[self.name]

    def __set__(self, instance: object, value: ArrayLike) -> None:
        instance.__dict__[self.name] = _frozen_array(value, self.label, self.shape)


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
            _check_angles(getattr(self, name), f"Perturbation.{name}")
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
        return any(np.any(getattr(self, name)) for name in (*_TABLE_FIELDS, "origin_translation", "origin_rotation"))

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


class ArmGeometry:
    """What every arm description is: a 6R chain with limits, encoder offsets, tool and name.

    Subclasses are frozen dataclasses holding their own table and these common fields:

    - ``joint_limits`` (6, 2) rad: lower and upper limit of each commanded joint angle;
    - ``theta_offset`` (6,) rad: added to each commanded angle (encoder offsets);
    - ``tool_translation`` (3,) m and ``tool_rotation`` (3,) rad: the gripper in the flange
      frame (a point, and a rotation vector);
    - ``origin_translation`` and ``origin_rotation`` (6, 3): deviations of each joint's frame
      (see :class:`Perturbation`);
    - ``name``: the arm's name (the generated URDF's robot name);
    - ``reference`` (6, 2) rad or None: the arm's reference joint box (see
      :func:`ik_env.make_workspace`).

    The description is reduced once, at construction, to :attr:`chain`.
    """

    _TABLE: ClassVar[tuple[str, ...]] = ()
    """The :class:`Perturbation` fields that change this kind's table."""

    joint_limits: NDArray[np.float64]
    theta_offset: NDArray[np.float64]
    tool_translation: NDArray[np.float64]
    tool_rotation: NDArray[np.float64]
    origin_translation: NDArray[np.float64]
    origin_rotation: NDArray[np.float64]
    name: str
    reference: NDArray[np.float64] | None

    # --- construction -------------------------------------------------------------------------
    def __post_init__(self) -> None:
        kind = type(self).__name__
        self._check_table()
        for name, shape in (("theta_offset", (6,)), ("tool_translation", (3,)), ("tool_rotation", (3,))):
            object.__setattr__(self, name, _frozen_array(getattr(self, name), f"{kind}.{name}", shape))
        for name in ("origin_translation", "origin_rotation"):
            object.__setattr__(self, name, _frozen_array(getattr(self, name), f"{kind}.{name}", (6, 3)))
        for name in ("tool_translation", "origin_translation"):
            _check_lengths(getattr(self, name), f"{kind}.{name}")
        for name in ("theta_offset", "tool_rotation", "origin_rotation"):
            _check_angles(getattr(self, name), f"{kind}.{name}")
        object.__setattr__(self, "joint_limits", _joint_box(self.joint_limits, f"{kind}.joint_limits"))
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"{kind}.name must be a non-empty str, got {self.name!r}")
        if self.reference is not None:
            box = _joint_box(self.reference, f"{kind}.reference")
            if np.any(box[:, 0] < self.joint_limits[:, 0]) or np.any(box[:, 1] > self.joint_limits[:, 1]):
                limits_deg = np.round(np.degrees(self.joint_limits)).tolist()
                raise ValueError(
                    f"{kind}.reference must lie inside the joint limits {limits_deg} deg, "
                    f"got {np.round(np.degrees(box), 2).tolist()} deg"
                )
            object.__setattr__(self, "reference", box)
        origins, axes, flange = self._joints()
        for i in range(6):
            if np.any(self.origin_translation[i]) or np.any(self.origin_rotation[i]):
                rotvec = self.origin_rotation[i]
                angle = float(np.linalg.norm(rotvec))
                turn = rotation_about(rotvec / angle, angle) if angle else np.eye(3)
                origins[i] = origins[i] @ transform(turn, self.origin_translation[i])
        object.__setattr__(self, "_chain", JointChain.from_joints(origins, axes, flange))

    def _check_table(self) -> None:
        """Validate and freeze the table's own fields (subclasses)."""
        raise NotImplementedError

    def _joints(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The table as joint origins (6, 4, 4), unit axes (6, 3) and flange (4, 4) (subclasses)."""
        raise NotImplementedError

    def _perturbed_table(self, perturbation: Perturbation) -> dict[str, object]:
        """The table's fields with ``perturbation``'s table deltas added (subclasses with a table)."""
        return {}

    # --- values -------------------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    def __hash__(self) -> int:
        return hash(tuple(_hashable(getattr(self, f.name)) for f in fields(self)))

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:
        # Copies and pickles go through the constructor: numpy copies come back writeable.
        return type(self), tuple(getattr(self, f.name) for f in fields(self))

    # --- what every arm offers ----------------------------------------------------------------
    @property
    def chain(self) -> JointChain:
        """The normalised chain this description reduces to (see :mod:`ik_env.chain`)."""
        return self._chain

    def perturbed(self, perturbation: Perturbation) -> ArmGeometry:
        """Return this geometry with ``perturbation`` added to it.

        Parameters
        ----------
        perturbation : Perturbation
            The deltas to add.

        Returns
        -------
        ArmGeometry
            A new geometry of the same kind; ``g.perturbed(p1).perturbed(p2) == g.perturbed(p1 + p2)``.

        Raises
        ------
        TypeError
            If ``perturbation`` is not a :class:`Perturbation`.
        ValueError
            If it changes a table this kind of arm has not (say ``a`` on an OPW arm), or makes
            an invalid geometry.
        """
        if not isinstance(perturbation, Perturbation):
            raise TypeError(f"perturbation must be an ik_env.Perturbation, got {type(perturbation).__name__}")
        p = perturbation
        for name in _TABLE_FIELDS:
            if name not in self._TABLE and np.any(getattr(p, name)):
                raise ValueError(
                    f"Perturbation.{name} changes a table that a {type(self).__name__} does not have "
                    f"(it has {list(self._TABLE) or 'none'}); change its joints with origin_translation and "
                    "origin_rotation instead"
                )
        return dataclasses.replace(
            self,
            theta_offset=self.theta_offset + p.joint_offset,
            tool_translation=self.tool_translation + p.tool_translation,
            tool_rotation=self.tool_rotation + p.tool_rotation,
            origin_translation=self.origin_translation + p.origin_translation,
            origin_rotation=self.origin_rotation + p.origin_rotation,
            **self._perturbed_table(p),
        )

    def same_links(self, other: ArmGeometry) -> bool:
        """True when ``other`` has the same fixed transforms (the same simulated body)."""
        return self.chain.same_body(other.chain)

    @cached_property
    def wrist_offset(self) -> float:
        """The largest distance (m) between two of the last three joint axes; 0 for a spherical wrist.

        Where it is 0 the paper's decomposition is exact; otherwise it is approximate (see
        :func:`decomposition.wrist.wrist_warning`).
        """
        return self.chain.wrist_offset()

    @property
    def has_cross_point(self) -> bool:
        """True when the last three joint axes cross at one point (``wrist_offset == 0``)."""
        return self.wrist_offset == 0.0

    @property
    def wrist_centre_flange(self) -> NDArray[np.float64]:
        """The wrist centre in the flange frame, shape (3,), m: constant, as it lies on axis 6."""
        return self.chain.wrist_in_flange

    @property
    def reach(self) -> float:
        """Upper bound of the distance of any frame origin or the gripper from the base (m)."""
        return float(np.sum(self.chain.lengths) + np.linalg.norm(self.tool_translation))


def _same(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and np.array_equal(a, b)
    return a == b


def _hashable(value: object) -> object:
    return value.tobytes() if isinstance(value, np.ndarray) else value


def _dh_link(alpha: float, a: float, d: float) -> NDArray[np.float64]:
    """``Tz(d) Tx(a) Rx(alpha)``, written with exact zeros and ones (so the chain gives the DH product)."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0, a], [0.0, ca, -sa, 0.0], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])


def check_table(geometry: ArmGeometry, lengths: tuple[str, ...], angles: tuple[str, ...]) -> None:
    """Freeze and bound ``geometry``'s (6,) table fields: ``lengths`` in m, ``angles`` in rad."""
    kind = type(geometry).__name__
    for name in (*angles, *lengths):
        object.__setattr__(geometry, name, _frozen_array(getattr(geometry, name), f"{kind}.{name}", (6,)))
    for name in lengths:
        _check_lengths(getattr(geometry, name), f"{kind}.{name}")
    for name in angles:
        _check_angles(getattr(geometry, name), f"{kind}.{name}")


@dataclass(frozen=True, eq=False)
class DHGeometry(ArmGeometry):
    """Standard Denavit-Hartenberg geometry of a 6R arm with a tool, in metres and radians.

    ``A_i = Rz(theta_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``; frame 0 is the world.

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
    origin_translation, origin_rotation : array-like, shape (6, 3)
        Deviations of each joint's frame, m and rad (see :class:`Perturbation`); zero nominally.
    name : str
        The arm's name.
    reference : array-like, shape (6, 2), rad, optional
        The reference joint box (``workspace="reference"``), inside the joint limits.

    Raises
    ------
    TypeError
        For complex, string, bool or time values in any field, or a name that is not a str.
    ValueError
        For wrong shapes, non-finite values, joint limits without low < high, and any
        ``|a_i|``, ``|d_i|`` or tool translation component beyond :data:`MAX_LENGTH` (100 m).
    """

    _TABLE: ClassVar[tuple[str, ...]] = ("a", "d", "alpha")

    alpha: NDArray[np.float64]
    a: NDArray[np.float64]
    d: NDArray[np.float64]
    joint_limits: NDArray[np.float64]
    theta_offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    tool_translation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    tool_rotation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    origin_translation: NDArray[np.float64] = field(default_factory=lambda: np.zeros((6, 3)))
    origin_rotation: NDArray[np.float64] = field(default_factory=lambda: np.zeros((6, 3)))
    name: str = "dh-arm"
    reference: NDArray[np.float64] | None = None

    def _check_table(self) -> None:
        check_table(self, ("a", "d"), ("alpha",))

    def _joints(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        links = [_dh_link(self.alpha[i], self.a[i], self.d[i]) for i in range(6)]
        origins = np.stack([np.eye(4), *links[:5]])  # joint i+1 turns about z of DH frame i
        return origins, np.tile([0.0, 0.0, 1.0], (6, 1)), links[5]

    def _perturbed_table(self, perturbation: Perturbation) -> dict[str, object]:
        p = perturbation
        return {"alpha": self.alpha + p.alpha, "a": self.a + p.a, "d": self.d + p.d}

    @property
    def reach(self) -> float:
        """Upper bound of the distance of any frame origin or the gripper from the base (m)."""
        deviations = np.sum(np.linalg.norm(self.origin_translation, axis=1))
        return float(
            np.sum(np.abs(self.a)) + np.sum(np.abs(self.d)) + np.linalg.norm(self.tool_translation) + deviations
        )


_PSOM_DEG = np.array([[-150, -10], [-215, -100], [-35, 80], [-110, 170], [-100, 100], [-100, 100]], dtype=float)
"""The paper's Sec. IV-B joint box (deg): the PUMA's ``paper-psom`` and ``reference`` workspace."""

PUMA560 = DHGeometry(
    alpha=np.radians([-90.0, 0.0, 90.0, -90.0, 90.0, 0.0]),
    a=[0.0, 0.4318, -0.02032, 0.0, 0.0, 0.0],
    d=[0.0, 0.14909, 0.0, 0.43307, 0.0, 0.05625],
    joint_limits=np.radians(
        [[-160.0, 160.0], [-225.0, 45.0], [-45.0, 225.0], [-110.0, 170.0], [-100.0, 100.0], [-266.0, 266.0]]
    ),
    name="puma560",
    reference=np.radians(_PSOM_DEG),
)
"""The nominal PUMA 560 (Fu, Gonzalez & Lee 1987), no tool: the gripper point is the flange."""
