"""``learners.tracker_adaptive.AdaptiveTracker``: AdaptiveIK on a tracker's log, in the tracker's frame."""

import numpy as np
import pytest
from test_measurements import NOISE, NOMINAL, _log, _split

from learners.registration import TrackerCalibration, held_out_errors
from learners.tracker_adaptive import AdaptiveTracker


def test_where_calibration_leaves_nothing_the_adaptive_set_up_is_the_calibration():
    training, test = _split(_log(120), 90)  # a rigid arm: the calibrated model is exact to the noise
    calibrated = held_out_errors(TrackerCalibration(NOMINAL, target="pose").fit(training), test, "pose")
    adaptive = AdaptiveTracker(NOMINAL).fit(training)
    errors = held_out_errors(adaptive, test, "pose")
    assert errors["position"].mean() <= 1.1 * calibrated["position"].mean()
    assert errors["position"].mean() < 3 * NOISE
    # Its points are its frame's: the three markers where the model puts the triad.
    points = held_out_errors(adaptive, test, "points")["position"]
    assert points.mean() < 3 * np.sqrt(3) * NOISE


def test_a_log_without_a_tool_frame_is_refused_by_name():
    with pytest.raises(ValueError, match="three points"):
        AdaptiveTracker(NOMINAL).fit(_log(60, k=1))
