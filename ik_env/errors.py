"""Non-geometric errors of the simulated robot: link masses, periodic joint errors, thermal growth.

The errors themselves are fields of :class:`ik_env.Perturbation` (``joint_compliance``,
``payload``, ``periodic_amplitude``, ``periodic_phase``, ``thermal_growth``,
``thermal_time_constant``), so they compose and are scheduled like the geometric ones; this
module holds what they need besides: the arm's mass model (:class:`LinkMasses`, written into
the generated URDF, whose gravity torques PyBullet's inverse dynamics computes) and the two
closed-form laws.

- Periodic joint error (encoder eccentricity, gear error), per joint and harmonic ``k = 1, 2``:
  ``true = commanded + sum_k A_k sin(k q + phi_k)`` (:func:`periodic_error`).
- Thermal growth of every length after ``movements``:
  ``length(t) = nominal (1 + growth (1 - exp(-movements / tau)))`` (:func:`thermal_scale`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env.geometry import ArmGeometry
from ik_env.validators import real_array

__all__ = [
    "DEFAULT_LINK_DENSITY",
    "GRAVITY",
    "MAX_THERMAL_GROWTH",
    "PUMA560_MASSES",
    "LinkMasses",
    "default_masses",
    "periodic_error",
    "thermal_scale",
]

GRAVITY = 9.80665
"""Standard gravity (m/s^2), along -z of the world frame (DH frame 0 of the PUMA: z is up)."""

MAX_THERMAL_GROWTH = 0.01
"""Bound on ``|thermal_growth|`` (m per m): 1 % is a steel arm 800 K warmer, far beyond any
workshop; a larger value is a units mistake (say micrometres given as metres)."""

DEFAULT_LINK_DENSITY = 30.0
"""Mass per metre of link (kg/m) of :func:`default_masses`: the PUMA's upper arm and forearm
(17.4 kg over 0.46 m and 4.8 kg over 0.43 m, Armstrong et al. 1986) bracket it."""

_MIN_LINK_MASS = 0.1
"""Mass (kg) :func:`default_masses` gives a link of (nearly) no length, such as a wrist link."""


def _masses_array(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    array = real_array(value, name, f"an array of shape {shape}")
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a finite array of shape {shape}, got {array.tolist()}")
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class LinkMasses:
    """Mass, centre of mass and inertia of each of the six moving links of an arm.

    Link ``i`` (1 to 6) is what joint ``i`` turns; its values are in the chain's frame ``i``
    (for a standard DH table, DH frame ``i``: at joint ``i+1``, moving with link ``i``).
    Gravity torques only need the masses and centres of mass; the inertias are written into
    the URDF for completeness (the body is never simulated with velocities).

    Parameters
    ----------
    mass : array-like, shape (6,), kg
        Link masses, each >= 0.
    center_of_mass : array-like, shape (6, 3), m
        Centre of mass of each link in its frame.
    inertia : array-like, shape (6, 3), kg m^2
        Principal moments ``(Ixx, Iyy, Izz)`` about the centre of mass, along the frame's axes;
        each >= 0.

    Raises
    ------
    TypeError
        For non-numeric values.
    ValueError
        For wrong shapes, non-finite or negative masses and moments.
    """

    mass: NDArray[np.float64]
    center_of_mass: NDArray[np.float64] = field(default_factory=lambda: np.zeros((6, 3)))
    inertia: NDArray[np.float64] = field(default_factory=lambda: np.zeros((6, 3)))

    def __post_init__(self) -> None:
        for name, shape in (("mass", (6,)), ("center_of_mass", (6, 3)), ("inertia", (6, 3))):
            object.__setattr__(self, name, _masses_array(getattr(self, name), f"LinkMasses.{name}", shape))
        for name in ("mass", "inertia"):
            if np.any(getattr(self, name) < 0):
                raise ValueError(f"LinkMasses.{name} must be >= 0, got {getattr(self, name).tolist()}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LinkMasses):
            return NotImplemented
        return all(np.array_equal(getattr(self, n), getattr(other, n)) for n in ("mass", "center_of_mass", "inertia"))

    def __hash__(self) -> int:
        return hash((self.mass.tobytes(), self.center_of_mass.tobytes(), self.inertia.tobytes()))

    def __reduce__(self) -> tuple[type, tuple[NDArray[np.float64], ...]]:
        return type(self), (self.mass, self.center_of_mass, self.inertia)


PUMA560_MASSES = LinkMasses(
    # Armstrong, Khatib & Burdick (1986), Table of link masses; link 1's mass was not measured
    # (its axis is vertical, so it carries no gravity torque): 0 here.
    mass=[0.0, 17.40, 4.80, 0.82, 0.34, 0.09],
    # Armstrong's centres of mass as tabulated in standard DH frames by Corke's Robotics Toolbox
    # (Puma560), moved by hand into Fu, Gonzalez & Lee's frames (ik_env.PUMA560): frame 2 sits
    # d_2 = 0.14909 m further along the shoulder axis, frame 3's x and y are reversed, frame 4's
    # y is reversed, frame 6 is at the flange (d_6 = 0.05625 m beyond the wrist).
    center_of_mass=[
        [0.0, 0.0, 0.0],
        [-0.3638, 0.006, 0.2275 - 0.14909],
        [0.0203, 0.0141, 0.070],
        [0.0, -0.019, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.032 - 0.05625],
    ],
    inertia=[
        [0.0, 0.35, 0.0],
        [0.13, 0.524, 0.539],
        [0.066, 0.086, 0.0125],
        [1.8e-3, 1.3e-3, 1.8e-3],
        [0.3e-3, 0.4e-3, 0.3e-3],
        [0.15e-3, 0.15e-3, 0.04e-3],
    ],
)
"""The PUMA 560's link masses (kg), centres of mass (m) and inertias (kg m^2) in the frames of
:data:`ik_env.PUMA560` (Armstrong, Khatib & Burdick 1986; see docs/env.md for what is uncertain)."""


def default_masses(geometry: ArmGeometry, density: float = DEFAULT_LINK_DENSITY) -> LinkMasses:
    """A rough mass model for an arm without published masses: uniform rods along its links.

    Link ``i`` is a rod from joint ``i``'s origin to joint ``i+1``'s (the flange for link 6)
    of ``density`` kg per metre (at least 0.1 kg), its centre of mass at the rod's middle, its
    moments those of a rod about its middle, ``m L^2 / 12``, on every axis.

    Parameters
    ----------
    geometry : ArmGeometry
        The arm (its nominal chain).
    density : float, kg/m
        Mass per metre of link, > 0.

    Returns
    -------
    LinkMasses
    """
    if not isinstance(geometry, ArmGeometry):
        raise TypeError(f"geometry must be an ik_env.ArmGeometry, got {type(geometry).__name__}")
    if isinstance(density, bool) or not isinstance(density, int | float) or not np.isfinite(density) or density <= 0:
        raise ValueError(f"density must be a finite number of kg/m > 0, got {density!r}")
    links = geometry.chain.links
    # Link i's rod starts at joint i's origin, which is -R^T t in frame i for the link transform (R, t).
    start = -np.einsum("nji,nj->ni", links[:, :3, :3], links[:, :3, 3])
    length = np.linalg.norm(links[:, :3, 3], axis=1)
    mass = np.maximum(density * length, _MIN_LINK_MASS)
    return LinkMasses(mass, start / 2, np.repeat((mass * length**2 / 12)[:, None], 3, axis=1))


def periodic_error(
    joints: NDArray[np.float64], amplitude: NDArray[np.float64], phase: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The periodic joint error ``sum_k A_k sin(k q + phi_k)`` (n, 6) rad, ``k = 1, 2``.

    Parameters
    ----------
    joints : ndarray, shape (n, 6), rad
        Commanded joint angles ``q``.
    amplitude, phase : ndarray, shape (6, 2), rad
        ``A_k`` and ``phi_k``: row ``i`` is joint ``i+1``, column ``k-1`` the ``k``-th harmonic
        (once and twice per revolution).
    """
    return amplitude[:, 0] * np.sin(joints + phase[:, 0]) + amplitude[:, 1] * np.sin(2.0 * joints + phase[:, 1])


def thermal_scale(movements: ArrayLike, growth: float, time_constant: float) -> NDArray[np.float64]:
    """The factor ``1 + growth (1 - exp(-movements / tau))`` every length is multiplied by.

    Parameters
    ----------
    movements : array-like of int
        Movements made before the one observed (the warm-up clock).
    growth : float, m per m
        Relative growth at saturation.
    time_constant : float, movements
        ``tau``; 0 means saturated from the start.
    """
    count = np.asarray(movements, dtype=np.float64)
    if time_constant == 0.0:
        return np.full(count.shape, 1.0 + growth)
    return 1.0 + growth * -np.expm1(-count / time_constant)
