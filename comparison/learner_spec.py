"""Naming a regressor on the command line: ``module:Class`` plus ``name=value`` parameters."""

from __future__ import annotations

import ast
import importlib
from typing import Any

__all__ = ["DEFAULT_LEARNER", "make_regressor", "parse_params"]

DEFAULT_LEARNER = "sklearn.neighbors:KNeighborsRegressor"


def parse_params(items: list[str] | None) -> dict[str, Any]:
    """``["n_neighbors=3", "weights='distance'"]`` -> ``{"n_neighbors": 3, "weights": "distance"}``.

    Values are Python literals (numbers, strings, tuples, None, True); a bare word is a string.
    """
    params: dict[str, Any] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name.isidentifier():
            raise ValueError(f"--param takes name=value, got {item!r}")
        try:
            params[name] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            params[name] = text
    return params


def make_regressor(path: str, params: dict[str, Any]) -> Any:
    """Instantiate ``module:Class`` with ``params``; errors say what could not be found."""
    module_name, sep, class_name = path.partition(":")
    if not sep or not module_name or not class_name:
        raise ValueError(f"--learner takes module:Class, got {path!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(f"--learner {path!r}: cannot import module {module_name!r} ({error})") from error
    try:
        cls = getattr(module, class_name)
    except AttributeError as error:
        raise ValueError(f"--learner {path!r}: module {module_name!r} has no {class_name!r}") from error
    return cls(**params)
