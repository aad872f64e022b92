"""Arm descriptions beyond standard DH: modified DH (Craig), OPW parameters and general chains.

Each is an :class:`ik_env.ArmGeometry` (see :mod:`ik_env.geometry`), so the forward
kinematics, the PyBullet body, perturbations and the wrist check work alike for all of them.
URDF files become a :class:`ChainGeometry` through :func:`ik_env.load_urdf`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ik_env.chain import rotation_about, transform
from ik_env.geometry import ArmGeometry, check_table
from ik_env.perturbation import Perturbation
from ik_env.validators import MAX_LENGTH, check_angles, check_lengths, frozen_array, is_real_number

__all__ = ["OPW_PARAMETERS", "ChainGeometry", "ModifiedDHGeometry", "OPWGeometry"]

OPW_PARAMETERS = ("a1", "a2", "b", "c1", "c2", "c3", "c4")
"""The seven OPW lengths, in the order of :attr:`ik_env.Perturbation.opw`."""

_X, _Y, _Z = np.eye(3)


@dataclass(frozen=True, eq=False)
class ModifiedDHGeometry(ArmGeometry):
    """Modified (Craig) Denavit-Hartenberg geometry of a 6R arm, in metres and radians.

    ``T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i + theta_offset_i) Tz(d_i)`` for i = 1..6;
    frame 0 is the world and the flange is Craig's frame 6 (on axis 6, ``d_6`` along it).

    Parameters
    ----------
    alpha, a : array-like, shape (6,)
        Twist (rad) and length (m) of the link before each joint: entry ``i`` is Craig's
        ``alpha_i``, ``a_i`` (i = 0..5), so ``alpha[0]``, ``a[0]`` place joint 1 in the world.
    d : array-like, shape (6,), m
        Joint offsets: entry ``i`` is Craig's ``d_{i+1}``.
    joint_limits, theta_offset, tool_translation, tool_rotation, origin_translation, origin_rotation, name, reference
        As for :class:`ik_env.DHGeometry`.
    """

    _TABLE: ClassVar[tuple[str, ...]] = ("a", "d", "alpha")

    alpha: NDArray[np.float64]
    a: NDArray[np.float64]
    d: NDArray[np.float64]
    joint_limits: NDArray[np.float64]
    name: str = field(default="mdh-arm", kw_only=True)

    def _check_table(self) -> None:
        check_table(self, ("a", "d"), ("alpha",))

    def _joints(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        origins = np.empty((6, 4, 4))
        for i in range(6):
            ca, sa = np.cos(self.alpha[i]), np.sin(self.alpha[i])
            # Rx(alpha) Tx(a) Tz(d): Tz(d) commutes with the joint's turn about z, so it joins the origin.
            a, d = self.a[i], self.d[i]
            origins[i] = [[1.0, 0.0, 0.0, a], [0.0, ca, -sa, -sa * d], [0.0, sa, ca, ca * d], [0.0, 0.0, 0.0, 1.0]]
        return origins, np.tile(_Z, (6, 1)), np.eye(4)

    def _perturbed_table(self, perturbation: Perturbation) -> dict[str, object]:
        p = perturbation
        return {"alpha": self.alpha + p.alpha, "a": self.a + p.a, "d": self.d + p.d}


@dataclass(frozen=True, eq=False)
class OPWGeometry(ArmGeometry):
    """An ortho-parallel arm with a spherical wrist, from its seven OPW parameters.

    The parametrisation of Brandstötter, Angerer & Hofbaur (2014), with the joint conventions
    of the opw_kinematics library and the ROS-Industrial ``opw_parameters_*.yaml`` files: the
    model's joint angles are ``q_model = q * sign_corrections - offsets`` for commanded ``q``
    (plus ``theta_offset``). At ``q_model = 0`` the arm points straight up: joint 1 turns
    about the world z axis; joint 2 sits at ``(a1, b, c1)`` and joint 3 ``c2`` above it, both
    turning about y; the wrist centre is ``(a2, 0, c3)`` from joint 3, joints 4 and 6 turn
    about z and joint 5 about y there; the flange is ``c4`` beyond the wrist centre along z,
    its frame aligned with the world's.

    Parameters
    ----------
    a1, a2, b, c1, c2, c3, c4 : float, m
        The OPW lengths (``|value| <= MAX_LENGTH``).
    offsets : array-like, shape (6,), rad
        The model's zero offsets (opw_kinematics' ``offsets``).
    sign_corrections : array-like of +-1, shape (6,)
        Flips of each joint's direction (opw_kinematics' ``sign_corrections``).
    joint_limits, theta_offset, tool_translation, tool_rotation, origin_translation, origin_rotation, name, reference
        As for :class:`ik_env.DHGeometry`.
    """

    _TABLE: ClassVar[tuple[str, ...]] = ("opw",)

    a1: float
    a2: float
    b: float
    c1: float
    c2: float
    c3: float
    c4: float
    joint_limits: NDArray[np.float64]
    offsets: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    sign_corrections: NDArray[np.float64] = field(default_factory=lambda: np.ones(6))
    name: str = field(default="opw-arm", kw_only=True)

    def _check_table(self) -> None:
        for name in OPW_PARAMETERS:
            value = getattr(self, name)
            if not is_real_number(value) or not np.isfinite(value):
                raise TypeError(f"OPWGeometry.{name} must be a finite real number (m), got {value!r}")
            if abs(value) > MAX_LENGTH:
                raise ValueError(
                    f"OPWGeometry.{name} = {value:.6g} m is beyond the {MAX_LENGTH:g} m bound on every length; "
                    f"expected |{name}| <= {MAX_LENGTH:g}"
                )
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "offsets", frozen_array(self.offsets, "OPWGeometry.offsets", (6,)))
        check_angles(self.offsets, "OPWGeometry.offsets")
        signs = frozen_array(self.sign_corrections, "OPWGeometry.sign_corrections", (6,))
        if not np.all(np.abs(signs) == 1.0):
            raise ValueError(f"OPWGeometry.sign_corrections must all be -1 or 1, got {signs.tolist()}")
        object.__setattr__(self, "sign_corrections", signs)

    @property
    def parameters(self) -> NDArray[np.float64]:
        """``(a1, a2, b, c1, c2, c3, c4)``, shape (7,), m."""
        return np.array([getattr(self, name) for name in OPW_PARAMETERS])

    def _joints(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        places = [
            np.zeros(3),
            np.array([self.a1, self.b, self.c1]),
            np.array([0.0, 0.0, self.c2]),
            np.array([self.a2, 0.0, self.c3]),
            np.zeros(3),
            np.zeros(3),
        ]
        model_axes = [_Z, _Y, _Y, _Z, _Y, _Z]
        origins = np.empty((6, 4, 4))
        for i in range(6):
            # A turn by q * sign - offset about u is a fixed turn by -offset, then q about sign * u.
            turn = rotation_about(model_axes[i], -self.offsets[i]) if self.offsets[i] else None
            origins[i] = transform(turn, places[i])
        axes = self.sign_corrections[:, None] * np.array(model_axes)
        return origins, axes, transform(translation=[0.0, 0.0, self.c4])

    def _perturbed_table(self, perturbation: Perturbation) -> dict[str, object]:
        changed = self.parameters + perturbation.opw
        return {name: float(value) for name, value in zip(OPW_PARAMETERS, changed, strict=True)}


def _rigid(value: object, name: str, count: int | None) -> NDArray[np.float64]:
    shape = (4, 4) if count is None else (count, 4, 4)
    T = frozen_array(value, name, shape)
    stack = T.reshape(-1, 4, 4)
    R = stack[:, :3, :3]
    drift = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2))
    bad = (drift > 1e-9) | (np.abs(np.linalg.det(R) - 1.0) > 1e-9) | np.any(stack[:, 3] != [0.0, 0.0, 0.0, 1.0], axis=1)
    if bad.any():
        where = "" if count is None else f"[{int(np.argmax(bad))}]"
        raise ValueError(
            f"{name}{where} must be a rigid transform: an orthonormal rotation with det +1 (within 1e-9) and a last "
            f"row [0, 0, 0, 1], got {stack[int(np.argmax(bad))].tolist()}"
        )
    check_lengths(stack[:, :3, 3], f"{name} translations")
    return T


@dataclass(frozen=True, eq=False)
class ChainGeometry(ArmGeometry):
    """A 6R arm as a chain of joints: each a fixed origin transform, then a turn about a unit axis.

    The form URDF files take (:func:`ik_env.load_urdf` makes one), and the one every other
    description reduces to.

    Parameters
    ----------
    origins : array-like, shape (6, 4, 4)
        ``origins[i]``: joint ``i+1``'s frame seen from the previous joint's turned frame (from
        the world for joint 1), a rigid transform in m.
    axes : array-like, shape (6, 3)
        Unit axis of each joint in its frame (within 1e-9); positive angles turn by the
        right-hand rule.
    flange : array-like, shape (4, 4)
        The flange seen from joint 6's turned frame, m.
    joint_limits, theta_offset, tool_translation, tool_rotation, origin_translation, origin_rotation, name, reference
        As for :class:`ik_env.DHGeometry`.
    joint_names : tuple of 6 str, optional
        The joints' names (those of the URDF); only for display.
    """

    origins: NDArray[np.float64]
    axes: NDArray[np.float64]
    flange: NDArray[np.float64]
    joint_limits: NDArray[np.float64]
    name: str = field(default="chain-arm", kw_only=True)
    joint_names: tuple[str, ...] | None = field(default=None, kw_only=True)

    def _check_table(self) -> None:
        object.__setattr__(self, "origins", _rigid(self.origins, "ChainGeometry.origins", 6))
        object.__setattr__(self, "flange", _rigid(self.flange, "ChainGeometry.flange", None))
        axes = frozen_array(self.axes, "ChainGeometry.axes", (6, 3))
        norms = np.linalg.norm(axes, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-9):
            raise ValueError(f"ChainGeometry.axes must be unit vectors (within 1e-9), got norms {norms.tolist()}")
        object.__setattr__(self, "axes", axes)
        if self.joint_names is not None:
            names = tuple(self.joint_names)
            if len(names) != 6 or not all(isinstance(n, str) for n in names):
                raise TypeError(f"ChainGeometry.joint_names must be 6 str or None, got {self.joint_names!r}")
            object.__setattr__(self, "joint_names", names)

    def _joints(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return np.array(self.origins), np.array(self.axes), np.array(self.flange)
