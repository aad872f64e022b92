"""URDF text of any arm description, built from primitive shapes (no meshes).

The description's :class:`ik_env.chain.JointChain` is written joint by joint: revolute joint
``i`` turns link ``rotor{i}`` about the z axis of link ``frame{i-1}``, and a fixed joint carries
the chain's link transform from ``rotor{i}`` to ``frame{i}``. So ``frame1`` .. ``frame6`` are
exactly the chain's frames (for a standard DH table, the DH frames; ``frame6`` is the flange),
``frame0`` is the world (the chain's frame 0 is joint 1's origin) and link ``wrist`` is the
wrist centre, fixed to ``frame5``. Encoder offsets and the tool are applied in software by the
simulation, so only the fixed transforms are written.

Link ``i``'s mass, centre of mass and inertia (:class:`ik_env.errors.LinkMasses`) are those of
``frame{i}``, with a payload at the tool point lumped into ``frame6``; every other link is
massless, so PyBullet's inverse dynamics gives the arm's gravity torques.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from ik_env.chain import rpy_from_rotation
from ik_env.errors import PUMA560_MASSES, LinkMasses, default_masses
from ik_env.geometry import PUMA560, ArmGeometry

__all__ = ["WRIST_LINK", "frame_link_name", "joint_name", "masses_for", "urdf_text"]

WRIST_LINK = "wrist"
"""URDF name of the link at the wrist centre (fixed to ``frame5``)."""

_LINK_RADIUS = 0.03
_MOTOR_RADIUS, _MOTOR_LENGTH = 0.045, 0.09
# Links without mass still get an inertial: without one PyBullet prints a warning and gives them a mass.
_MASSLESS = '<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'


def frame_link_name(i: int) -> str:
    """URDF name of the link that is the chain's frame ``i`` (1 to 6; ``frame0`` is the world)."""
    return f"frame{i}"


def joint_name(i: int) -> str:
    """URDF name of the revolute joint of joint ``i`` (1 to 6)."""
    return f"joint{i}"


def _num(x: float) -> str:
    # Plain float formatting: numpy 2 scalars repr as "np.float64(...)", which URDF cannot parse.
    return f"{float(x):.17g}"


def _nums(values: Iterable[float]) -> str:
    return " ".join(map(_num, values))


_MOTOR_RGBA, _LINK_RGBA = "0.25 0.25 0.3 1", "0.9 0.55 0.15 1"


def _cylinder(
    xyz: tuple[float, float, float],
    rpy: tuple[float, float, float],
    radius: float,
    length: float,
    rgba: str = _LINK_RGBA,
) -> str:
    return (
        f'<visual><origin xyz="{_nums(xyz)}" rpy="{_nums(rpy)}"/>'
        f'<geometry><cylinder radius="{_num(radius)}" length="{_num(length)}"/></geometry>'
        f'<material name="c{rgba.replace(" ", "_")}"><color rgba="{rgba}"/></material></visual>'
    )


def _rotor_visuals(translation: NDArray[np.float64]) -> str:
    """A motor on the joint axis and the link to the next frame: along the axis, then across it."""
    x, y, z = (float(v) for v in translation)
    shapes = [_cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), _MOTOR_RADIUS, _MOTOR_LENGTH, _MOTOR_RGBA)]
    if abs(z) > 1e-9:
        shapes.append(_cylinder((0.0, 0.0, z / 2), (0.0, 0.0, 0.0), _LINK_RADIUS, abs(z)))
    across = np.hypot(x, y)
    if across > 1e-9:
        shapes.append(_cylinder((x / 2, y / 2, z), (0.0, np.pi / 2, np.arctan2(y, x)), _LINK_RADIUS, across))
    return "".join(shapes)


def masses_for(geometry: ArmGeometry) -> LinkMasses:
    """The mass model of ``geometry``: the PUMA 560's published one for its links, else :func:`default_masses`."""
    return PUMA560_MASSES if geometry.same_links(PUMA560) else default_masses(geometry)


