"""Layer 2's choice of penalties: the simplest candidate the cross-validation cannot tell from the best."""

import numpy as np
import pytest

from learners._ridge import grouped_free_ridge, simplest_within_one_se


def test_the_simplest_candidate_within_one_standard_error_of_the_best_is_taken():
    rng = np.random.default_rng(0)
    noise = rng.normal(size=50) ** 2  # every candidate's loss shares the held-out samples' noise
    tied = np.stack([noise + 1e-3 * rng.normal(size=50), noise + 1e-3 * rng.normal(size=50), noise])
    assert simplest_within_one_se(tied, np.array([30.0, 10.0, 20.0])) == 1
    # A simpler candidate worse on every sample by more than the spread of its difference is not taken.
    worse = np.stack([noise + 0.05 + 0.01 * rng.normal(size=50), noise])
    assert simplest_within_one_se(worse, np.array([0.0, 5.0])) == 1
    with pytest.raises(ValueError, match="at least 2 held-out samples"):
        simplest_within_one_se(noise[None, :1], np.zeros(1))


def _design(rng, samples):
    """A free block A (six rows a sample, 8 columns) and two penalised blocks of 12 and 24 unit columns."""
    A = rng.normal(size=(6 * samples, 8))
    F = rng.normal(size=(6 * samples, 36))
    return A, F / np.linalg.norm(F, axis=0), np.arange(6 * samples) // 6, [slice(0, 12), slice(12, 36)]


def test_pure_noise_rarely_gives_terms():
    """12 samples (72 rows) of noise alone: terms kept on 4 of 20 draws (the minimum-CV choice: 10)."""
    kept = 0
    for seed in range(20):
        rng = np.random.default_rng(seed)
        A, F, groups, blocks = _design(rng, 12)
        r = A @ rng.normal(size=8) + rng.normal(size=len(A))
        kept += grouped_free_ridge(A, F, r, groups, blocks) is not None
    assert kept <= 5


@pytest.mark.parametrize("seed", range(3))
def test_a_real_group_is_kept_and_the_noise_group_is_not(seed):
    rng = np.random.default_rng(seed)
    A, F, groups, blocks = _design(rng, 40)
    truth = np.zeros(36)
    truth[:12] = rng.normal(size=12)  # the first block is real, 100 times the noise
    r = A @ rng.normal(size=8) + F @ truth + 0.01 * rng.normal(size=len(A))
    w = grouped_free_ridge(A, F, r, groups, blocks)
    assert w is not None
    assert np.linalg.norm(w[:12] - truth[:12]) < 0.05 * np.linalg.norm(truth[:12])
    assert not w[12:].any()  # the second block left out
