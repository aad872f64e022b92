"""The catalogue of arms: published industrial arms by name, and the resolution of a ``robot`` argument.

``ROBOTS`` maps a name to an arm description. Every number is sourced in ``docs/robots.md``:
the kinematic tables, the joint limits, and the reference boxes (chosen here, and held clear of
the singularities by ``tests/test_arms.py``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from ik_env.arms import ChainGeometry, OPWGeometry
from ik_env.chain import rotation_from_rpy, transform
from ik_env.geometry import PUMA560, ArmGeometry, DHGeometry

__all__ = ["ROBOTS", "resolve_robot"]

_HALF_PI = np.pi / 2

ABB_IRB2400 = OPWGeometry(
    a1=0.100,
    a2=-0.135,
    b=0.000,
    c1=0.615,
    c2=0.705,
    c3=0.755,
    c4=0.085,
    offsets=[0.0, 0.0, -_HALF_PI, 0.0, 0.0, 0.0],
    joint_limits=[
        [-3.1416, 3.1416],
        [-1.7453, 1.9199],
        [-1.0472, 1.1345],
        [-3.49, 3.49],
        [-2.0944, 2.0944],
        [-6.9813, 6.9813],
    ],
    name="abb-irb2400",
    reference=np.radians([[-60, 60], [-20, 60], [0, 60], [-90, 90], [25, 110], [-90, 90]]),
)
"""ABB IRB 2400/10 (OPW; limits of ROS-Industrial's ``abb_irb2400_support``)."""

KUKA_KR6_R700 = OPWGeometry(
    a1=0.025,
    a2=-0.035,
    b=0.000,
    c1=0.400,
    c2=0.315,
    c3=0.365,
    c4=0.080,
    offsets=[0.0, -_HALF_PI, 0.0, 0.0, 0.0, 0.0],
    sign_corrections=[-1, 1, 1, -1, 1, -1],
    joint_limits=np.radians([[-170, 170], [-190, 45], [-120, 156], [-185, 185], [-120, 120], [-350, 350]]),
    name="kuka-kr6-r700",
    reference=np.radians([[-60, 60], [-110, -30], [80, 140], [-90, 90], [25, 110], [-90, 90]]),
)
"""KUKA KR 6 R700 sixx (OPW and limits of ROS-Industrial's ``kuka_kr6_support``)."""

FANUC_R2000IB_210F = OPWGeometry(
    a1=0.312,
    a2=-0.225,
    b=0.000,
    c1=0.670,
    c2=1.075,
    c3=1.280,
    c4=0.235,
    offsets=[0.0, 0.0, -_HALF_PI, 0.0, 0.0, np.pi],
    sign_corrections=[1, 1, -1, -1, -1, -1],
    joint_limits=np.radians([[-180, 180], [-60, 76], [-132, 230], [-360, 360], [-125, 125], [-360, 360]]),
    name="fanuc-r2000ib-210f",
    reference=np.radians([[-60, 60], [-40, 40], [-70, -10], [-90, 90], [25, 110], [-90, 90]]),
)
"""FANUC R-2000iB/210F (OPW from ROS-Industrial's ``fanuc_r2000ib_support`` URDF)."""

UR5 = DHGeometry(
    alpha=[_HALF_PI, 0.0, 0.0, _HALF_PI, -_HALF_PI, 0.0],
    a=[0.0, -0.425, -0.39225, 0.0, 0.0, 0.0],
    d=[0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823],
    joint_limits=np.radians([[-360, 360], [-360, 360], [-180, 180], [-360, 360], [-360, 360], [-360, 360]]),
    name="ur5",
    reference=np.radians([[-60, 60], [-110, -30], [80, 140], [-180, 0], [25, 110], [-90, 90]]),
)
"""Universal Robots UR5 (standard DH of Universal Robots; its wrist is not spherical)."""

_UR_LIMITS = np.radians([[-360, 360], [-360, 360], [-180, 180], [-360, 360], [-360, 360], [-360, 360]])
_UR_REFERENCE = np.radians([[-60, 60], [-110, -30], [80, 140], [-180, 0], [25, 110], [-90, 90]])
_UR_ALPHA = [_HALF_PI, 0.0, 0.0, _HALF_PI, -_HALF_PI, 0.0]


def _ur(
    name: str, d1: float, a2: float, a3: float, d4: float, d5: float, d6: float, reference: np.ndarray = _UR_REFERENCE
) -> DHGeometry:
    """A Universal Robots e-Series arm from the six lengths of its published DH table (m)."""
    return DHGeometry(
        alpha=_UR_ALPHA,
        a=[0.0, a2, a3, 0.0, 0.0, 0.0],
        d=[d1, 0.0, 0.0, d4, d5, d6],
        joint_limits=_UR_LIMITS,
        name=name,
        reference=reference,
    )


# The UR3e's short forearm brings the UR5's box within 0.26 of the elbow singularity (normalised
# determinant of the wrist centre's Jacobian): its box is 10-20 deg further from it.
UR3E = _ur(
    "ur3e",
    0.15185,
    -0.24355,
    -0.2132,
    0.13105,
    0.08535,
    0.0921,
    reference=np.radians([[-60, 60], [-90, -10], [70, 130], [-180, 0], [25, 110], [-90, 90]]),
)
"""Universal Robots UR3e (UR's published DH table; wrist offset d5 = 85.35 mm)."""
UR5E = _ur("ur5e", 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996)
"""Universal Robots UR5e (UR's published DH table; wrist offset d5 = 99.7 mm)."""
UR10E = _ur("ur10e", 0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655)
"""Universal Robots UR10e (UR's published DH table; wrist offset d5 = 119.85 mm)."""
UR16E = _ur("ur16e", 0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655)
"""Universal Robots UR16e (UR's published DH table; wrist offset d5 = 119.85 mm)."""


def _urdf_chain(
    name: str,
    xyz: list[list[float]],
    axes: list[list[float]],
    tool_rpy: list[float],
    limits_deg: list[list[float]],
    reference_deg: list[list[float]],
    tool_xyz: list[float] | None = None,
) -> ChainGeometry:
    """A ROS-Industrial arm from its URDF joints (origins with rpy 0, axes) and its tool0 frame (rpy, xyz m)."""
    return ChainGeometry(
        origins=np.stack([transform(translation=p) for p in xyz]),
        axes=axes,
        flange=transform(rotation_from_rpy(tool_rpy), tool_xyz),
        joint_limits=np.radians(limits_deg),
        name=name,
        reference=np.radians(reference_deg),
    )


FANUC_CRX10IA_L = _urdf_chain(
    "fanuc-crx10ia-l",
    xyz=[[0, 0, 0.245], [0, 0, 0], [0, 0, 0.710], [0, 0, 0], [0.540, -0.150, 0], [0.160, 0, 0]],
    axes=[[0, 0, 1], [0, 1, 0], [0, -1, 0], [-1, 0, 0], [0, -1, 0], [-1, 0, 0]],
    tool_rpy=[np.pi, -_HALF_PI, 0.0],
    limits_deg=[[-180, 180], [-180, 180], [-270, 270], [-190, 190], [-180, 180], [-190, 190]],
    reference_deg=[[-60, 60], [10, 60], [-50, 10], [-90, 90], [25, 110], [-90, 90]],
)
"""FANUC CRX-10iA/L (joints of ROS-Industrial's ``fanuc_crx10ia_support``; wrist offset 150 mm)."""

ABB_CRB15000 = _urdf_chain(
    "abb-crb15000-5-95",
    xyz=[[0, 0, 0.265], [0, 0, 0], [0, 0, 0.444], [0, 0, 0.110], [0.470, 0, 0], [0.101, 0, 0.080]],
    axes=[[0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]],
    tool_rpy=[0.0, _HALF_PI, 0.0],
    limits_deg=[[-180, 180], [-180, 180], [-225, 85], [-180, 180], [-180, 180], [-180, 180]],
    reference_deg=[[-60, 60], [-20, 30], [10, 70], [-90, 90], [25, 110], [-90, 90]],
)
"""ABB GoFa CRB 15000-5/0.95 (joints of ROS-Industrial's ``abb_crb15000_support``; wrist offset 80 mm)."""

# Its zero folds the forearm down along the upper arm (joint 3 runs -5..355 deg): 90 deg holds it level.
YASKAWA_HC10 = _urdf_chain(
    "yaskawa-hc10",
    xyz=[[0, 0, 0.275], [0, 0, 0], [0, 0, 0.700], [0, 0, -0.500], [0, 0.162, 0], [0, 0, 0]],
    axes=[[0, 0, 1], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, -1, 0], [0, 0, 1]],
    tool_rpy=[np.pi, 0.0, 0.0],
    tool_xyz=[0.0, 0.0, -0.130],
    limits_deg=[[-180, 180], [-180, 180], [-5, 355], [-180, 180], [-180, 180], [-180, 180]],
    reference_deg=[[-60, 60], [10, 60], [40, 100], [-90, 90], [25, 110], [-90, 90]],
)
"""Yaskawa Motoman HC10 (joints of ROS-Industrial's ``motoman_hc10_support``; wrist offset 162 mm)."""

