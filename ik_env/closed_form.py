"""Closed-form inverse kinematics of ortho-parallel arms with a spherical wrist (OPW arms).

The arms of Brandstötter, Angerer & Hofbaur, "An analytical solution of the inverse kinematics
problem of industrial serial manipulators with an ortho-parallel basis and a spherical wrist"
(Proc. Austrian Robotics Workshop, 2014): axis 1 normal to axis 2, axes 2 and 3 parallel, axis 4
normal to them, and axes 4, 5, 6 crossing at the wrist centre. Most industrial 6R arms are of
this kind (ABB, KUKA, FANUC, and the PUMA 560 with its shoulder offset ``b = d_2``).

:func:`opw_structure` recognises such an arm in any description (DH, modified DH, OPW or URDF
chain) by measuring its chain at the zero angles, not from its table, so that a PUMA given in DH
and an ABB given by its OPW parameters take the same road. It returns an :class:`OPWStructure`:
the OPW lengths ``a1, a2, b, c2, c3`` of the paper, a base transform ``B`` and a flange transform
``F`` that absorb the paper's ``c1`` and ``c4`` (and any tool), and per joint a sign and an
offset relating the model angles of the paper to the chain's angles. Its :meth:`OPWStructure.solve`
gives the paper's eight solutions: two for joint 1 (the wrist centre in front of or behind axis
1), two elbows for each, and the two wrist flips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.geometry import ArmGeometry, real_array
from ik_env.kinematics import forward_kinematics, rotation_from_rotvec

__all__ = ["OPWStructure", "homogeneous", "invert", "opw_structure"]

# Axes closer than this to normal or parallel are taken as exactly so (sines, rad): the frames of a
# table of exact right angles put them 1e-16 from it.
_STRAIGHT = 1e-9
# The structure is accepted only if its solutions reproduce the arm's poses to this (m, and rad
# times the arm's size): float64 rounding over a 2 m arm is 1e-15 m.
_REPRODUCES = 1e-9
# |sin t5| below this is the wrist singularity. The arm angles solved from an exactly singular pose
# carry 1e-12 rad of rounding, which puts sin t5 up to 4e-12 from 0 (measured on the catalogue's OPW
# arms); setting t4 by rule instead of from the rotation turns the tool by at most 2 sin t5 (rad).
_SINGULAR = 1e-10


def _rotation_y(angle: NDArray) -> NDArray[np.float64]:
    c, s = np.cos(angle), np.sin(angle)
    zero, one = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)], -2)


def _rotation_z(angle: NDArray) -> NDArray[np.float64]:
    c, s = np.cos(angle), np.sin(angle)
    zero, one = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)], -2)


def homogeneous(position: NDArray, rotation: NDArray) -> NDArray[np.float64]:
    """Homogeneous transforms (n, 4, 4) of positions (n, 3) m and rotations (n, 3, 3)."""
    T = np.zeros((len(position), 4, 4))
    T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = rotation, position, 1.0
    return T


def invert(T: NDArray) -> NDArray[np.float64]:
    """Inverses of rigid transforms (..., 4, 4)."""
    out = np.zeros_like(T)
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3], out[..., 3, 3] = R, 1.0
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", R, T[..., :3, 3])
    return out


@dataclass(frozen=True)
class OPWStructure:
    """An arm as the OPW model of Brandstötter et al. (2014), with ``c1 = c4 = 0``.

    The tool pose of chain angles ``theta`` (commanded angles plus ``theta_offset``) is
    ``B @ M(s * theta - offsets) @ F``, with ``M`` the paper's model: ``Rz(t1) Ry(t2 + t3) Rz(t4)
    Ry(t5) Rz(t6)`` at the wrist centre ``Rz(t1) [(a1, b, 0) + Ry(t2) (0, 0, c2) + Ry(t2 + t3)
    (a2, 0, c3)]``.

    Attributes
    ----------
    a1, a2, b, c2, c3 : float, m
        The OPW lengths (``c2 > 0``, ``c3 >= 0``).
    base : ndarray, shape (4, 4)
        ``B``: the model's base frame in the world (its origin on axis 1, level with axis 2).
    flange : ndarray, shape (4, 4)
        ``F``: the tool frame seen from the model's wrist frame.
    signs : ndarray of +-1, shape (6,)
        Direction of each chain joint in the model.
    offsets : ndarray, shape (6,), rad
        Model angle minus ``signs`` times chain angle, negated (as opw_kinematics' ``offsets``).
    theta_offset : ndarray, shape (6,), rad
        The arm's encoder offsets: chain angles are commanded angles plus these.
    """

    a1: float
    a2: float
    b: float
    c2: float
    c3: float
    base: NDArray[np.float64]
    flange: NDArray[np.float64]
    signs: NDArray[np.float64]
    offsets: NDArray[np.float64]
    theta_offset: NDArray[np.float64]

    def solve(
        self, position: NDArray, rotation: NDArray, *, joint4: ArrayLike = 0.0
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """The eight commanded joint solutions of each tool pose: chain angles in (-pi, pi], less ``theta_offset``.

        The columns, in the model angles of the class docstring (``t1 .. t6``):

        - 0 and 1: joint 1 "front", the wrist centre at ``x >= 0`` in the model frame turned by
          ``t1``; 2 and 3: "back", at ``x <= 0`` there.
        - 0 and 2: the elbow with ``t3 + atan2(a2, c3)`` in [0, pi]; 1 and 3: in [-pi, 0].
        - 0-3: the wrist with ``t5`` in [0, pi]; 4-7: columns 0-3 with the wrist flipped,
          ``(t4 + pi, -t5, t6 + pi)``.

        At the wrist singularity (``|sin t5| < 1e-10``: axes 4 and 6 in line) only ``t4 + t6``
        (``t5`` near 0) or ``t4 - t6`` (near pi) is determined by the pose. The split is then
        fixed by ``joint4``: commanded joint 4 is set to it in columns 0-3 (to it plus pi, the
        flip, in columns 4-7; like every angle here, wrapped so that the chain angle is in
        (-pi, pi]) and joint 6 takes up the rest. Elsewhere ``joint4`` is ignored.

        Parameters
        ----------
        position : ndarray, shape (n, 3), m
        rotation : ndarray, shape (n, 3, 3)
        joint4 : float or array-like, shape (n,), rad
            Commanded joint 4 of the singular poses (for example the current angle, so that the
            arm does not turn joint 4 for nothing); 0 by default.

        Returns
        -------
        joints : ndarray, shape (n, 8, 6), rad
            In the column order above.
        reachable : ndarray of bool, shape (n, 8)
            False where the wrist centre is out of that solution's reach: its joints are then the
            nearest stretched or folded arm (the cosines are clipped), which reaches no pose exactly.
            A solution flagged True reproduces the pose to rounding, or within 2e-10 rad of
            orientation at the singularity.

        Raises
        ------
        ValueError
            If ``joint4`` is not finite or has neither shape () nor (n,).
        """
        n = len(position)
        hint = real_array(joint4, "joint4", "a float or an array of shape (n,) in rad")
        if hint.shape not in ((), (n,)) or not np.all(np.isfinite(hint)):
            raise ValueError(f"joint4 must be a finite angle (rad) or one per pose, shape () or ({n},), got {joint4!r}")
        model = invert(self.base) @ homogeneous(position, rotation) @ invert(self.flange)
        R0 = model[:, :3, :3]
        cx, cy, cz = model[:, 0, 3], model[:, 1, 3], model[:, 2, 3]
        a1, a2, b, c2, c3 = self.a1, self.a2, self.b, self.c2, self.c3
        # Paper's notation: n_x1 the reach of the wrist centre beyond joint 2 in the arm plane, s1 and
        # s2 the distances from joint 2 to the wrist centre in front of and behind axis 1.
        nx1 = np.sqrt(np.maximum(cx**2 + cy**2 - b**2, 0.0)) - a1
        s1 = np.hypot(nx1, cz)
        s2 = np.hypot(nx1 + 2.0 * a1, cz)
        k2 = a2**2 + c3**2
        k = np.sqrt(k2)
        azimuth, lateral = np.arctan2(cy, cx), np.arctan2(b, nx1 + a1)
        front, back = azimuth - lateral, azimuth + lateral - np.pi
        cosines = np.stack(
            [
                (s1**2 + c2**2 - k2) / np.maximum(2.0 * s1 * c2, np.finfo(float).tiny),
                (s2**2 + c2**2 - k2) / np.maximum(2.0 * s2 * c2, np.finfo(float).tiny),
                (s1**2 - c2**2 - k2) / (2.0 * c2 * k),
                (s2**2 - c2**2 - k2) / (2.0 * c2 * k),
            ]
        )
        # Rounding puts a stretched arm's cosines 1e-16 beyond 1: that is still reach.
        inside = np.abs(cosines) <= 1.0 + 1e-12
        front_reached, back_reached = inside[0] & inside[2], inside[1] & inside[3]
        shoulder1, shoulder2, elbow1, elbow2 = np.arccos(np.clip(cosines, -1.0, 1.0))
        forearm = np.arctan2(a2, c3)
        up1, up2 = np.arctan2(nx1, cz), np.arctan2(nx1 + 2.0 * a1, cz)
        t1 = np.stack([front, front, back, back], 1)
        t2 = np.stack([up1 - shoulder1, up1 + shoulder1, -up2 - shoulder2, -up2 + shoulder2], 1)
        t3 = np.stack([elbow1 - forearm, -elbow1 - forearm, elbow2 - forearm, -elbow2 - forearm], 1)
        # The wrist: Rz(t4) Ry(t5) Rz(t6) = (Rz(t1) Ry(t2 + t3))^T R0, a ZYZ Euler decomposition.
        R03 = _rotation_z(t1) @ _rotation_y(t2 + t3)
        R36 = np.swapaxes(R03, -1, -2) @ R0[:, None]
        sin5 = np.hypot(R36[..., 0, 2], R36[..., 1, 2])
        t5 = np.arctan2(sin5, R36[..., 2, 2])
        # Axis 6 in frame 3 is (cos t4 sin t5, sin t4 sin t5, cos t5): t4 is the atan2 of rounding noise
        # where sin t5 vanishes, so the rule above sets it there.
        hinted = self.signs[3] * (np.broadcast_to(hint, (n,)) + self.theta_offset[3]) - self.offsets[3]
        t4 = np.where(sin5 < _SINGULAR, hinted[:, None], np.arctan2(R36[..., 1, 2], R36[..., 0, 2]))
        # t6 from what is left once t4 is taken out: Rz(t4)^T R36 = Ry(t5) Rz(t6) has the row
        # (sin t6, cos t6, 0). Errors of t4 (1e-16 / sin t5) then cost the pose only sin t5 times as much.
        rest = np.swapaxes(_rotation_z(t4), -1, -2) @ R36
        t6 = np.arctan2(rest[..., 1, 0], rest[..., 1, 1])
        arm = np.stack([t1, t2, t3], -1)
        wrist = np.stack([t4, t5, t6], -1)
        flipped = np.stack([t4 + np.pi, -t5, t6 + np.pi], -1)
        model_angles = np.concatenate([np.concatenate([arm, wrist], -1), np.concatenate([arm, flipped], -1)], 1)
        chain = self.signs * (model_angles + self.offsets)
        reachable = np.column_stack([front_reached, front_reached, back_reached, back_reached] * 2)
        return np.angle(np.exp(1j * chain)) - self.theta_offset, reachable


def opw_structure(geometry: ArmGeometry) -> OPWStructure | None:
    """The arm as an OPW model, or None when it is not one (or its wrist is not spherical).

    Parameters
    ----------
    geometry : ArmGeometry
        Any arm description.

    Returns
    -------
    OPWStructure or None
        Accepted only if its solutions reproduce the poses of the arm at a few joint vectors to
        1e-9 m (orientation in rad times the arm's size).
    """
    chain = geometry.chain
    frames = chain.frames(np.zeros((1, 6)))[0]
    axis, point = frames[:6, :3, 2], frames[:6, :3, 3]
    skew = np.linalg.norm(np.cross(axis[1], axis[2]))
    if skew > _STRAIGHT or any(abs(axis[i] @ axis[j]) > _STRAIGHT for i, j in ((0, 1), (2, 3), (3, 4), (4, 5))):
        return None
    if geometry.wrist_offset > 0.0:
        return None
    z, y = axis[0], axis[1]
    x = np.cross(y, z)
    origin = point[0] + ((point[1] - point[0]) @ z) * z  # on axis 1, level with axis 2: c1 = 0
    centre = chain.wrist_centres(frames[None])[0]
    a1, b = float((point[1] - point[0]) @ x), float((centre - origin) @ y)
    joint2 = origin + a1 * x + b * y
    joint3 = point[2] + ((centre - point[2]) @ y) * y  # axis 3 where it meets the arm plane
    upper = joint3 - joint2
    c2 = float(np.linalg.norm(upper))
    if c2 < _STRAIGHT:
        return None
    forward = 1.0 if (centre - joint3) @ axis[3] >= 0.0 else -1.0
    z3 = forward * axis[3]
    x3 = np.cross(y, z3)
    a2, c3 = float((centre - joint3) @ x3), float((centre - joint3) @ z3)
    t2 = np.arctan2(upper @ x, upper @ z)
    t23 = np.arctan2(z3 @ x, z3 @ z)
    R3 = np.column_stack([x3, y, z3])
    v5 = R3.T @ axis[4]
    t4 = np.arctan2(-v5[0], v5[1])
    R4 = R3 @ _rotation_z(np.array(t4))
    v6 = R4.T @ axis[5]
    t5 = np.arctan2(v6[0], v6[2])
    R5 = R4 @ _rotation_y(np.array(t5))
    base = np.eye(4)
    base[:3, :3], base[:3, 3] = np.column_stack([x, y, z]), origin
    wrist = np.eye(4)
    wrist[:3, :3], wrist[:3, 3] = R5, centre
    tool = np.eye(4)
    tool[:3, :3], tool[:3, 3] = rotation_from_rotvec(geometry.tool_rotation)[0], geometry.tool_translation
    structure = OPWStructure(
        a1=a1,
        a2=a2,
        b=b,
        c2=c2,
        c3=c3,
        base=base,
        flange=invert(wrist) @ frames[6] @ tool,
        signs=np.array([1.0, 1.0, np.sign(axis[2] @ y), forward, 1.0, 1.0]),
        offsets=-np.array([0.0, t2, t23 - t2, t4, t5, 0.0]),
        theta_offset=np.array(geometry.theta_offset),
    )
    return structure if _reproduces(structure, geometry) else None


def _reproduces(structure: OPWStructure, geometry: ArmGeometry) -> bool:
    """Whether, for the poses of 16 random joint vectors, every solution flagged reachable reaches its pose."""
    rng = np.random.default_rng(0)
    joints = rng.uniform(-np.pi, np.pi, size=(16, 6))
    pose = forward_kinematics(geometry, joints)
    solutions, reachable = structure.solve(pose.position, pose.rotation)
    reached = forward_kinematics(geometry, solutions.reshape(-1, 6))
    size = max(geometry.reach, 1.0)
    position = np.linalg.norm(reached.position.reshape(16, 8, 3) - pose.position[:, None], axis=-1)
    rotation = np.linalg.norm(reached.rotation.reshape(16, 8, 3, 3) - pose.rotation[:, None], axis=(-2, -1))
    good = np.maximum(position, size * rotation) < _REPRODUCES * size
    return bool(np.all(good | ~reachable) and np.all(good.any(axis=1)))
