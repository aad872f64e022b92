"""Bring your own arm: the 6R serial chain of a URDF file, read with yourdfpy.

``load_urdf(path)`` walks the joints from a base link to a tip link: revolute (and continuous)
joints become the chain's six joints with their origins, axes and limits; fixed joints are
folded into the neighbouring origins; visuals, collisions and meshes are never loaded (a
ROS-Industrial support package's ``package://`` meshes need not exist). The simulated body is
then generated from the chain (:mod:`ik_env.urdf`), not from the file.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.arms import ChainGeometry

__all__ = ["load_urdf"]

_CONTINUOUS_LIMITS = (-np.pi, np.pi)
"""Limits given to a continuous joint: one full turn, every angle it can take once."""


def _read(path: str):
    """The yourdfpy model of ``path``, kinematics only; ValueError for a file that is not a URDF."""
    import yourdfpy
    from lxml import etree

    # yourdfpy recovers from malformed XML by dropping what it cannot read: refuse such files instead.
    try:
        etree.parse(path)
    except etree.XMLSyntaxError as error:
        raise ValueError(f"load_urdf: {path!r} is not well-formed XML: {error}") from error
    try:
        return yourdfpy.URDF.load(
            path, build_scene_graph=False, build_collision_scene_graph=False, load_meshes=False
        ).robot
    except (KeyError, AttributeError, TypeError, ValueError) as error:
        raise ValueError(f"load_urdf: {path!r} is not a URDF that can be read ({error!r})") from error


def _default_tip(children: dict[str, list], start: str) -> str:
    """The leaf below ``start`` with the most movable joints above it; ``tool0`` among ties (REP 199)."""
    leaves: list[tuple[int, str]] = []
    stack = [(start, 0)]
    while stack:
        link, movable = stack.pop()
        below = children.get(link, [])
        if not below:
            leaves.append((movable, link))
        stack.extend((joint.child, movable + (joint.type != "fixed")) for joint in below)
    most = max(count for count, _ in leaves)
    best = sorted(link for count, link in leaves if count == most)
    if len(best) == 1:
        return best[0]
    if "tool0" in best:
        return "tool0"
    raise ValueError(f"load_urdf: several tip links end the chain below {start!r} ({best}); pass tip_link")


def _movable_below(children: dict[str, list], joint) -> str | None:
    """The name of a movable joint at or below ``joint``, or None."""
    stack = [joint]
    while stack:
        current = stack.pop()
        if current.type != "fixed":
            return current.name
        stack.extend(children.get(current.child, []))
    return None


def _limits(joint) -> tuple[float, float]:
    if joint.type == "continuous":
        return _CONTINUOUS_LIMITS
    limit = joint.limit
    if limit is None or limit.lower is None or limit.upper is None:
        raise ValueError(f"load_urdf: revolute joint {joint.name!r} has no <limit lower=... upper=...>")
    if not limit.lower < limit.upper:
        raise ValueError(f"load_urdf: joint {joint.name!r} needs lower < upper, got {limit.lower} and {limit.upper}")
    return float(limit.lower), float(limit.upper)


def _axis(joint) -> NDArray[np.float64]:
    axis = np.asarray(joint.axis, dtype=np.float64)
    norm = np.linalg.norm(axis)
    if axis.shape != (3,) or not np.isfinite(norm) or norm == 0.0:
        raise ValueError(f"load_urdf: joint {joint.name!r} has no usable axis, got {joint.axis!r}")
    return axis / norm  # URDF axes are to be normalised by the reader


def load_urdf(
    path: str | os.PathLike[str],
    base_link: str | None = None,
    tip_link: str | None = None,
    *,
    name: str | None = None,
    reference: ArrayLike | None = None,
) -> ChainGeometry:
    """The 6R arm between two links of a URDF file, as a :class:`ik_env.ChainGeometry`.

    Parameters
    ----------
    path : str or os.PathLike
        The URDF file. Meshes it names are not read.
    base_link : str, optional
        The link whose frame is the arm's base (the world of the simulation); by default the
        URDF's root link.
    tip_link : str, optional
        The link whose frame is the arm's flange. By default the leaf link below ``base_link``
        with the most movable joints above it; among several, ``tool0`` (the ROS-Industrial
        tool frame), else ``ValueError`` asking for ``tip_link``.
    name : str, optional
        The arm's name; by default the URDF's robot name.
    reference : array-like, shape (6, 2), rad, optional
        A reference joint box for ``workspace="reference"`` and ``"small"``.

    Returns
    -------
    ChainGeometry
        With the joints' origins, axes (normalised), limits and names. A ``continuous`` joint
        gets the limits [-pi, pi] (one full turn: every angle it can reach once).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file is not a readable URDF, a link name is unknown, the tip is not below the
        base, the chain between them branches (a movable joint leaves it), holds a joint that
        is neither revolute, continuous nor fixed (prismatic, floating, planar) or a mimic
        joint, or has other than 6 revolute joints; or if a revolute joint lacks limits.
    TypeError
        If ``path`` is not a str or path-like.
    """
    if not isinstance(path, str | os.PathLike):
        raise TypeError(f"path must be a str or os.PathLike naming a URDF file, got {type(path).__name__}")
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"load_urdf: no URDF file at {path!r}")
    if not os.path.isfile(path):
        raise ValueError(f"load_urdf: {path!r} is not a file")
    robot = _read(path)
    links = [link.name for link in robot.links]
    parent_joint = {joint.child: joint for joint in robot.joints}
    children: dict[str, list] = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append(joint)
    for role, link in (("base_link", base_link), ("tip_link", tip_link)):
        if link is not None and link not in links:
            raise ValueError(f"load_urdf: {role} {link!r} is not a link of {path!r}; its links are {links}")
    if base_link is None:
        roots = [link for link in links if link not in parent_joint]
        if len(roots) != 1:
            raise ValueError(f"load_urdf: {path!r} has {len(roots)} root links {roots}; pass base_link")
        base_link = roots[0]
    if tip_link is None:
        tip_link = _default_tip(children, base_link)

    path_joints = []
    link = tip_link
    while link != base_link:
        if link not in parent_joint:
            raise ValueError(f"load_urdf: tip_link {tip_link!r} is not below base_link {base_link!r} in {path!r}")
        path_joints.append(parent_joint[link])
        link = parent_joint[link].parent
    path_joints.reverse()
    on_path = {joint.name for joint in path_joints}
    for joint in path_joints[:-1]:  # links strictly between base and tip
        for other in children.get(joint.child, []):
            if other.name not in on_path and (movable := _movable_below(children, other)) is not None:
                raise ValueError(
                    f"load_urdf: the chain from {base_link!r} to {tip_link!r} branches at link {joint.child!r}: "
                    f"joint {movable!r} moves off it; a serial arm is needed (choose base_link and tip_link on one arm)"
                )
    return _chain(path, path_joints, base_link, tip_link, name or robot.name or "urdf-arm", reference)


def _chain(
    path: str,
    joints: Sequence,
    base_link: str,
    tip_link: str,
    name: str,
    reference: ArrayLike | None,
) -> ChainGeometry:
    origins, axes, limits, names = [], [], [], []
    pending = np.eye(4)  # fixed transforms since the last revolute joint (or the base)
    for joint in joints:
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=np.float64)
        if joint.type == "fixed":
            pending = pending @ origin
            continue
        if joint.type not in ("revolute", "continuous"):
            raise ValueError(
                f"load_urdf: joint {joint.name!r} is {joint.type}; only revolute, continuous and fixed joints make a "
                "6R arm"
            )
        if joint.mimic is not None:
            raise ValueError(
                f"load_urdf: joint {joint.name!r} mimics {joint.mimic.joint!r}; a 6R arm has 6 free joints"
            )
        origins.append(pending @ origin)
        axes.append(_axis(joint))
        limits.append(_limits(joint))
        names.append(joint.name)
        pending = np.eye(4)
    if not names:
        raise ValueError(f"load_urdf: no revolute chain between {base_link!r} and {tip_link!r} in {path!r}")
    if len(names) != 6:
        raise ValueError(
            f"load_urdf: {len(names)} revolute joints between {base_link!r} and {tip_link!r} ({names}); a 6R arm "
            "needs exactly 6"
        )
    return ChainGeometry(
        origins=np.stack(origins),
        axes=np.stack(axes),
        flange=pending,
        joint_limits=np.array(limits),
        name=name,
        reference=reference,
        joint_names=tuple(names),
    )
