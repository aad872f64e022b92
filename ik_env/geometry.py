"""Arm descriptions: immutable values in metres and radians, and the PUMA 560 of the paper.

Every description (standard DH here; modified DH, OPW and URDF chains in :mod:`ik_env.arms`)
is an :class:`ArmGeometry`: a table of its own kind plus what every arm has (joint limits,
encoder offsets, a tool, small deviations of each joint's origin, a name and optionally a
reference workspace), reduced once to a :class:`ik_env.chain.JointChain` that the forward
kinematics, the PyBullet body and the wrist check all use.

The changes applied to them live in :mod:`ik_env.perturbation`, the checks of their numbers in
:mod:`ik_env.validators`; both are re-exported here, where they used to live.

The nominal robot is the PUMA 560 in the convention of Fu, Gonzalez & Lee (1987), standard DH:
``A_i = Rz(theta_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from ik_env.chain import JointChain, rotation_about, transform
from ik_env.perturbation import MAX_JOINT_COMPLIANCE, MAX_PAYLOAD, TABLE_FIELDS, Perturbation
from ik_env.validators import (
    MAX_ANGLE,
    MAX_LENGTH,
    MAX_REACH,
    check_angles,
    check_lengths,
    frozen_array,
    is_real_number,
    joint_box,
    real_array,
)

# Perturbation, the validators and the bounds are re-exported: this module was their home.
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


@dataclass(frozen=True, eq=False)
class ArmGeometry:
    """What every arm description is: a 6R chain with limits, encoder offsets, tool and name.

    A frozen dataclass of these common fields (keyword-only), which every subclass extends with its
    own table and ``joint_limits`` (positional, in that order):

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

    if TYPE_CHECKING:
        # Every subclass declares it after its table, so that it stays a positional field there.
        joint_limits: NDArray[np.float64]

    # Keyword-only, so that each subclass's own table and joint limits come first, positionally.
    theta_offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6), kw_only=True)
    tool_translation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3), kw_only=True)
    tool_rotation: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3), kw_only=True)
    origin_translation: NDArray[np.float64] = field(default_factory=lambda: np.zeros((6, 3)), kw_only=True)
    origin_rotation: NDArray[np.float64] = field(default_factory=lambda: np.zeros((6, 3)), kw_only=True)
    name: str = field(default="arm", kw_only=True)
    reference: NDArray[np.float64] | None = field(default=None, kw_only=True)

    # --- construction -------------------------------------------------------------------------
    def __post_init__(self) -> None:
        kind = type(self).__name__
        self._check_table()
        for name, shape in (("theta_offset", (6,)), ("tool_translation", (3,)), ("tool_rotation", (3,))):
            object.__setattr__(self, name, frozen_array(getattr(self, name), f"{kind}.{name}", shape))
        for name in ("origin_translation", "origin_rotation"):
            object.__setattr__(self, name, frozen_array(getattr(self, name), f"{kind}.{name}", (6, 3)))
        for name in ("tool_translation", "origin_translation"):
            check_lengths(getattr(self, name), f"{kind}.{name}")
        for name in ("theta_offset", "tool_rotation", "origin_rotation"):
            check_angles(getattr(self, name), f"{kind}.{name}")
        object.__setattr__(self, "joint_limits", joint_box(self.joint_limits, f"{kind}.joint_limits"))
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"{kind}.name must be a non-empty str, got {self.name!r}")
        if self.reference is not None:
            box = joint_box(self.reference, f"{kind}.reference")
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

    def __reduce__(self) -> tuple[object, tuple[type, dict[str, object]]]:
        # Copies and pickles go through the constructor (by keyword: the common fields are keyword-only),
        # so numpy copies come back writeable and are checked again.
        return _construct, (type(self), {f.name: getattr(self, f.name) for f in fields(self)})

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
        for name in TABLE_FIELDS:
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

    @cached_property
    def tool_rotation_matrix(self) -> NDArray[np.float64]:
        """``tool_rotation`` as a rotation matrix (3, 3), read-only: the gripper's axes in the flange frame.

        Computed once per geometry (every forward kinematics call needs it, and SciPy's conversion
        costs more than one row's kinematics).
        """
        matrix = Rotation.from_rotvec(np.array(self.tool_rotation, dtype=np.float64).reshape(-1, 3)).as_matrix()[0]
        matrix.flags.writeable = False
        return matrix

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


def _construct(kind: type[ArmGeometry], values: dict[str, object]) -> ArmGeometry:
    return kind(**values)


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
        object.__setattr__(geometry, name, frozen_array(getattr(geometry, name), f"{kind}.{name}", (6,)))
    for name in lengths:
        check_lengths(getattr(geometry, name), f"{kind}.{name}")
    for name in angles:
        check_angles(getattr(geometry, name), f"{kind}.{name}")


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
    name: str = field(default="dh-arm", kw_only=True)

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