def _inertial(masses: LinkMasses, i: int, payload: float, tool: NDArray[np.float64]) -> str:
    """Link ``i``'s inertial element; for link 6 with ``payload`` kg lumped in at ``tool`` (m, flange frame)."""
    mass, com = float(masses.mass[i - 1]), masses.center_of_mass[i - 1]
    inertia = np.diag(masses.inertia[i - 1])
    if i == 6 and payload:
        total = mass + payload
        lumped = (mass * com + payload * tool) / total
        # Parallel-axis theorem: both bodies' inertias about the common centre of mass (the payload is a point).
        inertia = inertia + sum(
            m * (np.dot(r, r) * np.eye(3) - np.outer(r, r)) for m, r in ((mass, com - lumped), (payload, tool - lumped))
        )
        mass, com = total, lumped
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = inertia
    return (
        f'<inertial><origin xyz="{_nums(com)}" rpy="0 0 0"/><mass value="{_num(mass)}"/>'
        f'<inertia ixx="{_num(ixx)}" ixy="{_num(ixy)}" ixz="{_num(ixz)}" iyy="{_num(iyy)}" iyz="{_num(iyz)}" '
        f'izz="{_num(izz)}"/></inertial>'
    )


def _origin(T: NDArray[np.float64]) -> str:
    return f'<origin xyz="{_nums(T[:3, 3])}" rpy="{_nums(rpy_from_rotation(T[:3, :3]))}"/>'


def urdf_text(
    geometry: ArmGeometry, name: str | None = None, masses: LinkMasses | None = None, payload: float = 0.0
) -> str:
    """Return the URDF of ``geometry``'s links (without encoder offsets and tool) and masses.

    Parameters
    ----------
    geometry : ArmGeometry
        Any arm description.
    name : str, optional
        Robot name written in the file; ``geometry.name`` by default.
    masses : LinkMasses, optional
        The links' masses; :func:`masses_for` ``(geometry)`` by default.
    payload : float, kg
        A point mass at ``geometry``'s tool point, lumped into link 6.

    Returns
    -------
    str
        A URDF document with links ``frame0`` .. ``frame6``, ``rotor1`` .. ``rotor6`` and ``wrist``.
    """
    chain = geometry.chain
    masses = masses_for(geometry) if masses is None else masses
    parts = [f'<?xml version="1.0"?>\n<robot name="{geometry.name if name is None else name}">']
    pedestal = _cylinder((0.0, 0.0, -0.3), (0.0, 0.0, 0.0), 0.08, 0.6, _MOTOR_RGBA)
    parts.append(f'<link name="{frame_link_name(0)}">{_MASSLESS}{pedestal}</link>')
    for i in range(1, 7):
        low, high = geometry.joint_limits[i - 1]
        link = chain.links[i - 1]
        parts.append(f'<link name="rotor{i}">{_MASSLESS}{_rotor_visuals(link[:3, 3])}</link>')
        inertial = _inertial(masses, i, payload, geometry.tool_translation)
        parts.append(f'<link name="{frame_link_name(i)}">{inertial}</link>')
        joint_origin = _origin(chain.base) if i == 1 else '<origin xyz="0 0 0" rpy="0 0 0"/>'
        parts.append(
            f'<joint name="{joint_name(i)}" type="revolute"><parent link="{frame_link_name(i - 1)}"/>'
            f'<child link="rotor{i}"/>{joint_origin}<axis xyz="0 0 1"/>'
            f'<limit lower="{_num(low)}" upper="{_num(high)}" effort="100" velocity="10"/></joint>'
        )
        parts.append(
            f'<joint name="fixed{i}" type="fixed"><parent link="rotor{i}"/><child link="{frame_link_name(i)}"/>'
            f"{_origin(link)}</joint>"
        )
        if i == 5:  # before joint 6, so that the flange stays the body's last link
            parts.append(f'<link name="{WRIST_LINK}">{_MASSLESS}</link>')
            parts.append(
                f'<joint name="fixed_wrist" type="fixed"><parent link="{frame_link_name(5)}"/>'
                f'<child link="{WRIST_LINK}"/><origin xyz="{_nums(chain.wrist_point)}" rpy="0 0 0"/></joint>'
            )
    parts.append("</robot>\n")
    return "\n".join(parts)
