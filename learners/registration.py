"""Calibration from a measurement log: the tracker registered to the arm, then the arm's geometry identified.

``TrackerCalibration`` estimates what a log does not give: the rigid transform from the arm's
base frame to the tracker's frame and where the measured points sit on the tool (or, for full
poses, the measured tool frame), first on the nominal arm, then jointly with the geometric
errors of :class:`learners.CalibratedIK`'s error model (:mod:`learners._error_model`), from the
points alone (one to three per configuration) or from full poses. ``ResidualGP`` adds a Gaussian
process on what the calibrated model leaves out. ``export_calibration`` writes the calibrated arm
as a URDF with corrected joint origins and the fitted model with joblib.
"""

# The rigid transforms, the fitting maths, the estimators and the export live in private modules;
# this one is their public face.
from learners._calibration_export import export_calibration
from learners._held_out import held_out_errors
from learners._residual_gp import ResidualGP
from learners._tracker_calibration import TrackerCalibration

__all__ = ["ResidualGP", "TrackerCalibration", "export_calibration", "held_out_errors"]
