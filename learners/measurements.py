"""Logged measurements: joint readings with what a tracker saw of the tool, read, written and checked.

What a calibration user has is a log, not a simulator: per configuration the six joint
readings and either the tool's full pose or one to three points on the tool (laser-tracker
reflectors), all in the tracker's frame. This module defines the file format (CSV or NPZ,
units declared in the names), reads and writes it, and checks a log against the arm it was
measured on: every problem is one ``ValueError`` naming the file, the column or row and what was
expected, or a ``UserWarning`` saying which rows were dropped and why. See
``docs/measurements.md``.

CSV: a header line of column names (lines starting with ``#`` are comments), then one row per
configuration::

    q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,p1_x_mm,p1_y_mm,p1_z_mm,p2_x_mm,...

- joints: ``q1`` .. ``q6`` with the unit ``_rad`` or ``_deg`` (all six the same);
- points: ``p{k}_x``, ``p{k}_y``, ``p{k}_z`` for k = 1 .. K (K <= 3) with ``_m`` or ``_mm``;
- or full poses: ``x``, ``y``, ``z`` with ``_m`` or ``_mm``, and the rotation matrix row-major
  ``r11`` .. ``r33`` (tracker frame from tool frame).

NPZ: ``joints_rad`` or ``joints_deg`` (n, 6); ``points_m`` or ``points_mm`` (n, K, 3); or
``positions_m`` / ``positions_mm`` (n, 3) with ``rotations`` (n, 3, 3).
"""

# The log value, its file formats and its checks live in private modules; this one is their public face.
from learners._log_checks import check_log
from learners._log_files import read_log, write_log
from learners._measurement_log import MeasurementLog, triad_frames

__all__ = [
    "MeasurementLog",
    "check_log",
    "read_log",
    "triad_frames",
    "write_log",
]
