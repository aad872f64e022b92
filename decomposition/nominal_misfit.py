"""Is the nominal arm this robot's? Its forward kinematics at the records' joints, against their poses.

Residual learning (``decomposition.residual``) can only learn what is near the nominal arm:
:func:`check_nominal` refuses records that the nominal's forward kinematics misses by far more
than a change of the arm explains (another arm's data, or the default PUMA 560 for another arm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from decomposition.records import Records
from ik_env import ArmGeometry, forward_kinematics, geodesic_angle

__all__ = ["NOMINAL_TOLERANCE", "NominalMisfit", "check_nominal"]

NOMINAL_TOLERANCE = (0.2, 0.5)
"""Median misfits (m, rad) of the nominal arm's poses beyond which it is taken for another arm.

Measured at 300 joints drawn from ``paper-psom``, ``paper-nn`` and the joint limits of the PUMA
560: the calibration experiment's changes (``comparison.experiments.calibration.KINDS``) give
at most 37 mm and 0.12 rad median alone, the four geometric ones together 79 mm and 0.15 rad
median (122 mm and 0.25 rad at worst); the arms of ``ik_env.ROBOTS`` taken for one another
(the PUMA 560 and the KUKA KR 6 R700 as nominals) 550 mm and 1.57 rad median at least. Either
median above its bound refuses: 2.5 and 3.4 times the largest change, 2.7 and 3.1 times below
the nearest other arm.
"""


@dataclass(frozen=True)
class NominalMisfit:
    """How far the nominal arm's forward kinematics at the records' joints is from their observed poses.

    Attributes
    ----------
    position_median, position_max : float, m
    orientation_median, orientation_max : float, rad
        The geodesic angle between the nominal and the observed rotation.
    """

    position_median: float
    position_max: float
    orientation_median: float
    orientation_max: float


def check_nominal(
    records: Records, nominal: ArmGeometry, *, tolerance: tuple[float, float] = NOMINAL_TOLERANCE
) -> NominalMisfit:
    """The nominal arm's misfit to the records, or a ValueError when it is another arm's.

    Parameters
    ----------
    records : Records
        Movements: the joints commanded and the poses observed.
    nominal : ArmGeometry
        The nominal description that residual learning starts from.
    tolerance : (float, float), m and rad
        Bounds on the median position and orientation misfits (:data:`NOMINAL_TOLERANCE`).

    Returns
    -------
    NominalMisfit

    Raises
    ------
    ValueError
        When either median misfit exceeds its bound: no change of this arm explains the
        records, and a correction learned from them would answer far off.
    """
    if not isinstance(records, Records):
        raise TypeError(f"records must be decomposition.Records, got {type(records).__name__}")
    if not isinstance(nominal, ArmGeometry):
        raise TypeError(f"nominal must be an ik_env.ArmGeometry, got {type(nominal).__name__}")
    bounds = np.asarray(tolerance, dtype=np.float64)
    if bounds.shape != (2,) or not np.all(np.isfinite(bounds) & (bounds > 0)):
        raise ValueError(f"tolerance must be two positive numbers (m, rad), got {tolerance!r}")
    expected = forward_kinematics(nominal, records.joints)
    position = np.linalg.norm(records.pose.position - expected.position, axis=1)
    angle = geodesic_angle(records.pose.rotation, expected.rotation)
    misfit = NominalMisfit(
        float(np.median(position)), float(position.max()), float(np.median(angle)), float(angle.max())
    )
    if misfit.position_median > tolerance[0] or misfit.orientation_median > tolerance[1]:
        raise ValueError(
            f"the nominal arm {nominal.name!r} is not the robot of these records: its forward kinematics at their "
            f"joints misses the observed poses by {misfit.position_median * 1e3:.0f} mm median "
            f"({misfit.position_max * 1e3:.0f} mm max) and {misfit.orientation_median:.2f} rad median "
            f"({misfit.orientation_max:.2f} rad max), beyond the {tolerance[0] * 1e3:.0f} mm and {tolerance[1]:.2g} "
            "rad median that a change of the arm explains; pass the robot's description as nominal_geometry= "
            "(an ik_env.ROBOTS entry, or ik_env.DHGeometry / an URDF chain of the arm)"
        )
    return misfit
