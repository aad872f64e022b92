"""Bring your own arm: the 6R serial chain of a URDF file, read with yourdfpy.

``load_urdf(path)`` walks the joints from a base link to a tip link: revolute (and continuous)
joints become the chain's six joints with their origins, axes and limits; fixed joints are
folded into the neighbouring origins; side branches made only of mimic and fixed joints (the
balancing cylinders and parallelogram levers of large industrial arms) are left out, as they
move nothing on the chain; visuals, collisions and meshes are never loaded (a ROS-Industrial
support package's ``package://`` meshes need not exist). The simulated body is then generated
from the chain (:mod:`ik_env.urdf`), not from the file.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.arms import ChainGeometry

__all__ = ["load_urdf"]

_CONTINUOUS_LIMITS = (-np.pi, np.pi)
"""Limits given to a continuous joint: one full turn, every angle it can take once."""


# A decimal number as URDF writes them. Python's float() also takes "nan", "inf" and "1_000",
# none of which is a length or an angle.
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")

# The joint attributes read as 3-vectors (defaults as in the URDF specification), with their units.
_VECTORS = (("origin", "xyz", "m"), ("origin", "rpy", "rad"), ("axis", "xyz", "unit vector"))


def _check_vectors(root, path: str) -> None:
    """Refuse joint origins and axes that are not exactly three numbers.

    yourdfpy keeps the first three numbers of ``xyz="0 0 0.705 0 1.57 0"`` and drops the rest
    silently (a rotation written into the translation), and fails on a word without naming the joint.
    """
    for joint in root.findall("joint"):
        for tag, attribute, unit in _VECTORS:
            element = joint.find(tag)
            text = None if element is None else element.get(attribute)
            if text is None:
                continue
            words = text.split()
            if len(words) != 3 or not all(_NUMBER.fullmatch(word) for word in words):
                raise ValueError(
                    f"load_urdf: joint {joint.get('name')!r} in {path!r} has <{tag} {attribute}={text!r}>; expected "
                    f"3 numbers ({unit}), got {len(words)} word(s)"
                )


def _read(path: str):
    """The yourdfpy model of ``path``, kinematics only; ValueError for a file that is not a URDF."""
    import yourdfpy
    from lxml import etree

    # yourdfpy recovers from malformed XML by dropping what it cannot read: refuse such files instead.
    try:
        tree = etree.parse(path)
    except etree.XMLSyntaxError as error:
        raise ValueError(f"load_urdf: {path!r} is not well-formed XML: {error}") from error
    _check_vectors(tree.getroot(), path)
    try:
        return yourdfpy.URDF.load(
            path, build_scene_graph=False, build_collision_scene_graph=False, load_meshes=False
        ).robot
    except (KeyError, AttributeError, TypeError, ValueError) as error:
        raise ValueError(f"load_urdf: {path!r} is not a URDF that can be read ({error!r})") from error


def _free(joint) -> bool:
    """Whether ``joint`` moves by a variable of its own (neither fixed nor a mimic of another)."""
    return joint.type != "fixed" and joint.mimic is None


def _check_tree(links: list[str], joints: Sequence, path: str) -> None:
    """Refuse joints between unknown links, links with two parents, and kinematic loops.

    Each would make the walks below wrong (a parent silently overwritten) or endless (a loop).
    """
    known = set(links)
    parent_of: dict[str, object] = {}
    for joint in joints:
        if joint.parent == joint.child:
            raise ValueError(
                f"load_urdf: {path!r} has a kinematic loop: joint {joint.name!r} makes link {joint.child!r} "
                "its own parent"
            )
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in known:
                raise ValueError(f"load_urdf: joint {joint.name!r} in {path!r} names {role} link {link!r}, not a link")
        if joint.child in parent_of:
            raise ValueError(
                f"load_urdf: link {joint.child!r} in {path!r} is the child of two joints, "
                f"{parent_of[joint.child].name!r} and {joint.name!r}; a URDF is a tree"
            )
        parent_of[joint.child] = joint
    cleared: set[str] = set()  # links known to lead up to a root
    for start in links:
        seen: list[str] = []
        link = start
        while link in parent_of and link not in cleared:
            if link in seen:
                steps = " -> ".join(f"link {a!r} -> joint {parent_of[a].name!r}" for a in seen[seen.index(link) :])
                raise ValueError(
                    f"load_urdf: {path!r} has a kinematic loop (child to parent): {steps} -> link {link!r}"
                )
            seen.append(link)
            link = parent_of[link].parent
        cleared.update(seen)


def _default_tip(children: dict[str, list], start: str) -> str:
    """The leaf below ``start`` with the most free joints above it; ``tool0`` among ties (REP 199)."""
    leaves: list[tuple[int, str]] = []
    stack = [(start, 0)]
    while stack:
        link, movable = stack.pop()
        below = children.get(link, [])
        if not below:
            leaves.append((movable, link))
        stack.extend((joint.child, movable + _free(joint)) for joint in below)
    most = max(count for count, _ in leaves)
    best = sorted(link for count, link in leaves if count == most)
    if len(best) == 1:
        return best[0]
    if "tool0" in best:
        return "tool0"
    raise ValueError(f"load_urdf: several tip links end the chain below {start!r} ({best}); pass tip_link")


def _free_below(children: dict[str, list], joint) -> str | None:
    """The name of a free joint at or below ``joint``, or None (a branch of mimic and fixed joints)."""
    stack = [joint]
    while stack:
        current = stack.pop()
        if _free(current):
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
    # Scaled by its largest entry first, so that (0, 0, 1e200) is a direction too and not an overflow.
    scale = float(np.max(np.abs(axis))) if axis.shape == (3,) else 0.0
    if not np.isfinite(scale) or scale == 0.0:
        raise ValueError(f"load_urdf: joint {joint.name!r} has no usable axis, got {joint.axis!r}")
    axis = axis / scale
    return axis / np.linalg.norm(axis)  # URDF axes are to be normalised by the reader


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
        with the most free (neither fixed nor mimic) joints above it; among several, ``tool0``
        (the ROS-Industrial tool frame), else ``ValueError`` asking for ``tip_link``.
    name : str, optional
        The arm's name; by default the URDF's robot name.
    reference : array-like, shape (6, 2), rad, optional
        A reference joint box for ``workspace="reference"`` and ``"small"``.

    Returns
    -------
    ChainGeometry
        With the joints' origins, axes (normalised), limits and names. A ``continuous`` joint
        on the chain becomes a revolute joint with the limits [-pi, pi]: one full turn, every
        pose it can reach once (the analytic FK, the closed form and the learners' joint
        boxes need no more; a wider box would only give each pose several joint vectors).
        Side branches of mimic and fixed joints only are left out.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file is not a readable URDF; a joint's ``<origin xyz rpy>`` or ``<axis xyz>`` is
        not 3 numbers; a joint names a link the file lacks, a link has two parent joints, or
        the joints make a loop; a link name is unknown, the tip is not below the base, the
        chain between them branches (a free joint leaves it, however deep in the branch), holds
        a joint that is neither revolute, continuous nor fixed (prismatic, floating, planar) or
        a mimic joint, or has other than 6 revolute joints; or if a revolute joint lacks limits.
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
    _check_tree(links, robot.joints, path)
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
            if other.name not in on_path and (movable := _free_below(children, other)) is not None:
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
