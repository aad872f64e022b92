"""URDF text of a DH geometry, built from primitive shapes.

Each DH joint ``i`` becomes a revolute joint about the z axis of frame ``i-1`` whose child
link ``rotor{i}`` carries the fixed part ``Tz(d_i) Tx(a_i) Rx(alpha_i)`` to link ``frame{i}``,
so the URDF links ``frame0`` .. ``frame6`` are exactly the DH frames. Encoder offsets and the
tool are applied in software by the simulation, so only ``a``, ``d`` and ``alpha`` are written.
"""

from __future__ import annotations

import numpy as np

from ik_env.geometry import DHGeometry

__all__ = ["frame_link_name", "joint_name", "urdf_text"]

_LINK_RADIUS = 0.03
_MOTOR_RADIUS, _MOTOR_LENGTH = 0.045, 0.09
# Every link gets a nominal inertial: without one PyBullet prints a warning per link. The body is
# only ever posed, never simulated, so the values do not matter.
_INERTIAL = (
    '<inertial><mass value="0.1"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>'
)


def frame_link_name(i: int) -> str:
    """URDF name of the link that is DH frame ``i`` (0 to 6)."""
    return f"frame{i}"


def joint_name(i: int) -> str:
    """URDF name of the revolute joint of DH joint ``i`` (1 to 6)."""
    return f"joint{i}"


def _num(x: float) -> str:
    # Plain float formatting: numpy 2 scalars repr as "np.float64(...)", which URDF cannot parse.
    return f"{float(x):.17g}"


_MOTOR_RGBA, _LINK_RGBA = "0.25 0.25 0.3 1", "0.9 0.55 0.15 1"


def _cylinder(
    xyz: tuple[float, float, float],
    rpy: tuple[float, float, float],
    radius: float,
    length: float,
    rgba: str = _LINK_RGBA,
) -> str:
    return (
        f'<visual><origin xyz="{" ".join(map(_num, xyz))}" rpy="{" ".join(map(_num, rpy))}"/>'
        f'<geometry><cylinder radius="{_num(radius)}" length="{_num(length)}"/></geometry>'
        f'<material name="c{rgba.replace(" ", "_")}"><color rgba="{rgba}"/></material></visual>'
    )


def _rotor_visuals(a: float, d: float) -> str:
    """A motor on the joint axis and the link from it to the next frame: along z by d, then x by a."""
    shapes = [_cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), _MOTOR_RADIUS, _MOTOR_LENGTH, _MOTOR_RGBA)]
    if abs(d) > 1e-9:
        shapes.append(_cylinder((0.0, 0.0, d / 2), (0.0, 0.0, 0.0), _LINK_RADIUS, abs(d)))
    if abs(a) > 1e-9:
        shapes.append(_cylinder((a / 2, 0.0, d), (0.0, np.pi / 2, 0.0), _LINK_RADIUS, abs(a)))
    return "".join(shapes)


def urdf_text(geometry: DHGeometry, name: str = "puma560") -> str:
    """Return the URDF of ``geometry``'s links (without encoder offsets and tool).

    Parameters
    ----------
    geometry : DHGeometry
    name : str
        Robot name written in the file.

    Returns
    -------
    str
        A URDF document with links ``frame0`` .. ``frame6``, ``rotor1`` .. ``rotor6``.
    """
    parts = [f'<?xml version="1.0"?>\n<robot name="{name}">']
    pedestal = _cylinder((0.0, 0.0, -0.3), (0.0, 0.0, 0.0), 0.08, 0.6, _MOTOR_RGBA)
    parts.append(f'<link name="{frame_link_name(0)}">{_INERTIAL}{pedestal}</link>')
    for i in range(1, 7):
        a, d, alpha = geometry.a[i - 1], geometry.d[i - 1], geometry.alpha[i - 1]
        low, high = geometry.joint_limits[i - 1]
        parts.append(f'<link name="rotor{i}">{_INERTIAL}{_rotor_visuals(a, d)}</link>')
        parts.append(f'<link name="{frame_link_name(i)}">{_INERTIAL}</link>')
        parts.append(
            f'<joint name="{joint_name(i)}" type="revolute"><parent link="{frame_link_name(i - 1)}"/>'
            f'<child link="rotor{i}"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>'
            f'<limit lower="{_num(low)}" upper="{_num(high)}" effort="100" velocity="10"/></joint>'
        )
        parts.append(
            f'<joint name="fixed{i}" type="fixed"><parent link="rotor{i}"/><child link="{frame_link_name(i)}"/>'
            f'<origin xyz="{_num(a)} 0 {_num(d)}" rpy="{_num(alpha)} 0 0"/></joint>'
        )
    parts.append("</robot>\n")
    return "\n".join(parts)