ROBOTS: Mapping[str, ArmGeometry] = MappingProxyType(
    {
        arm.name: arm
        for arm in (
            PUMA560,
            ABB_IRB2400,
            KUKA_KR6_R700,
            FANUC_R2000IB_210F,
            UR5,
            UR3E,
            UR5E,
            UR10E,
            UR16E,
            FANUC_CRX10IA_L,
            ABB_CRB15000,
            YASKAWA_HC10,
        )
    }
)
"""Catalogue name -> arm description (read-only): ``ik_env.ROBOTS["kuka-kr6-r700"]``."""


def resolve_robot(robot: str | os.PathLike[str] | ArmGeometry, name: str = "robot") -> ArmGeometry:
    """The arm description that ``robot`` names.

    Parameters
    ----------
    robot : str, path-like or ArmGeometry
        A catalogue name (a key of :data:`ROBOTS`), a description itself, or the path of a URDF
        file (a string ending in ``.urdf`` or any ``os.PathLike``), read by :func:`ik_env.load_urdf`
        with its default base and tip links.
    name : str
        Argument name quoted in errors.

    Returns
    -------
    ArmGeometry

    Raises
    ------
    TypeError
        For anything else.
    ValueError
        For an unknown catalogue name (the message lists the known ones), or a URDF that does not
        describe a 6R arm.
    FileNotFoundError
        For a URDF path that does not exist.
    """
    if isinstance(robot, ArmGeometry):
        return robot
    if isinstance(robot, os.PathLike) or (isinstance(robot, str) and robot.lower().endswith(".urdf")):
        from ik_env.urdf_loader import load_urdf  # yourdfpy loads in 0.4 s: only for URDF arms

        return load_urdf(robot)
    if isinstance(robot, str):
        if robot not in ROBOTS:
            raise ValueError(
                f"{name} must be a catalogue name {sorted(ROBOTS)}, an arm description or a .urdf path, got {robot!r}"
            )
        return ROBOTS[robot]
    raise TypeError(
        f"{name} must be a catalogue name (str), an arm description (ik_env.ArmGeometry) or a URDF path, "
        f"got {type(robot).__name__}"
    )
