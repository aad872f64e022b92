"""Experiments that reproduce the paper's figures and tables and compare learners."""

from importlib.metadata import version as _version

__version__ = _version("puma-ik-decomposition")
