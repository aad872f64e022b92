"""Change detection on prediction residuals: has the robot changed since its model was learned?

Before a movement is learned, the model predicts what the robot should report for the
commanded joints. On a robot that does not change, the residual (observed minus predicted)
is sensor noise plus the model's own uncertainty at those joints; after a change of the
geometry it jumps far above both (an encoder shift of 0.03 rad moves the gripper by ~20 mm
against 0.1 mm of noise). The detector standardises each residual by its expected spread,
the noise level times (1 + leverage), where the leverage d P d^T measures how uncertain the
least-squares model is at those joints, and fires when the standardised residual exceeds a
threshold in noise standard deviations.

The noise level is estimated from the residuals themselves, never given: a running mean of
the standardised residuals over the first ``WARMUP`` movements that the model predicts with
some confidence (leverage below ``MAX_LEVERAGE``), then an exponentially weighted mean that
leaves out the residuals that fire. A movement whose leverage is above ``MAX_LEVERAGE`` is
not judged either: the model is too uncertain there (right after the first fit, or after the
learner has forgotten, until the new movements determine it again).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAX_LEVERAGE", "RESOLUTION", "WARMUP", "ChangeDetector"]

RESOLUTION = 1e-7
"""m and rad: the smallest noise level assumed, so that rounding never fires (PyBullet's noise-free poses
scatter by ~2e-8 m and 5e-8 rad about the model, with tails to 5 times that)."""

WARMUP = 20
"""Residuals averaged into the noise level before the detector is armed."""

MAX_LEVERAGE = 10.0
"""A residual whose leverage is above this says more about the model than about the noise or a change."""

_SMOOTHING = 0.02  # weight of each new residual in the noise level once armed (~50 movements)


@dataclass
class ChangeDetector:
    """Standardised residuals of position and orientation against a noise level it estimates.

    Attributes
    ----------
    noise : ndarray, shape (2,)
        Mean square of the residual components (position in m^2, orientation in rad^2),
        already divided by (1 + leverage).
    taken : int
        Residuals averaged into ``noise`` so far; the detector is armed from ``WARMUP``.
    scores : list of float
        The standardised residual of every movement observed while armed (noise sd units), for
        benchmarks; kept only when ``keep_scores``.
    """

    noise: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    taken: int = 0
    keep_scores: bool = False
    scores: list[float] = field(default_factory=list)

    @property
    def armed(self) -> bool:
        """Whether enough residuals have been seen to judge the next one."""
        return self.taken >= WARMUP

    def observe(self, mean_square: NDArray[np.float64], leverage: NDArray[np.float64], threshold: float | None) -> bool:
        """Judge one movement's prediction residual; returns whether it signals a change.

        Parameters
        ----------
        mean_square : ndarray, shape (2,)
            Mean square of the residual components: position (m^2), orientation (rad^2).
        leverage : ndarray, shape (2,)
            The model's leverage at the movement's joints, for each.
        threshold : float or None
            Fire above this many noise standard deviations; None never fires.

        Returns
        -------
        bool
            True when the detector is armed, the model confident (every leverage below
            ``MAX_LEVERAGE``) and the standardised residual above ``threshold``; a residual that
            fires is left out of the noise level.
        """
        spread = np.asarray(mean_square, dtype=np.float64) / (1.0 + np.asarray(leverage, dtype=np.float64))
        confident = bool(np.all(np.asarray(leverage) < MAX_LEVERAGE))
        if self.armed and confident and threshold is not None:
            score = float(np.sqrt(np.max(spread / np.maximum(self.noise, RESOLUTION**2))))
            if self.keep_scores:
                self.scores.append(score)
            if score > threshold:
                return True
        if confident:
            self.taken += 1
            weight = 1.0 / self.taken if self.taken <= WARMUP else _SMOOTHING
            self.noise = (1.0 - weight) * self.noise + weight * spread
        return False
