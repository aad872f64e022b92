"""Seeds into generators: the one place the project turns an ``rng`` argument into a ``numpy.random.Generator``."""

from __future__ import annotations

import numpy as np

__all__ = ["as_generator"]


def as_generator(rng: np.random.Generator | int | None, name: str = "rng") -> np.random.Generator:
    """``rng`` as a ``numpy.random.Generator``: itself, seeded with it (int >= 0), or freshly seeded (None).

    Parameters
    ----------
    rng : numpy.random.Generator, int or None
        A generator (returned as it is, not copied), a seed >= 0, or None for a fresh
        unpredictable generator.
    name : str
        The argument's name, quoted in errors.

    Returns
    -------
    numpy.random.Generator

    Raises
    ------
    TypeError
        When ``rng`` is none of these (a bool or a float included).
    ValueError
        When ``rng`` is a negative seed.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng()
    if isinstance(rng, bool) or not isinstance(rng, int | np.integer):
        raise TypeError(f"{name} must be a numpy.random.Generator, an int seed or None, got {type(rng).__name__}")
    if rng < 0:
        raise ValueError(f"{name} as a seed must be >= 0, got {rng!r}")
    return np.random.default_rng(int(rng))
