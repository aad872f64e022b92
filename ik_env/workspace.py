"""Joint-space workspaces: the boxes that learning and evaluation sample from."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.geometry import _PSOM_DEG, ArmGeometry
from ik_env.validators import is_real_number, real_array

__all__ = ["WORKSPACE_NAMES", "Workspace", "make_workspace", "one_row"]

_PSOM_CENTRE_DEG = _PSOM_DEG.mean(axis=1)
_SMALL_HALF_WIDTH_DEG = 15.0
_FLOATS = (np.dtype(np.float32), np.dtype(np.float64))

WORKSPACE_NAMES = ("paper-nn", "paper-psom", "full", "reference", "small")
"""Named workspaces: the PUMA's Sec. IV-A (30 deg a joint) and Sec. IV-B boxes, the joint limits,
an arm's reference box and the 30 deg box around its centre."""


@dataclass(frozen=True, eq=False)
class Workspace:
    """A box of commanded joint angles.

    Attributes
    ----------
    low, high : ndarray, shape (6,), rad
        Corners of the box.
    name : str
        The workspace's name, or ``"custom"``.
    """

    low: NDArray[np.float64]
    high: NDArray[np.float64]
    name: str = "custom"

    def __post_init__(self) -> None:
        for attribute in ("low", "high"):
            value = real_array(getattr(self, attribute), f"Workspace.{attribute}", "joint angles of shape (6,) in rad")
            value.flags.writeable = False
            object.__setattr__(self, attribute, value)

    def __reduce__(self) -> tuple[type, tuple[NDArray[np.float64], NDArray[np.float64], str]]:
        # Copies and pickles go through the constructor: numpy copies come back writeable.
        return type(self), (self.low, self.high, self.name)

    @property
    def center(self) -> NDArray[np.float64]:
        """Centre of the box, shape (6,), rad."""
        return 0.5 * (self.low + self.high)

    @property
    def half_width(self) -> NDArray[np.float64]:
        """Half the side of the box in each joint, shape (6,), rad."""
        return 0.5 * (self.high - self.low)

    @cached_property
    def _affine(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``center``, ``half_width`` and ``high - low``, computed once (the box never changes)."""
        return self.center, self.half_width, np.subtract(self.high, self.low)

    def sample(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """Draw ``n`` joint vectors uniformly in the box; shape (n, 6), rad.

        The numbers of ``rng.uniform(low, high, size=(n, 6))``: ``low + (high - low) * u`` with
        ``u`` the generator's next ``n * 6`` doubles, as numpy's ``uniform`` computes them.
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        if type(n) is not int and (not is_real_number(n) or not np.isfinite(n) or int(n) != n):
            raise ValueError(f"n must be a non-negative integer, got {n!r}")
        if n < 0:
            raise ValueError(f"n must be a non-negative integer, got {n!r}")
        # Written out: ``uniform``'s broadcasting and range checks cost more than one row's draw.
        return self.low + self._affine[2] * rng.random((int(n), 6))

    def contains(self, joints: ArrayLike) -> NDArray[np.bool_]:
        """Whether each row of ``joints`` (n, 6) lies in the box; shape (n,)."""
        q = np.atleast_2d(np.asarray(joints, dtype=np.float64))
        return np.all((q >= self.low) & (q <= self.high), axis=1)

    def to_joints(self, action: ArrayLike) -> NDArray[np.float64]:
        """Map normalised actions onto the box, affinely: -1 -> low, 1 -> high.

        Parameters
        ----------
        action : array-like, shape (6,) or (n, 6)
            Normalised actions, [-1, 1] inside the box (beyond it outside).

        Returns
        -------
        ndarray, shape of ``action``, rad
        """
        center, half_width, _ = self._affine
        if not one_row(action):
            action = _rows_of_six(action, "action", "normalised joint actions")
        return center + action * half_width  # a float32 row widens to float64 exactly, as real_array's copy

    def to_action(self, joints: ArrayLike) -> NDArray[np.float64]:
        """Inverse of :meth:`to_joints`: joints (6,) or (n, 6) rad as normalised actions of the same shape."""
        center, half_width, _ = self._affine
        if not one_row(joints):
            joints = _rows_of_six(joints, "joints", "joint angles in rad")
        return (joints - center) / half_width

    def __repr__(self) -> str:
        low = np.round(np.degrees(self.low), 2).tolist()
        high = np.round(np.degrees(self.high), 2).tolist()
        return f"Workspace(name={self.name!r}, low_deg={low}, high_deg={high})"


def one_row(value: object) -> bool:
    """Whether ``value`` is one finite (6,) float32 or float64 array, which needs no conversion or check."""
    # A sum of floats is finite only if each is (an overflow sends finite rows the checked way, no harm).
    return (
        type(value) is np.ndarray
        and value.shape == (6,)
        and value.dtype in _FLOATS
        and math.isfinite(sum(value.tolist()))
    )


def _rows_of_six(value: ArrayLike, name: str, what: str) -> NDArray[np.float64]:
    array = real_array(value, name, f"{what} of shape (6,) or (n, 6)")
    if array.ndim not in (1, 2) or array.shape[-1] != 6 or not np.all(np.isfinite(array)):
        raise ValueError(
            f"{name} must be finite {what} of shape (6,) or (n, 6), one entry per joint, got shape {array.shape}: "
            f"{array.tolist()!r}"
        )
    return array


def make_workspace(workspace: str | tuple[ArrayLike, ArrayLike] | Workspace, geometry: ArmGeometry) -> Workspace:
    """Resolve a workspace name or an explicit ``(low, high)`` box in rad.

    Parameters
    ----------
    workspace : {"paper-nn", "paper-psom", "full", "reference", "small"}, (low, high) or Workspace
        ``"full"``: the joint limits. ``"reference"``: the arm's documented reference box
        (``geometry.reference``; for the PUMA 560 ``paper-psom``), clear of the wrist, shoulder
        and elbow singularities for the catalogue arms. ``"small"``: 30 deg in each joint around
        the reference box's centre (for the PUMA ``paper-nn``). ``"paper-nn"``, ``"paper-psom"``:
        the paper's PUMA boxes (Sec. IV-A and IV-B), on any arm whose limits contain them.
        ``(low, high)``: shape (6,) each, in rad. Every box must lie inside the joint limits.
    geometry : ArmGeometry
        Provides the joint limits that the box must respect, and the reference box.

    Returns
    -------
    Workspace
    """
    limits = geometry.joint_limits
    if isinstance(workspace, Workspace):
        box = workspace
    elif isinstance(workspace, str):
        if workspace == "paper-psom":
            box = Workspace(np.radians(_PSOM_DEG[:, 0]), np.radians(_PSOM_DEG[:, 1]), workspace)
        elif workspace == "paper-nn":
            box = Workspace(np.radians(_PSOM_CENTRE_DEG - 15.0), np.radians(_PSOM_CENTRE_DEG + 15.0), workspace)
        elif workspace == "full":
            box = Workspace(limits[:, 0], limits[:, 1], workspace)
        elif workspace in ("reference", "small"):
            box = _reference_box(workspace, geometry)
        else:
            raise ValueError(
                f"workspace must be one of {list(WORKSPACE_NAMES)} or a (low, high) pair, got {workspace!r}"
            )
    else:
        try:
            low, high = workspace
        except (TypeError, ValueError) as error:
            raise TypeError(
                f"workspace must be one of {list(WORKSPACE_NAMES)} or a (low, high) pair of shape (6,) arrays in rad, "
                f"got {workspace!r}"
            ) from error
        low = real_array(low, "workspace low", "joint angles of shape (6,) in rad")
        high = real_array(high, "workspace high", "joint angles of shape (6,) in rad")
        if low.shape != (6,) or high.shape != (6,):
            raise ValueError(f"workspace (low, high) must both have shape (6,), got {low.shape} and {high.shape}")
        box = Workspace(low, high)
    if not (np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))) or np.any(box.low >= box.high):
        raise ValueError(f"workspace needs finite low < high in every joint, got {box!r}")
    if np.any(box.low < limits[:, 0]) or np.any(box.high > limits[:, 1]):
        raise ValueError(
            f"workspace must lie inside the joint limits {np.round(np.degrees(limits)).tolist()} deg, got {box!r}"
        )
    return box


def _reference_box(workspace: str, geometry: ArmGeometry) -> Workspace:
    if geometry.reference is None:
        raise ValueError(
            f"workspace={workspace!r} needs the arm's reference box, and {geometry.name!r} has none: give it one "
            "(reference=(6, 2) rad in its description, e.g. load_urdf(path, reference=...)), or use workspace='full' "
            "or a (low, high) pair"
        )
    if workspace == "reference":
        return Workspace(geometry.reference[:, 0], geometry.reference[:, 1], workspace)
    # Centred in degrees, as paper-nn is, so that the PUMA's "small" is paper-nn to the last bit.
    centre_deg = np.degrees(geometry.reference).mean(axis=1)
    return Workspace(
        np.radians(centre_deg - _SMALL_HALF_WIDTH_DEG), np.radians(centre_deg + _SMALL_HALF_WIDTH_DEG), workspace
    )
